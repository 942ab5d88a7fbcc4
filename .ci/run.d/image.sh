#!/usr/bin/env bash
# CI: the container image built and run as users do, once per CI run: tests/deploy/image.sh with
# the README's `DOCKER_BUILDKIT=1 docker build -t chaindyn .` (its arguments read from the
# README) on a clean builder (CHAINDYN_IMAGE_CLEAN=1: `docker builder prune -af`, then
# --no-cache: no layer and no ccache entry from an earlier run), so the build stage installs its
# packages, compiles and runs its ctest from nothing, as on a new user's machine; then the run
# checks (env configuration, health check, simulation + frame, upload surviving a restart, flags
# over env, docker stop). Its time is in the "=== image [Ns] built in Ns" line, the slow build
# steps above it. CHAINDYN_CI_IMAGE=0 skips it.
# Where no Docker engine can run ("SKIP image: <reason>"), the runtime stage's package list is
# still proven without Docker: tests/deploy/runtime-chroot.sh runs step 1's server in a
# debootstrapped minimal bookworm holding only those packages (root only).
set -euo pipefail
cd "$(dirname "$0")/../.."
fallback() {
  echo "SKIP image: $1"
  if [[ $(id -u) -eq 0 ]]; then tests/deploy/runtime-chroot.sh build
  else echo "image: not root, skipping the chroot runtime check too (run: sudo tests/deploy/runtime-chroot.sh)"; fi
  exit 0
}
[[ "${CHAINDYN_CI_IMAGE:-1}" != 0 ]] || fallback "CHAINDYN_CI_IMAGE=0"
[[ $(id -u) -eq 0 ]] || docker info > /dev/null 2>&1 || fallback "not root and no usable Docker engine (run: sudo tests/deploy/image.sh)"
out=$(mktemp)
trap 'rm -f "$out"' EXIT
CHAINDYN_IMAGE_CLEAN=1 tests/deploy/image.sh | tee "$out"
if grep -q '^SKIP image:' "$out"; then fallback "$(grep -m1 '^SKIP image:' "$out" | sed 's/^SKIP image: //')"; fi
