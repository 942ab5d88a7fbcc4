#!/usr/bin/env bash
# Regenerates the renderer's golden images (tests/render/golden/*.png) after a deliberate change
# of the picture, and writes 640x480 previews next to the build. LOOK at both before committing:
#   scripts/regen-goldens.sh [build-dir]      (default: build)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$root/build}
cmake --build "$build" --target render_tests -j"$(nproc)"
exe="$build/tests/render/render_tests"
[[ -x "$exe" ]] || { echo "regen-goldens: $exe not found" >&2; exit 1; }
preview="$build/render-previews"
CHAINDYN_REGEN_GOLDENS=1 CHAINDYN_RENDER_PREVIEW_DIR="$preview" "$exe" --gtest_filter='Golden.*'
"$exe" --gtest_filter='Golden.*'
echo "goldens: $root/tests/render/golden   previews: $preview"
