#!/usr/bin/env bash
# Installs dependencies, checks formatting, builds (optimised, warnings as errors), runs
# clang-tidy and every test; then builds the engine's and the CLI's suites with AddressSanitizer
# + UBSan and runs them, and runs each libFuzzer target for a short smoke. This is the README's
# test command and what CI runs.
set -euo pipefail
cd "$(dirname "$0")/.."
./deploy/install-deps.sh
jobs=$(nproc)

echo "== clang-format check"
git ls-files '*.cpp' '*.h' | xargs clang-format --dry-run --Werror

echo "== build (RelWithDebInfo)"
cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_COMPILE_WARNING_AS_ERROR=ON >/dev/null
cmake --build build -j "$jobs"

echo "== clang-tidy (.clang-tidy) on the sources of every library and front end"
run-clang-tidy -p build -j "$jobs" -quiet "^$(pwd)/(engine|printer|server|api|cli)/" >build/clang-tidy.log 2>&1 ||
  { grep -E '(warning|error):' build/clang-tidy.log | sort -u; echo "clang-tidy failed (build/clang-tidy.log)"; exit 1; }

echo "== tests"
ctest --test-dir build --output-on-failure -j "$jobs"

echo "== AddressSanitizer + UBSan: engine unit suites and the command line"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCOUNTERSHADE_SANITIZE=ON \
  -DCOUNTERSHADE_BUILD_BENCHMARKS=OFF >/dev/null
cmake --build build-asan -j "$jobs" --target base_tests io_tests geometry_tests numerical_tests \
  ao_tests shading_tests preview_tests pipeline_tests cli_tests
ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan --output-on-failure -j "$jobs" -L '^(engine/|cli$)' -E 'Million|Timing'

echo "== libFuzzer smoke: every parser of untrusted bytes for 20 s (tests/fuzz, clang)"
FUZZ_BUILD_DIR=build-fuzz FUZZ_BUILD_JOBS="$jobs" tests/fuzz/run.sh all 20
