#!/bin/bash
# Installs what is needed, builds, and runs every test (GoogleTest, rostest, end-to-end), in the
# ROS build (build-release) and in the build without ROS (build-noros: core, analysis, io, the
# experiment layer and the `vibrobed` command line), and checks the package with catkin_lint.
# Exits non-zero when any test fails or errors.
# Usage: bash scripts/run_tests.sh   (VIBROBED_SKIP_NOROS=1: the ROS build only)
set -eo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
bash scripts/install_deps.sh
export PATH=/usr/bin:/bin:$PATH
status=0

# catkin's conventions: -W1 must report nothing.
echo "run_tests: catkin_lint -W1"
lint=$(catkin_lint -W1 . 2>&1 | grep -v "rosdep" || true)
echo "$lint"
echo "$lint" | grep -q "found 0 problems" || { echo "run_tests: catkin_lint found problems"; status=1; }

# --- the build without ROS (quick: its own unit tests, the layering check, a CLI smoke test) ---
if [ "${VIBROBED_SKIP_NOROS:-0}" != 1 ]; then
  echo "run_tests: build without ROS (build-noros)"
  VIBROBED_BUILD_DIR=build-noros bash scripts/build.sh -DVIBROBED_WITH_ROS=OFF
  cmake --build build-noros --target experiment_tests -- -j"$(nproc)"
  (cd build-noros && ctest --output-on-failure -R "experiment_tests|layering_check" --timeout 900) || status=$?
  bash test/cli/noros_smoke.sh build-noros/vibrobed build-noros/cli_smoke || status=$?
fi

# --- the ROS build: everything ---
bash scripts/build.sh
export ROS_HOME=$ROOT/build-release/ros_home
mkdir -p "$ROS_HOME"
cmake --build build-release --target tests -- -j"$(nproc)"
# shellcheck disable=SC1091
source build-release/devel/setup.bash
rm -rf build-release/test_results
cd build-release
ctest --output-on-failure -j2 --timeout 900 || status=$?

# --- catkin_make install (issue 11): a copy of this checkout as the only package of a scratch
# workspace, in a clean environment (nothing sourced: Debian's ROS is in /usr), must configure,
# build and install, and the installed package must be found by rospack and its `vibrobed`
# must run. VIBROBED_SKIP_CATKIN_INSTALL=1 skips it; the log is build-release/catkin_install.log.
if [ "${VIBROBED_SKIP_CATKIN_INSTALL:-0}" != 1 ]; then
  echo "run_tests: catkin_make install in a scratch workspace"
  WS=$(mktemp -d /tmp/vibrobed-catkin-ws.XXXXXX)
  mkdir -p "$WS/src/vibrobed"
  (cd "$ROOT" && tar --exclude='./build-*' --exclude=./.git -cf - .) | tar -xf - -C "$WS/src/vibrobed"
  # shellcheck disable=SC2016
  env -i PATH=/usr/bin:/bin HOME="$HOME" ROS_HOME="$ROS_HOME" bash -ec '
    cd "$1"
    catkin_make install -DCATKIN_ENABLE_TESTING=OFF -j2
    source install/setup.bash
    [ "$(rospack find vibrobed)" = "$1/install/share/vibrobed" ]
    [ -x install/lib/vibrobed/vibrobed_node ]
    install/lib/vibrobed/vibrobed run --scene install/share/vibrobed/config/main_experiment.yaml \
      --duration 0.05 > /dev/null' _ "$WS" > "$ROOT/build-release/catkin_install.log" 2>&1 || {
    tail -20 "$ROOT/build-release/catkin_install.log"
    echo "run_tests: catkin_make install FAILED (log: build-release/catkin_install.log)"
    status=1
  }
  rm -rf "$WS"
fi
# catkin's own verdict over the result files. Its "Summary: N tests" is not the number of test
# cases: it adds up the tests attribute of both the <testsuites> root and every <testsuite> of
# a GoogleTest file (each case twice), and a rostest writes two files for the same cases
# (rostest-*.xml and rosunit-*.xml). The count printed after it is the true one.
catkin_test_results test_results || status=$?
# Test cases that ran: each <testcase> of the GoogleTest files (gtest-*.xml) and of the
# rostests (rosunit-*.xml; rostest-*.xml repeats them), plus one per CLI shell test.
/usr/bin/python3 - test_results "$(ctest -N -R '^cli_' | grep -c 'Test *#')" <<'PY' || status=$?
import glob, os, sys
import xml.etree.ElementTree as ET
ran = failed = 0
per_file = []
for path in sorted(glob.glob(os.path.join(sys.argv[1], "**", "*.xml"), recursive=True)):
    name = os.path.basename(path)
    if not (name.startswith("gtest-") or name.startswith("rosunit-")):
        continue
    cases = [c for c in ET.parse(path).getroot().iter("testcase") if c.get("status", "run") == "run"]
    bad = sum(1 for c in cases if c.find("failure") is not None or c.find("error") is not None)
    ran += len(cases)
    failed += bad
    per_file.append("%s %d" % (name[:-4], len(cases)))
cli = int(sys.argv[2])
print("run_tests.sh: %d test cases ran (%s, cli shell tests %d), %d failed"
      % (ran + cli, ", ".join(per_file), cli, failed))
PY
exit $status
