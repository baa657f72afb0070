#!/usr/bin/env bash
# The main job on its embedded default, one process on one machine: installs
# the dependencies, builds coadm and runs a short comparison of the classical
# baselines (APFCP, APPATT, PICO, ORCA-3D) on both airframes in the forest
# with 10, 30 and 50 obstacles, writing out/eval/report.md, CSVs and plots.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh coadm
./build/src/cli/coadm eval --out out/eval "$@"
