# Shared set-up of the command-line shell tests (sourced, not run): Debian's python3 and ROS
# tools first on the PATH, the binary and a fresh scratch folder from the two arguments every
# test takes (CMake passes them), the repository root as the working folder, and fail().
# Usage, in test/cli/NAME_test.sh:
#   source "$(dirname "$0")/lib.sh"
#   cli_test_setup NAME_test "$@"     # sets BIN, SCRATCH, ROOT

cli_test_setup() {
  TEST_NAME=$1
  shift
  export PATH=/usr/bin:/bin:$PATH
  BIN=$(readlink -f "${1:?usage: $TEST_NAME.sh VIBROBED_BINARY SCRATCH_DIR}")
  SCRATCH=${2:?usage: $TEST_NAME.sh VIBROBED_BINARY SCRATCH_DIR}
  ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)
  cd "$ROOT"
  rm -rf "$SCRATCH"
  mkdir -p "$SCRATCH"
}

# One line naming the test and what failed, exit status 1.
fail() {
  echo "$TEST_NAME: FAIL: $*" >&2
  exit 1
}
