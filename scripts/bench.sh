#!/usr/bin/env bash
# Builds and runs the benchmarks with enough time per case for stable numbers.
# Results also go to build/bench/results/*.json.
set -euo pipefail
cd "$(dirname "$0")/.."
benches=(geometry_bench sim_bench metrics_bench rl_bench baselines_bench predict_bench credit_bench onboard_bench dist_bench)
for f in bench/planner_*_bench.cpp; do benches+=("$(basename "$f" .cpp)"); done
bash scripts/build.sh "${benches[@]}"
mkdir -p build/bench/results
for b in "${benches[@]}"; do
  ./build/bench/$b --benchmark_min_time="${BENCH_MIN_TIME:-0.5}" \
    --benchmark_out=build/bench/results/$b.json --benchmark_out_format=json
done
