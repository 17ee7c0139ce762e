#!/usr/bin/env bash
# Runs the libFuzzer targets for a given time each and prints, per target, the executions, the
# rate, the coverage reached and what it found.
#
#   tests/fuzz/run.sh TARGET|all SECONDS      e.g. tests/fuzz/run.sh ply 300, run.sh all 20
#
# TARGET is ply, obj, off, stl, drc, wrl, params, multipart or device_id (or fuzz_<name>). The
# instrumented build lives in $FUZZ_BUILD_DIR (default build-fuzz, configured with clang on first
# use; only the fuzz targets are built). The committed seeds in tests/fuzz/corpus/<target> are
# read, never written; what a run discovers goes to $FUZZ_BUILD_DIR/fuzz-corpus/<target>, and
# crashing inputs to $FUZZ_BUILD_DIR/fuzz-artifacts/<target>/ (add them to the seeds with a
# regression test once fixed). Exits 1 when any target found a crash, leak, timeout or OOM.
set -euo pipefail
cd "$(dirname "$0")/../.."

all_targets=(ply obj off stl drc wrl params multipart device_id)
if [ $# -ne 2 ] || ! [[ "$2" =~ ^[0-9]+$ ]]; then
  echo "usage: $0 TARGET|all SECONDS   (targets: ${all_targets[*]})" >&2
  exit 2
fi
if [ "$1" = all ]; then
  targets=("${all_targets[@]}")
else
  targets=("${1#fuzz_}")
  if [[ ! " ${all_targets[*]} " =~ " ${targets[0]} " ]]; then
    echo "unknown target '$1' (targets: ${all_targets[*]})" >&2
    exit 2
  fi
fi
seconds=$2
build=${FUZZ_BUILD_DIR:-build-fuzz}

# Longest input per target: enough for a small mesh or body with room to mutate, short enough
# that every execution stays fast.
max_len() {
  case $1 in
    device_id) echo 1024 ;;
    params | multipart) echo 4096 ;;
    *) echo 8192 ;;
  esac
}

if [ ! -f "$build/CMakeCache.txt" ]; then
  cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
    -DCMAKE_C_COMPILER=clang -DCMAKE_CXX_COMPILER=clang++ -DCOUNTERSHADE_BUILD_FUZZERS=ON \
    -DCOUNTERSHADE_BUILD_TESTS=OFF -DCOUNTERSHADE_BUILD_BENCHMARKS=OFF \
    -DCMAKE_COMPILE_WARNING_AS_ERROR=ON >/dev/null
fi
# A target that does not build is a failure of this run, not a target skipped.
if ! cmake --build "$build" -j "${FUZZ_BUILD_JOBS:-$(nproc)}" --target "${targets[@]/#/fuzz_}" \
  >"$build/fuzz-build.log" 2>&1; then
  grep -v -e '^\[' -e '^-- ' "$build/fuzz-build.log" | tail -40
  echo "the fuzz targets did not build ($build/fuzz-build.log)" >&2
  exit 1
fi

export ASAN_OPTIONS=detect_leaks=1:allocator_may_return_null=0:handle_abort=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
failed=0
printf '%-10s %8s %12s %9s %6s %7s %8s  %s\n' target seconds runs execs/s cov features rss_mb found
for t in "${targets[@]}"; do
  work="$build/fuzz-corpus/$t"
  artifacts="$build/fuzz-artifacts/$t"
  log="$build/fuzz-logs/$t.log"
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  before=$(find "$artifacts" -type f | wc -l)
  status=0
  "$build/tests/fuzz/fuzz_$t" -max_total_time="$seconds" -max_len="$(max_len "$t")" \
    -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 -artifact_prefix="$artifacts/" \
    "$work" "tests/fuzz/corpus/$t" >"$log" 2>&1 || status=$?
  after=$(find "$artifacts" -type f | wc -l)
  stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -1; }
  runs=$(stat number_of_executed_units)
  rate=$(stat average_exec_per_sec)
  rss=$(stat peak_rss_mb)
  cov=$({ grep -ao 'cov: [0-9]*' "$log" || true; } | tail -1 | cut -d' ' -f2)
  ft=$({ grep -ao 'ft: [0-9]*' "$log" || true; } | tail -1 | cut -d' ' -f2)
  found="nothing"
  if [ "$status" -ne 0 ] || [ "$after" -gt "$before" ]; then
    failed=1
    found="$((after - before)) new artifact(s) in $artifacts (exit $status; log $log)"
  fi
  printf '%-10s %8s %12s %9s %6s %7s %8s  %s\n' "$t" "$seconds" "${runs:-?}" "${rate:-?}" \
    "${cov:-?}" "${ft:-?}" "${rss:-?}" "$found"
  if [ "$status" -ne 0 ]; then
    grep -a -m1 -A12 -E 'FUZZ FINDING|ERROR: (AddressSanitizer|libFuzzer|LeakSanitizer)|runtime error' \
      "$log" | sed 's/^/    /' || true
  fi
done
exit $failed
