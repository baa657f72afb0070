#!/usr/bin/env bash
# The main job on its embedded default, one process on one machine: installs
# the dependencies, builds coadm, trains planner-free COADM (no planner or
# scripted controller anywhere in its training: configs/train/coadm-multirotor.yaml)
# for 15 minutes of wall time on the multi-rotor forest with 20 obstacles
# (runs/main/), then flies its best validation actor (actor_best.pt, chosen on
# the validation seeds 1000001..) and the classical planners (APFCP, APPATT,
# PICO, ORCA-3D) on the same evaluation seeds (1..20) in the forest with 10, 20
# (the trained count), 30 and 50 obstacles, writing out/eval/report.md, CSVs
# and plots. Running it again reuses the trained actor (delete runs/main to
# train anew); an interrupted training resumes from its checkpoint. Extra
# arguments go to `coadm eval`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
bash scripts/build.sh coadm
coadm=./build/src/cli/coadm
run=runs/main
if [ -f "$run/done" ]; then
  echo "using the trained actor in $run (delete $run to train again)"
else
  resume=()
  if [ -f "$run/checkpoint.bin" ]; then resume=(--resume); fi
  # An interrupted training (Ctrl-C) saves its checkpoint and exits 130, which
  # stops this script; only a finished one is marked done.
  "$coadm" train --config configs/train/coadm-multirotor.yaml --preset demo --obstacles 20 \
    --minutes 15 --out "$run" "${resume[@]}"
  touch "$run/done"
  rm -rf out/eval  # the report of an earlier actor
fi
actor="$run/actor_best.pt"
[ -f "$actor" ] || actor="$run/actor.pt"
"$coadm" eval --method coadm,apfcp,appatt,pico,orca --policy "$actor" --uav multirotor \
  --obstacles 10,20,30,50 --episodes 20 --out out/eval "$@"
echo "report: out/eval/report.md; learning curves: $run/learning_curves.png"
