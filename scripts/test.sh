#!/usr/bin/env bash
# The whole test suite: installs the dependencies, builds everything (tests
# and benchmarks), runs CTest (unit tests, end-to-end CLI tests and a smoke
# run of every benchmark).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j "${COADM_JOBS:-2}"
