#!/bin/bash
# Configures and builds vibrobed (Release) into ./build-release, with the devel space in
# build-release/devel (not ./build: rosrun ignores executables below <package>/build/).
# Usage: bash scripts/build.sh [extra cmake args]
set -eo pipefail
cd "$(dirname "$0")/.."
export PATH=/usr/bin:/bin:$PATH   # Debian's python3 (catkin_pkg, empy), not a pyenv one
BUILD=${VIBROBED_BUILD_DIR:-build-release}
cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release "$@" > "$BUILD.configure.log" 2>&1 || {
  cat "$BUILD.configure.log"; exit 1; }
# catkin tools (catkin_lint, catkin build) must not take the build folder for package content.
touch "$BUILD/CATKIN_IGNORE"
cmake --build "$BUILD" -- -j"$(nproc)"
