#!/usr/bin/env bash
# CI: the deployment proofs against the README build (build/): two replicas on one data dir
# behind a real nginx, kill -9 under load; requests hidden in bodies, through deploy/nginx.conf
# with upstream keep-alive. The Dockerfile's runtime package list is proven by the image itself
# (.ci/run.d/image.sh: built and run on a minimal bookworm base), or, where no Docker engine
# runs, by tests/deploy/runtime-chroot.sh in a chroot (image.sh's fallback).
set -euo pipefail
cd "$(dirname "$0")/../.."
tests/deploy/multi_replica.sh build
tests/deploy/nginx_smuggling.sh build
