#!/usr/bin/env bash
# Configures and builds COADM in build/ (Release). Extra arguments are build
# targets (default: everything). Warnings are errors when CI is set.
set -euo pipefail
cd "$(dirname "$0")/.."
werror=OFF
if [ -n "${CI:-}" ]; then werror=ON; fi
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DCOADM_WERROR="$werror"
else
  cmake -S . -B build -DCOADM_WERROR="$werror" >/dev/null
fi
jobs="${COADM_JOBS:-2}"
if [ $# -gt 0 ]; then
  cmake --build build -j "$jobs" --target "$@"
else
  cmake --build build -j "$jobs"
fi
