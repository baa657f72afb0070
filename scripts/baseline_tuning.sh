#!/usr/bin/env bash
# Issue 20's fair chance for the learned baselines: each baseline's file and
# its tuning arm (configs/train/tuning/<algo>-multirotor-*.yaml) trained on the
# same seeds and world-decision budget in the multi-rotor forest with 20
# obstacles, PARALLEL at a time, then one table per algorithm of their
# validation success at equal decisions (scripts/lever_table.py), so the better
# setting is chosen on the validation seeds only.
#   bash scripts/baseline_tuning.sh [STEPS=600000] [OUT=runs/tuning] [SEEDS="1"] [PARALLEL=2]
# A finished run (DIR/done, written after its zero exit) is skipped; an
# interrupted one resumes from its checkpoint, which holds its pool
# (--save-replay) until the run is done.
set -euo pipefail
cd "$(dirname "$0")/.."
steps="${1:-600000}"
out="${2:-runs/tuning}"
seeds="${3:-1}"
parallel="${4:-2}"
coadm=./build/src/cli/coadm
[ -x "$coadm" ] || bash scripts/build.sh coadm
mkdir -p "$out"
jobs=()
for algo in qmix ma2d3qn matd3 maddpg; do
  for cfg in "configs/train/$algo.yaml" configs/train/tuning/"$algo"-multirotor-*.yaml; do
    [ -f "$cfg" ] || continue
    for s in $seeds; do jobs+=("$cfg|$s"); done
  done
done
run_one() {
  local cfg="${1%|*}" seed="${1#*|}" name dir resume=()
  name="$(basename "$cfg" .yaml)-s$seed"
  dir="$out/$name"
  if [ -f "$dir/done" ]; then echo "tuning: $name done already"; return; fi
  if [ -f "$dir/checkpoint.bin" ]; then resume=(--resume); fi
  if "$coadm" train --config "$cfg" --preset demo --obstacles 20 --steps "$steps" --minutes 600 \
    --eval-every 50000 --seed "$seed" --save-replay --quiet --out "$dir" "${resume[@]}" >> "$dir.log" 2>&1; then
    touch "$dir/done"
    rm -f "$dir/checkpoint.bin"  # the pool of a run nobody resumes
  fi
  echo "tuning: $name: $(grep '^final evaluation' "$dir.log" | tail -n 1 || tail -n 1 "$dir.log")"
}
for ((i = 0; i < ${#jobs[@]}; i += parallel)); do
  for ((j = i; j < i + parallel && j < ${#jobs[@]}; ++j)); do run_one "${jobs[j]}" & done
  wait
done
for algo in qmix ma2d3qn matd3 maddpg; do
  arms=()
  for cfg in "configs/train/$algo.yaml" configs/train/tuning/"$algo"-multirotor-*.yaml; do
    [ -f "$cfg" ] || continue
    name="$(basename "$cfg" .yaml)"
    dirs=""
    for s in $seeds; do dirs+="$out/$name-s$s,"; done
    arms+=("$name=$dirs")
  done
  /usr/bin/python3 scripts/lever_table.py --plot "$out/$algo-curves.png" "${arms[@]}" > "$out/$algo.md.tmp"
  mv "$out/$algo.md.tmp" "$out/$algo.md"
  echo "tuning: $out/$algo.md, $out/$algo-curves.png"
done
