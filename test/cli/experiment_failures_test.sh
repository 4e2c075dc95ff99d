#!/bin/bash
# `vibrobed experiment` when trials fail: a bed resting on a still floor (Gamma = 0) with the
# TC model alone and no minimum rebound falls into a Zeno cascade within 0.25 s (docs/engine.md);
# the watchdog stops the trial, the experiment exits 3, lists the trial in failures.txt with
# the watchdog's report, and leaves no half-written bag.
# Usage (CMake runs it from the repo root): bash test/cli/experiment_failures_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup experiment_failures_test "$@"
rc=0
"$BIN" experiment --scene config/main_experiment.yaml --trials 1 --diameters 3 --masses 1 --duration 0.4 \
  --set intruder.insert_time_s=0.05 --set vibration.gamma=0 --set collapse.model=tc --set collapse.tc_s=1e-5 \
  --set collapse.v_rebound_mps=0 --set numerics.max_events_per_disk_per_ms=100 --out "$SCRATCH/exp" --jobs 1 \
  > "$SCRATCH/exp.out" 2> "$SCRATCH/exp.err" || rc=$?
[ "$rc" = 3 ] || { tail -3 "$SCRATCH/exp.err" >&2; fail "experiment exited with $rc, expected 3 (a failed trial)"; }
[ -s "$SCRATCH/exp/failures.txt" ] || fail "no failures.txt"
[ "$(wc -l < "$SCRATCH/exp/failures.txt" | tr -d ' ')" = 1 ] || fail "failures.txt: expected 1 line, got: $(cat "$SCRATCH/exp/failures.txt")"
grep -q "trial_0000.bag.*Zeno" "$SCRATCH/exp/failures.txt" || fail "failures.txt lacks the trial and the watchdog report: $(cat "$SCRATCH/exp/failures.txt")"
[ -z "$(find "$SCRATCH/exp" -name '*.tmp')" ] || fail "a half-written bag was left behind"
echo "experiment_failures_test: PASS"
