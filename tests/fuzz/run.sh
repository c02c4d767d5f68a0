#!/usr/bin/env bash
# Builds the libFuzzer harnesses with clang (ASan + UBSan + libFuzzer, build-fuzz/) and runs
# each for FUZZ_SECONDS (default 60) on a copy of its committed seed corpus, FUZZ_JOBS at a
# time (default 2). Fails on any crash, sanitizer report, leak, timeout or out-of-memory;
# the reproducer is kept in build-fuzz/fuzz-artifacts/. See docs/reliability.md.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds="${FUZZ_SECONDS:-60}"
jobs="${FUZZ_JOBS:-2}"
build="${FUZZ_BUILD_DIR:-build-fuzz}"
cxx="${FUZZ_CXX:-clang++-14}"   # Debian 12's clang-14 (scripts/install-deps.sh)
targets=(ngsim_official ngsim_subset scenario model config)

# -O1 with line tables only, as OSS-Fuzz builds its targets: enough for symbolised reports, and
# much faster to compile than -O2 -g (measured on the ASan build: docs/reliability.md).
cmake -S . -B "$build" -DCMAKE_CXX_COMPILER="$cxx" -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -gline-tables-only -DNDEBUG" \
  -DSAFELANE_FUZZ=ON -DSAFELANE_SANITIZE=ON -DSAFELANE_BUILD_EXAMPLES=OFF -DSAFELANE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build "$build" --target fuzz_targets -j "${FUZZ_BUILD_JOBS:-2}"

work="$build/fuzz-work"
artifacts="$build/fuzz-artifacts"
rm -rf "$work"
mkdir -p "$work" "$artifacts"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:symbolize=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

run_one() {
  local t="$1"
  mkdir -p "$work/$t"
  cp tests/fuzz/corpus/"$t"/* "$work/$t"/
  if "$build/bin/fuzz_$t" -max_total_time="$seconds" -max_len=16384 -timeout=20 -rss_limit_mb=2048 \
       -print_final_stats=1 -artifact_prefix="$artifacts/$t-" "$work/$t" >"$work/$t.log" 2>&1; then
    echo "fuzz_$t: ok ($(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$t.log" | grep -o '[0-9]*$') runs in ${seconds} s, corpus $(ls "$work/$t" | wc -l) inputs)"
  else
    echo "fuzz_$t: FAILED (log $work/$t.log, reproducer in $artifacts/)"
    tail -60 "$work/$t.log"
    return 1
  fi
}

status=0
pids=()
names=()
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  if [ ${#pids[@]} -ge "$jobs" ]; then
    wait "${pids[0]}" || status=1
    pids=("${pids[@]:1}")
    names=("${names[@]:1}")
  fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
exit $status
