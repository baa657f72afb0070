#!/usr/bin/env bash
# Fuzzes every decoder that reads outside data (fuzz/targets/) with libFuzzer,
# AddressSanitizer and UndefinedBehaviorSanitizer, SECONDS per target.
#   bash scripts/fuzz.sh [SECONDS=60] [TARGETS="experience control ..."]
#   bash scripts/fuzz.sh --seeds      rewrite fuzz/corpus/ from fuzz_make_seeds
# Builds with clang in build-fuzz/ (separate from build/), fuzzes a working
# copy of each seed corpus under runs/fuzz/<target>/ (what libFuzzer adds
# stays there), keeps any input that breaks the rule in
# runs/fuzz/crashes/<target>/ and writes runs/fuzz/summary.md: executions,
# coverage (edges, features) and corpus size per target. A fault found is
# fixed, and its input copied to fuzz/corpus/<target>/crash-<name> so that
# the test suite (fuzz_corpus_<target>) replays it for good.
set -euo pipefail
cd "$(dirname "$0")/.."
all="experience control actor trajectory obj config episodes_csv"
if [ "${1:-}" = "--seeds" ]; then
  bash scripts/build.sh fuzz_make_seeds
  ./build/fuzz/fuzz_make_seeds . fuzz/corpus
  exit 0
fi
secs="${1:-60}"
targets="${2:-$all}"
case "$secs" in ''|*[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$secs'" >&2; exit 2;; esac
command -v clang++ >/dev/null || { echo "fuzz.sh: clang++ not found (bash scripts/setup.sh installs clang)" >&2; exit 2; }
jobs="${COADM_JOBS:-2}"
if [ ! -f build-fuzz/build.ninja ]; then
  cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_CXX_COMPILER=clang++ \
    -DCOADM_FUZZ=ON -DCOADM_BUILD_TESTS=OFF -DCOADM_BUILD_BENCH=OFF -DCOADM_BUILD_PYTHON=OFF > /dev/null
fi
# shellcheck disable=SC2086
cmake --build build-fuzz -j "$jobs" --target $(for t in $targets; do echo -n "fuzz_$t "; done)
mkdir -p runs/fuzz
summary=runs/fuzz/summary.md.tmp
{
  echo "# Fuzzing, $(date -u +%F) ($secs s per target, commit $(git rev-parse --short HEAD 2>/dev/null || echo '?'))"
  echo
  echo "| target | executions | exec/s | coverage (edges) | features | corpus | new faults |"
  echo "|---|---|---|---|---|---|---|"
} > "$summary"
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-halt_on_error=1:print_stacktrace=1}"
faults_total=0
for t in $targets; do
  work="runs/fuzz/$t" crashes="runs/fuzz/crashes/$t"
  mkdir -p "$work" "$crashes"
  cp -n fuzz/corpus/"$t"/* "$work"/ 2>/dev/null || true
  log="runs/fuzz/$t.log"
  seen=$(ls "$crashes" | wc -l)  # faults of earlier runs stay there; this run counts its own
  echo "fuzz: $t for $secs s ..."
  set +e
  ./build-fuzz/fuzz/fuzz_"$t" "$work" -max_total_time="$secs" -rss_limit_mb=2048 -malloc_limit_mb=1024 \
    -timeout=10 -print_final_stats=1 -artifact_prefix="$crashes/" > "$log" 2>&1
  set -e
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  rate=$(grep -o 'stat::average_exec_per_sec: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  last=$(grep -E '^#[0-9]+' "$log" | tail -n 1 || true)
  cov=$(echo "$last" | grep -o 'cov: [0-9]*' | grep -o '[0-9]*' || echo '?')
  ft=$(echo "$last" | grep -o 'ft: [0-9]*' | grep -o '[0-9]*' || echo '?')
  corp=$(ls "$work" | wc -l)
  faults=$(($(ls "$crashes" | wc -l) - seen))
  faults_total=$((faults_total + faults))
  echo "| $t | $execs | $rate | $cov | $ft | $corp | $faults |" >> "$summary"
  echo "fuzz: $t: $execs executions ($rate/s), coverage $cov edges, $ft features, corpus $corp, faults $faults"
done
mv "$summary" runs/fuzz/summary.md
echo "fuzz: runs/fuzz/summary.md"
if [ "$faults_total" -gt 0 ]; then
  echo "fuzz: $faults_total inputs broke the rule: runs/fuzz/crashes/ (replay: ./build-fuzz/fuzz/fuzz_TARGET FILE)" >&2
  exit 1
fi
