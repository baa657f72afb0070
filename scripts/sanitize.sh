#!/usr/bin/env bash
# The fast tests (every test but the learning runs, the Python module and the
# browser) under a sanitizer build:
#   bash scripts/sanitize.sh address   # AddressSanitizer + UndefinedBehaviorSanitizer, build-asan/
#   bash scripts/sanitize.sh thread    # ThreadSanitizer, build-tsan/
#   bash scripts/sanitize.sh address 'REGEX'   # only the tests matching REGEX (and what they need)
# g++ with -O1 -g; a report fails the test that made it (halt_on_error).
# Suppressions for what lives outside this project's code (libtorch,
# OpenBLAS' OpenMP runtime, which are not instrumented) are in
# scripts/sanitizers/; anything reported in src/ is a finding to fix.
set -euo pipefail
cd "$(dirname "$0")/.."
mode="${1:-}"
case "$mode" in
  address) dir=build-asan flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined" ;;
  thread) dir=build-tsan flags="-fsanitize=thread" ;;
  *) echo "usage: bash scripts/sanitize.sh address|thread" >&2; exit 2 ;;
esac
jobs="${COADM_JOBS:-2}"
generator=()
if command -v ninja >/dev/null 2>&1; then generator=(-G Ninja); fi
if [ ! -f "$dir/CMakeCache.txt" ]; then
  cmake -S . -B "$dir" "${generator[@]}" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g -DNDEBUG" \
    -DCMAKE_CXX_FLAGS="$flags -fno-omit-frame-pointer" -DCMAKE_EXE_LINKER_FLAGS="$flags" \
    -DCOADM_BUILD_BENCH=OFF -DCOADM_BUILD_PYTHON=OFF >/dev/null
fi
only="${2:-}"
if [ -z "$only" ]; then
  cmake --build "$dir" -j "$jobs"
else
  # A test's executable has its name (fuzz_corpus_T runs fuzz_T).
  mapfile -t tests < <(ctest --test-dir "$dir" -N -R "$only" | sed -n 's/^ *Test *#[0-9]*: *//p')
  [ ${#tests[@]} -gt 0 ] || { echo "sanitize.sh: no test matches '$only'" >&2; exit 2; }
  targets=()
  for t in "${tests[@]}"; do targets+=("${t/#fuzz_corpus_/fuzz_}"); done
  cmake --build "$dir" -j "$jobs" --target "${targets[@]}"
fi
supp="$PWD/scripts/sanitizers"
export ASAN_OPTIONS="detect_leaks=1:halt_on_error=1:abort_on_error=1:suppressions=$supp/asan.supp"
export LSAN_OPTIONS="suppressions=$supp/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:suppressions=$supp/ubsan.supp"
export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:suppressions=$supp/tsan.supp"
# The baselines' learning runs (a minute each even without a sanitizer), the Python
# module (its interpreter is not instrumented) and the browser test stay out.
ctest --test-dir "$dir" --output-on-failure -j "$jobs" ${only:+-R "$only"} \
  -E 'baselines_learning|python_|view_browser'
