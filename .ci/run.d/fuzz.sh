#!/usr/bin/env bash
# CI: a short libFuzzer run of every fuzz target CI can hold to "no crash" (docs/fuzzing.md):
# clang + ASan + UBSan build of the fuzz targets only (build-fuzz/), then 25 s per target,
# two at a time. Fails on any crash, sanitizer report, leak, hang (> 10 s) or OOM.
# ~3.5 min build + ~1 min fuzzing on 2 cores (scripts/fuzz.sh runs longer campaigns).
#
# fuzz_mesh_dae is left out: assimp 5.2.5's COLLADA importer still crashes or exhausts memory
# on small hostile files (reproducers in fuzz/known/fuzz_mesh_dae/, see docs/fuzzing.md).
# Put it back in FUZZ_TARGETS when render/ guards the COLLADA importer.
set -euo pipefail
cd "$(dirname "$0")/../.."
FUZZ_TARGETS="fuzz_urdf fuzz_mesh_stl fuzz_mesh_obj fuzz_api_request" FUZZ_JOBS=2 scripts/fuzz.sh 25
