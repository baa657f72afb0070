#!/usr/bin/env bash
# Builds and runs the benchmarks with enough time per case for stable numbers.
# Results also go to build/bench/results/*.json.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh geometry_bench sim_bench
mkdir -p build/bench/results
for b in geometry_bench sim_bench; do
  ./build/bench/$b --benchmark_min_time="${BENCH_MIN_TIME:-0.5}" \
    --benchmark_out=build/bench/results/$b.json --benchmark_out_format=json
done
