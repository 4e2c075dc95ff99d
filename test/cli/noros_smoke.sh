#!/bin/bash
# Smoke test of the `vibrobed` command line built without ROS (-DVIBROBED_WITH_ROS=OFF): every
# subcommand is there, `run` works, and `experiment` names the formats this build has instead
# of failing obscurely. (Not a *_test.sh: the ROS build's pipeline test covers the rest.)
# Usage: bash test/cli/noros_smoke.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup noros_smoke "$@"
for sub in run experiment analyze wavelength tradeoff; do
  "$BIN" "$sub" --help > /dev/null || fail "no subcommand $sub"
done
"$BIN" run --scene config/main_experiment.yaml --duration 0.2 --json > "$SCRATCH/run.json" ||
  fail "run exited non-zero"
grep -q '"completed": true' "$SCRATCH/run.json" || fail "run did not complete: $(cat "$SCRATCH/run.json")"
rc=0
"$BIN" experiment --trials 1 --diameters 3 --masses 1 --duration 0.7 --format bag \
  --out "$SCRATCH/exp" 2> "$SCRATCH/exp.err" || rc=$?
[ "$rc" != 0 ] || fail "experiment --format bag succeeded without ROS"
[ "$(wc -l < "$SCRATCH/exp.err")" = 1 ] || fail "expected a one-line error, got: $(cat "$SCRATCH/exp.err")"
grep -q "not available in this build" "$SCRATCH/exp.err" || fail "unclear error: $(cat "$SCRATCH/exp.err")"
echo "noros_smoke: ok"
