#!/bin/bash
# `vibrobed run --check-every`: the invariants are checked at the stated instants of a run
# that completes (exit 0, "ok", the same trajectory as without the checks), a run that falls
# into a Zeno cascade exits 2 with the watchdog's report, and bad values are refused.
# Usage (CMake runs it from the repo root): bash test/cli/check_every_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup check_every_test "$@"
# Collapse knobs explicit (TC + minimum rebound): the run completes whatever the defaults are.
KNOBS=(--set intruder.enabled=false --set collapse.model=tc --set collapse.tc_s=1e-5
  --set collapse.v_rebound_mps=1e-2)

# 1. A run that completes: 8 checks over 0.5 s (every 0.0625 s, exact in binary), all ok,
# exit 0. (With --check-every 0.05 --duration 0.4 the summed steps fall 5e-17 s short of 0.4
# and a 9th check is made at 0.4: the loop in src/cli/cmd_run.cpp adds up the steps.)
rc=0
"$BIN" run --scene config/main_experiment.yaml --duration 0.5 --check-every 0.0625 --json "${KNOBS[@]}" \
  > "$SCRATCH/checked.json" 2> "$SCRATCH/checked.err" || rc=$?
[ "$rc" = 0 ] || { cat "$SCRATCH/checked.err" >&2; fail "checked run exited with $rc"; }
grep -q "run: 8 invariant checks: .*: ok$" "$SCRATCH/checked.err" ||
  fail "expected '8 invariant checks ... ok', got: $(cat "$SCRATCH/checked.err")"
# The checks only read the state: same events as the unchecked run.
"$BIN" run --scene config/main_experiment.yaml --duration 0.5 --json "${KNOBS[@]}" \
  > "$SCRATCH/plain.json" 2> "$SCRATCH/plain.err" || fail "plain run exited non-zero"
events() { /usr/bin/python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); print(s["events"]["total"] if isinstance(s["events"], dict) else s["events"])' "$1"; }
a=$(events "$SCRATCH/checked.json") || fail "checked.json is not the JSON summary: $(cat "$SCRATCH/checked.json")"
b=$(events "$SCRATCH/plain.json") || fail "plain.json is not the JSON summary"
[ "$a" = "$b" ] || fail "--check-every changed the run: $a events against $b"
[ "$a" -gt 10000 ] || fail "only $a events in 0.5 s"

# 2. A Zeno cascade (v_crit rule alone, v_crit = 0, seed 4: at the first landing) exits 2.
rc=0
"$BIN" run --scene config/main_experiment.yaml --duration 1.0 --check-every 0.01 --seed 4 \
  --set intruder.enabled=false --set collapse.model=vcrit --set collapse.v_crit_mps=0 \
  --set collapse.v_rebound_mps=0 > "$SCRATCH/zeno.out" 2> "$SCRATCH/zeno.err" || rc=$?
[ "$rc" = 2 ] || fail "Zeno run exited with $rc, expected 2: $(tail -3 "$SCRATCH/zeno.err")"
grep -q "invariant checks: .*: ok$" "$SCRATCH/zeno.err" || fail "Zeno run: the checks before the stop must be ok"
grep -qi "zeno" "$SCRATCH/zeno.out" "$SCRATCH/zeno.err" || fail "Zeno run: no watchdog report"

# 3. A negative interval is refused with a one-line error.
rc=0
"$BIN" run --scene config/main_experiment.yaml --duration 0.1 --check-every -1 > /dev/null 2> "$SCRATCH/bad.err" || rc=$?
[ "$rc" != 0 ] || fail "--check-every -1 accepted"
grep -q -- "--check-every" "$SCRATCH/bad.err" || fail "error does not name --check-every: $(cat "$SCRATCH/bad.err")"
echo "check_every_test: PASS"
