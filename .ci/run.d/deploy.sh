#!/usr/bin/env bash
# CI: the deployment proofs of issue 6 against the README build (build/).
#  - two replicas on one data dir behind a real nginx, kill -9 under load;
#  - requests hidden in bodies, through deploy/nginx.conf with upstream keep-alive;
#  - the Dockerfile's runtime package list in a debootstrapped minimal bookworm (chroot).
set -euo pipefail
cd "$(dirname "$0")/../.."
tests/deploy/multi_replica.sh build
tests/deploy/nginx_smuggling.sh build
if [[ $(id -u) -eq 0 ]]; then
  tests/deploy/runtime-chroot.sh build
else
  echo "deploy: not root, skipping the chroot runtime check (run: sudo tests/deploy/runtime-chroot.sh)"
fi
