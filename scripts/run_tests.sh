#!/bin/bash
# Installs what is needed, builds, and runs every test (GoogleTest and rostest).
# Exits non-zero when any test fails or errors.
set -eo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
bash scripts/install_deps.sh
bash scripts/build.sh
export PATH=/usr/bin:/bin:$PATH
export ROS_HOME=$ROOT/build-release/ros_home
mkdir -p "$ROS_HOME"
cmake --build build-release --target tests -- -j"$(nproc)"
# shellcheck disable=SC1091
source build-release/devel/setup.bash
rm -rf build-release/test_results
cd build-release
status=0
ctest --output-on-failure -j2 --timeout 900 || status=$?
# catkin's own verdict over the result files (a rostest counts twice: rostest-*.xml and rosunit-*.xml)
catkin_test_results test_results || status=$?
exit $status
