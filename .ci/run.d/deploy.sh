#!/usr/bin/env bash
# CI: the deployment proofs (docs/deploy.md) against the README build (build/).
#  - two replicas on one data dir behind a real nginx, kill -9 under load;
#  - the Dockerfile's runtime package list in a debootstrapped minimal bookworm (chroot).
set -euo pipefail
cd "$(dirname "$0")/../.."
tests/deploy/multi_replica.sh build
if [[ $(id -u) -eq 0 ]]; then
  tests/deploy/runtime-chroot.sh build
else
  echo "deploy: not root, skipping the chroot runtime check (run: sudo tests/deploy/runtime-chroot.sh)"
fi
