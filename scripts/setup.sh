#!/usr/bin/env bash
# Installs every Debian package COADM needs. Non-interactive and idempotent:
# packages already present are left alone; a second run installs nothing.
set -euo pipefail

PACKAGES=(
  build-essential cmake ninja-build pkg-config git python3
  libeigen3-dev libbullet-dev
  libtorch-dev libopenblas0-openmp
  libgrpc++-dev libprotobuf-dev protobuf-compiler protobuf-compiler-grpc
  libyaml-cpp-dev nlohmann-json3-dev libcli11-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libglpk-dev libnlopt-cxx-dev
  redis-server libhiredis-dev
  python3-matplotlib python3-numpy python3-dev pybind11-dev python3-pytest
  chromium
  clang libclang-rt-14-dev  # libFuzzer and the sanitizers of scripts/fuzz.sh
)
# Node.js and npm for the viewer's build (Debian's, unless a Node.js with npm is there already).
if ! command -v node >/dev/null 2>&1 || ! command -v npm >/dev/null 2>&1; then PACKAGES+=(nodejs npm); fi

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} packages present"
else
  SUDO=""
  if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The viewer's npm packages (three.js, esbuild, puppeteer-core) at the
# versions of viewer/package-lock.json, into viewer/node_modules; the build
# bundles from there without the network.
cd "$(dirname "$0")/../viewer"
if [ ! -f node_modules/.package-lock.json ] || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  echo "setup: npm ci in viewer/"
  npm ci --no-audit --no-fund --loglevel=error
fi
echo "setup: done"
