#!/usr/bin/env bash
# CI: builds the Dockerfile and runs the image as users do (issue 17): tests/deploy/image.sh.
# Prints "SKIP image: <reason>" (and passes) where no Docker engine can run; the timing of each
# step is in its "=== image [Ns]" lines.
set -euo pipefail
cd "$(dirname "$0")/../.."
if [[ $(id -u) -ne 0 ]] && ! docker info > /dev/null 2>&1; then
  echo "SKIP image: not root and no usable Docker engine (run: sudo tests/deploy/image.sh)"
  exit 0
fi
# The build stage skips its ctest here: steps 1 and 2 of .ci/run have just run the same suite
# twice (Release and ASan); `docker build .` alone still runs it.
CHAINDYN_IMAGE_TESTS=0 tests/deploy/image.sh
