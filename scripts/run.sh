#!/usr/bin/env bash
# Starts the built chaindyn-server on the bundled robots (the README's first command ends here).
#   scripts/run.sh [--port 8080] [--host 0.0.0.0] [any chaindyn-server flag...]
# BUILD_DIR picks the build folder (default: build/ next to this script's folder); results and
# uploads go to CHAINDYN_DATA (default: data/ in the source tree, ignored by git). Every flag
# also has an environment variable (chaindyn-server --help lists them).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
bin="$build/server/chaindyn-server"
if [[ ! -x "$bin" ]]; then
  echo "run.sh: $bin not found; build first: cmake -S . -B build -DCMAKE_BUILD_TYPE=Release && cmake --build build -j" >&2
  exit 1
fi
# Two malloc arenas instead of glibc's 8 per core: flat resident memory under load (docs/load.md).
export MALLOC_ARENA_MAX="${MALLOC_ARENA_MAX:-2}"
exec "$bin" --robots "${CHAINDYN_ROBOTS:-$root/robots}" --data "${CHAINDYN_DATA:-$root/data}" "$@"
