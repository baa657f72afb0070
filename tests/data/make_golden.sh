#!/usr/bin/env bash
# Regenerates the golden reference trajectories from the current build.
# Run only after a deliberate change of dynamics, controller or sensing, and
# say so in the commit: tests/sim/golden_test.cpp replays these files.
set -euo pipefail
cd "$(dirname "$0")/../.."
coadm=./build/src/cli/coadm
out=$(mktemp -d)
for uav in multirotor fixedwing; do
  $coadm sim --scenario tests/data/golden_world.yaml --uav "$uav" --seed 3 --out "$out/$uav" >/dev/null
  $coadm traj "$out/$uav/episode_0000.ctraj" --csv "tests/data/golden_${uav}.csv"
done
rm -rf "$out"
