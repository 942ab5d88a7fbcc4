#!/usr/bin/env bash
# CI: a short version of the soak (bench/load/soak.sh, documented runs in docs/load.md):
# 25 s of the mixed load at 64 connections with a 20 s result TTL, so results expire and are
# swept while clients fetch recent ones. Fails on any non-2xx answer or a dead server. Memory
# is reported, not judged: 25 s is mostly warm-up (the long runs judge it).
set -euo pipefail
cd "$(dirname "$0")/../.."
DURATION=25 CONNS=64 TTL=20 THREADS=128 RSS_CHECK=0 bench/load/soak.sh build
