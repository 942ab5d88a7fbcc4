#!/usr/bin/env bash
# CI: the fault-injection proofs (docs/faults.md) against the README build (build/): kill -9 during
# writes, disk full (tmpfs, root), clients that disconnect, slow and oversized requests.
set -euo pipefail
cd "$(dirname "$0")/../.."
tests/deploy/faults.sh build
