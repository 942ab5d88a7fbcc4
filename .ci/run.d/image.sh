#!/usr/bin/env bash
# CI: builds the Dockerfile and runs the image as users do (issue 17): tests/deploy/image.sh.
# Prints "SKIP image: <reason>" (and passes) where no Docker engine can run; the timing of each
# step is in its "=== image [Ns]" lines.
#
# Opt-in (CHAINDYN_CI_IMAGE=1) until one cold run of image.sh has passed end to end on a CI
# machine: its run-time checks have passed against the runtime stage, but a cold build of the
# whole image (debootstrap + apt + compile, 20-30 min on 2 cores) has not yet completed once.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ "${CHAINDYN_CI_IMAGE:-0}" != 1 ]]; then
  echo "SKIP image: opt-in (CHAINDYN_CI_IMAGE=1 .ci/run) until its first full cold run has passed"
  exit 0
fi
if [[ $(id -u) -ne 0 ]] && ! docker info > /dev/null 2>&1; then
  echo "SKIP image: not root and no usable Docker engine (run: sudo tests/deploy/image.sh)"
  exit 0
fi
# The build stage skips its ctest here: steps 1 and 2 of .ci/run have just run the same suite
# twice (Release and ASan); `docker build .` alone still runs it.
CHAINDYN_IMAGE_TESTS=0 tests/deploy/image.sh
