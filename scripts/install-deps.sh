#!/usr/bin/env bash
# Installs every Debian 12 package chaindyn needs to build, test and run.
# Idempotent: apt-get skips what is already installed. No other downloads.
#   scripts/install-deps.sh           build + test + runtime packages
#   scripts/install-deps.sh --runtime only what the server binary needs at run time
set -euo pipefail

BUILD_PKGS=(
  build-essential cmake pkg-config git ca-certificates
  libeigen3-dev
  liburdfdom-dev liburdfdom-headers-dev
  libcpp-httplib-dev nlohmann-json3-dev
  libosmesa6-dev libgl-dev
  libassimp-dev
  libpng-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libdart-dev libdart-utils-urdf-dev libdart-external-ikfast-dev
  libmujoco-dev
  curl
  chromium
  locales
  clang libclang-rt-14-dev
  wrk
  nginx debootstrap python3
)
# What the chaindyn-server binary needs at run time (the Dockerfile's runtime stage; proven
# by tests/deploy/runtime-chroot.sh in a minimal debootstrapped bookworm). curl: HEALTHCHECK.
RUNTIME_PKGS=(
  liburdfdom-model3.0 libcpp-httplib0.11 libosmesa6 libassimp5 libpng16-16
  ca-certificates curl
)

if [[ "${1:-}" == "--runtime" ]]; then PKGS=("${RUNTIME_PKGS[@]}"); else PKGS=("${BUILD_PKGS[@]}"); fi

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
