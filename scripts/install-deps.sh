#!/usr/bin/env bash
# Installs every Debian 12 package chaindyn needs to build, test and run.
# Idempotent: apt-get skips what is already installed. No other downloads.
#   scripts/install-deps.sh           BUILD_PKGS + TOOL_PKGS: everything the README and CI use
#   scripts/install-deps.sh --build   BUILD_PKGS only: compile with -DCHAINDYN_BUILD_BENCH=OFF and
#                                     run ctest (the Dockerfile's build stage)
#   scripts/install-deps.sh --runtime RUNTIME_PKGS: what the server binary needs at run time
set -euo pipefail

# Compiling the library, server and tests, and everything ctest runs (every tool a ctest test
# runs is here or in Debian's essential set: sh, coreutils, glibc's localedef).
# libexpat1-dev: the XML parser the plot.svg tests check well-formedness with.
# locales: the de_DE source the locale test compiles with localedef.
BUILD_PKGS=(
  build-essential cmake pkg-config git ca-certificates
  libeigen3-dev
  liburdfdom-dev liburdfdom-headers-dev
  libcpp-httplib-dev nlohmann-json3-dev
  libosmesa6-dev libgl-dev
  libassimp-dev
  libseccomp-dev
  libarchive-dev
  libfcl-dev libqhull-dev
  libpng-dev
  zlib1g-dev
  libgtest-dev libgmock-dev
  libexpat1-dev
  locales
)
# Benchmarks (Google Benchmark, DART), the viewer-page test (chromium, python3), fuzzing (clang),
# the format check (clang-format),
# load and deploy tests (wrk, nginx, debootstrap, curl, python3). Tests needing them skip
# without them.
TOOL_PKGS=(
  libbenchmark-dev
  libdart-dev libdart-utils-urdf-dev libdart-external-ikfast-dev
  libmujoco-dev
  curl
  chromium
  clang libclang-rt-14-dev clang-format
  wrk
  nginx debootstrap python3
  python3-numpy python3-pytest python3-cbor2 python3-setuptools python3-pip python3-venv
  python3-jsonschema
)
# What the chaindyn-server binary needs at run time (the Dockerfile's runtime stage; proven
# by tests/deploy/runtime-chroot.sh in a minimal debootstrapped bookworm and by
# tests/deploy/image.sh). tini: PID 1 of the image (forwards SIGTERM, reaps children).
RUNTIME_PKGS=(
  liburdfdom-model3.0 libcpp-httplib0.11 libosmesa6 libassimp5 libpng16-16 libseccomp2 libarchive13 zlib1g
  tini
)

case "${1:-}" in
  --runtime) PKGS=("${RUNTIME_PKGS[@]}") ;;
  --build) PKGS=("${BUILD_PKGS[@]}") ;;
  "") PKGS=("${BUILD_PKGS[@]}" "${TOOL_PKGS[@]}") ;;
  *) echo "usage: $0 [--build|--runtime]" >&2; exit 2 ;;
esac

SUDO=""
if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [[ ${#missing[@]} -eq 0 ]]; then
  echo "install-deps: all ${#PKGS[@]} packages already installed"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
