#!/usr/bin/env bash
# The multi-rotor ablation of issue 8: trains every configuration of
# configs/train/ablation/ on the same seed and wall-clock budget (forest, 20
# obstacles), PARALLEL at a time (2: about one core each on a 2-core machine),
# then writes the table of their validation evaluations.
#   bash scripts/ablation.sh [MINUTES=5] [OUT=runs/ablation] [PARALLEL=2]  -> OUT/ablation.md, OUT/ablation-curves.png
# An existing run directory is skipped (delete it to train again).
set -euo pipefail
cd "$(dirname "$0")/.."
minutes="${1:-5}"
out="${2:-runs/ablation}"
parallel="${3:-2}"
coadm=./build/src/cli/coadm
[ -x "$coadm" ] || bash scripts/build.sh coadm
mkdir -p "$out"
configs=(configs/train/ablation/*.yaml)
run_one() {
  local cfg="$1" name
  name="$(basename "$cfg" .yaml)"
  if [ -f "$out/$name/actor.pt" ]; then echo "ablation: $name done already"; return; fi
  rm -rf "${out:?}/$name"
  "$coadm" train --config "$cfg" --preset demo --obstacles 20 --minutes "$minutes" --quiet \
    --out "$out/$name" > "$out/$name.log" 2>&1
  echo "ablation: $name: $(tail -n 4 "$out/$name.log" | head -n 1)"
}
for ((i = 0; i < ${#configs[@]}; i += parallel)); do
  for ((j = i; j < i + parallel && j < ${#configs[@]}; ++j)); do run_one "${configs[j]}" & done
  wait
done
dirs=()
for cfg in "${configs[@]}"; do dirs+=("$out/$(basename "$cfg" .yaml)"); done
/usr/bin/python3 scripts/ablation_table.py --plot "$out/ablation-curves.png" "${dirs[@]}" > "$out/ablation.md.tmp"
mv "$out/ablation.md.tmp" "$out/ablation.md"
echo "ablation table: $out/ablation.md; curves: $out/ablation-curves.png"
