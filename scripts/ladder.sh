#!/usr/bin/env bash
# The learning ladder (docs/results/ladder.md): one training configuration on
# tasks of rising difficulty, the same learner and budget on each rung:
#   1 one UAV in the open field      configs/scenarios/ladder/solo-open.yaml
#   2 the swarm in the open field    configs/scenarios/ladder/swarm-open.yaml
#   3 the swarm in a sparse forest   configs/scenarios/ladder/forest-sparse.yaml (5 trees)
#   4 the swarm in the forest        configs/scenarios/forest.yaml at 20 trees
# Usage: scripts/ladder.sh CONFIG MINUTES OUT [RUNGS]   (RUNGS e.g. "1 2 3 4")
# Each rung is one `coadm train --preset demo --minutes MINUTES` run in
# OUT/rungN; the validation curves are in each run's eval.csv and the table
# printed at the end. Resumable: a finished rung (DIR/done) is skipped.
set -euo pipefail
cd "$(dirname "$0")/.."
config=${1:?config}; minutes=${2:?minutes}; out=${3:?out}; rungs=${4:-"1 2 3 4"}
bin=${COADM_BIN:-build/src/cli/coadm}
scen=(x configs/scenarios/ladder/solo-open.yaml configs/scenarios/ladder/swarm-open.yaml
      configs/scenarios/ladder/forest-sparse.yaml configs/scenarios/forest.yaml)
obst=(x -1 -1 -1 20)
mkdir -p "$out"
for r in $rungs; do
  dir="$out/rung$r"
  [ -f "$dir/done" ] && continue
  resume=()  # an interrupted rung goes on (a finished one of an older ladder ends at once)
  if [ -f "$dir/checkpoint.bin" ]; then resume=(--resume); else rm -rf "$dir"; fi
  extra=()
  [ "${obst[$r]}" -ge 0 ] && extra=(--obstacles "${obst[$r]}")
  "$bin" train --config "$config" --preset demo --minutes "$minutes" --scenario "${scen[$r]}" \
    "${extra[@]}" --eval-every 25000 --no-plots --quiet --out "$dir" "${resume[@]}" >> "$dir.log" 2>&1 ||
    { echo "rung $r failed or was interrupted: see $dir.log"; exit 1; }
  touch "$dir/done"
done
python3 scripts/ladder_table.py "$out"
