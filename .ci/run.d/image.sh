#!/usr/bin/env bash
# CI: the container image run as users do: tests/deploy/image.sh around the binaries
# step 1 built and tested (build/, portable x86-64-v2): the Dockerfile's runtime stage, then the
# run checks (env configuration, health check, simulation + frame, upload surviving a restart,
# flags over env, docker stop). The build stage (compile + ctest inside the image) is the same
# compile and suite steps 1-2 have just run; `docker build .` alone runs it (docs/deploy.md).
# Prints "SKIP image: <reason>" (and passes) where no Docker engine can run; the timing of each
# step is in its "=== image [Ns]" lines. CHAINDYN_CI_IMAGE=0 skips it.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ "${CHAINDYN_CI_IMAGE:-1}" == 0 ]]; then echo "SKIP image: CHAINDYN_CI_IMAGE=0"; exit 0; fi
if [[ $(id -u) -ne 0 ]] && ! docker info > /dev/null 2>&1; then
  echo "SKIP image: not root and no usable Docker engine (run: sudo tests/deploy/image.sh)"
  exit 0
fi
CHAINDYN_IMAGE_BINARIES=build tests/deploy/image.sh
