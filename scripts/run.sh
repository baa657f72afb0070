#!/usr/bin/env bash
# The main job on its embedded default, one process on one machine: installs
# the dependencies, builds coadm, and flies the default simulator demo
# (7 multi-rotors in a 30-tree forest, scripted reference controller),
# writing trajectories and a summary to out/sim/.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh coadm
./build/src/cli/coadm sim --out out/sim "$@"
