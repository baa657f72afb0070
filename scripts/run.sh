#!/usr/bin/env bash
# The main job on its embedded default, one process on one machine: installs
# the dependencies, builds coadm, trains COADM-BC (COADM distilled from the
# PICO planner: configs/train/coadm-bc-multirotor.yaml) with the `demo`
# preset on the multi-rotor forest (20 obstacles; runs/demo/, ten minutes), then
# compares the trained actor with the classical baselines (APFCP, APPATT,
# PICO, ORCA-3D) on identical seeds in the forest with 10, 20 (the trained
# count), 30 and 50 obstacles, writing out/eval/report.md, CSVs and plots. Running it again
# reuses the trained actor (delete runs/demo to train anew); an interrupted
# training resumes from its checkpoint. Extra arguments go to `coadm eval`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh coadm
coadm=./build/src/cli/coadm
run=runs/demo
if [ -f "$run/actor.pt" ]; then
  echo "using the trained actor $run/actor.pt (delete $run to train again)"
else
  resume=()
  if [ -f "$run/checkpoint.bin" ]; then resume=(--resume); fi
  "$coadm" train --config configs/train/coadm-bc-multirotor.yaml --preset demo --obstacles 20 \
    --out "$run" "${resume[@]}"
  rm -rf out/eval  # the report of an earlier actor
fi
"$coadm" eval --method coadm-bc,apfcp,appatt,pico,orca --policy "$run/actor.pt" --uav multirotor \
  --obstacles 10,20,30,50 --out out/eval "$@"
echo "report: out/eval/report.md; learning curves: $run/learning_curves.png"
