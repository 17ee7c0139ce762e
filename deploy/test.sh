#!/usr/bin/env bash
# Installs dependencies, checks formatting, builds (optimised, warnings as errors), runs
# clang-tidy and every test; then builds the engine's suites with AddressSanitizer
# + UBSan and runs them, and runs each libFuzzer target for a short smoke. This is the README's
# test command and what CI runs.
set -euo pipefail
cd "$(dirname "$0")/.."
started=$SECONDS
stage_started=$SECONDS
stage_name="install-deps"
timings=()
# stage NAME: ends the stage running (its minutes go to the summary at the end) and starts NAME.
stage() {
  local took=$((SECONDS - stage_started))
  timings+=("$(printf '%3d min %02d s  %s' $((took / 60)) $((took % 60)) "$stage_name")")
  stage_name=$1
  stage_started=$SECONDS
  echo "== $1"
}
./deploy/install-deps.sh
jobs=$(nproc)
# CI's optimised builds keep line tables only (-g1): a failing test's backtrace still has files
# and lines, and a build takes about a fifth less CPU than with full debug information.
line_tables=(-DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG")

stage "clang-format check"
git ls-files '*.cpp' '*.h' | xargs clang-format --dry-run --Werror

stage "build (RelWithDebInfo, -g1)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_COMPILE_WARNING_AS_ERROR=ON \
  "${line_tables[@]}" >/dev/null
cmake --build build -j "$jobs"

stage "clang-tidy"
run-clang-tidy -p build -j "$jobs" -quiet "^$(pwd)/(engine|printer|server|api|cli)/" >build/clang-tidy.log 2>&1 ||
  { grep -E '(warning|error):' build/clang-tidy.log | sort -u; echo "clang-tidy failed (build/clang-tidy.log)"; exit 1; }

stage "tests"
ctest --test-dir build --output-on-failure -j "$jobs"

stage "ASan+UBSan build and tests"
# -O1, as the sanitizers' documentation recommends: reports stay exact and it builds faster.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOUNTERSHADE_SANITIZE=ON \
  -DCOUNTERSHADE_BUILD_BENCHMARKS=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG" >/dev/null
# The engine's suites only: the CLI's suite would add the CLI and the printer library built
# again (about 2.5 min of the 30 CI has), for a front end whose parameter parsing the pipeline
# suite's Params tests run under the sanitizers too.
cmake --build build-asan -j "$jobs" --target base_tests io_tests geometry_tests numerical_tests \
  ao_tests shading_tests packing_tests calibration_tests preview_tests pipeline_tests
# Left out: the million-vertex timing, and the calibration fits (16 to 25 s each optimised,
# 90 s under the sanitizers: hundreds of heat blurs of the plate, code that the numerical and
# shading suites run under the sanitizers too); the plate, its photo's registration and the
# plate model stay in. Also left out: the packer's two searches of whole beds (39 and 22 s
# under the sanitizers, 5 s optimised: the same placement code as the packing suite's smaller
# cases, which stay in).
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  LSAN_OPTIONS=suppressions="$(pwd)/tests/lsan.supp" ctest --test-dir build-asan --output-on-failure -j "$jobs" -L '^engine/' \
  -E 'Million|Timing|RadiusFitTest|FitGivesBackTheRadius|PartsGoSideBySideBeforeTheyStack|RealScansEndUpAtLeastTheGapApart'

stage "libFuzzer smoke: every parser of untrusted bytes for 10 s (tests/fuzz, clang)"
FUZZ_BUILD_DIR=build-fuzz FUZZ_BUILD_JOBS="$jobs" tests/fuzz/run.sh all 10

stage "done"
printf '%s\n' "${timings[@]}"
echo "all stages: $(((SECONDS - started) / 60)) min $(((SECONDS - started) % 60)) s"
