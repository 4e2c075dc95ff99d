#!/bin/bash
# Builds the ROS-free core, scene loader and their tests with AddressSanitizer and
# UndefinedBehaviorSanitizer (Debug, -DVIBROBED_SANITIZE=ON) into ./build-asan and runs the
# scene-loader tests (io_tests: loader and fuzz) and the engine extremes
# (core_tests --gtest_filter='Extremes*': extremes, property over random scenes, convergence).
# Exits non-zero when a test fails or a sanitizer reports an error. Took about 11 minutes on
# 2 cores (5 of them building) with the watchdog at 2000, when the resting-bed test alone took
# 4 (docs/tradeoff.md); with the default 500 that test stops within a second of Release time.
# Usage: bash scripts/sanitize.sh [extra gtest args for core_tests]
#   VIBROBED_ASAN_BUILD_DIR (default build-asan), VIBROBED_TEST_TIME_SCALE (default 40: the
#   extremes' wall-clock safety net is scaled by it, Debug + ASan is 10-40x slower).
set -eo pipefail
cd "$(dirname "$0")/.."
export PATH=/usr/bin:/bin:$PATH
BUILD=${VIBROBED_ASAN_BUILD_DIR:-build-asan}
mkdir -p "$BUILD"
cmake -S . -B "$BUILD" -DVIBROBED_WITH_ROS=OFF -DVIBROBED_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug \
  > "$BUILD/configure.log" 2>&1 || { cat "$BUILD/configure.log"; exit 1; }
cmake --build "$BUILD" --target io_tests core_tests -- -j"$(nproc)"
export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1:strict_string_checks=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export VIBROBED_TEST_TIME_SCALE=${VIBROBED_TEST_TIME_SCALE:-40}
status=0
start=$(date +%s)
"$BUILD/io_tests" || status=$?
"$BUILD/core_tests" --gtest_filter='Extremes*' "$@" || status=$?
echo "sanitize.sh: $(( $(date +%s) - start )) s of tests, exit status $status"
exit $status
