#!/usr/bin/env bash
# Training progress of the distributed run against one process, on the same
# configuration, seed and wall time: `coadm train` (8 worlds, in-process)
# then `coadm launch --edges 2 --worlds 4` (the same 8 worlds on two edge
# processes through a private Redis), one after the other on this machine;
# then scripts/plot_dist.py writes the comparison (compare.md, compare.png).
#   bash scripts/dist_compare.sh [MINUTES=5] [OUT=runs/dist-compare] [SEED=1]
set -euo pipefail
cd "$(dirname "$0")/.."
minutes="${1:-5}"
out="${2:-runs/dist-compare}"
seed="${3:-1}"
bin="${COADM:-./build/src/cli/coadm}"
cfg=configs/train/coadm-multirotor.yaml
mkdir -p "$out"
"$bin" train --config "$cfg" --preset demo --minutes "$minutes" --seed "$seed" --obstacles 20 \
  --out "$out/one-process" --no-plots --quiet
"$bin" launch --edges 2 --worlds 4 --out "$out/two-edges" --config "$cfg" --preset demo \
  --minutes "$minutes" --seed "$seed" --obstacles 20 --no-plots --quiet
/usr/bin/python3 scripts/plot_dist.py "$out/one-process" "$out/two-edges" "$out"
