#!/bin/bash
# scripts/seeds_study.sh, small (the 1000-seed study of issue 9 is its long version, results in
# docs/results/seeds_issue9): 4 main-scene seeds through the first landing complete with the
# default settings, the CSV has one row per seed, and a scene the watchdog stops is counted as
# stopped (exit status 1), not lost.
# Usage (CMake runs it from the repo root): bash test/cli/seeds_study_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup seeds_study_test "$@"
bash scripts/seeds_study.sh --count 4 --duration 0.3 --jobs 2 --vibrobed "$BIN" --out "$SCRATCH/ok" \
  > "$SCRATCH/ok.out" 2>&1 || { cat "$SCRATCH/ok.out" >&2; fail "4 default seeds did not all complete"; }
grep -q "^completed 4 of 4; stopped by the watchdog 0; no output 0" "$SCRATCH/ok/summary.txt" ||
  fail "summary: $(cat "$SCRATCH/ok/summary.txt")"
[ "$(grep -c ',true,0.3,' "$SCRATCH/ok/seeds.csv")" = 4 ] || fail "seeds.csv: $(cat "$SCRATCH/ok/seeds.csv")"
# No collapse remedy at all and a tiny watchdog: every seed stops, and each is reported.
if bash scripts/seeds_study.sh --count 2 --duration 0.3 --jobs 1 --vibrobed "$BIN" --out "$SCRATCH/stop" -- \
  --set collapse.model=vcrit --set collapse.v_crit_mps=0 --set collapse.v_rebound_mps=0 \
  --set numerics.max_events_per_disk_per_ms=5 > "$SCRATCH/stop.out" 2>&1; then
  fail "stopped seeds must make the study exit non-zero"
fi
grep -q "^completed 0 of 2; stopped by the watchdog 2; no output 0" "$SCRATCH/stop/summary.txt" ||
  fail "summary of stopped seeds: $(cat "$SCRATCH/stop/summary.txt")"
[ "$(grep -c '^stopped: seed' "$SCRATCH/stop/summary.txt")" = 2 ] || fail "each stopped seed must be listed"
bash scripts/seeds_study.sh --count 1 --bogus 2> "$SCRATCH/bad.err" && fail "an unknown option must be refused"
grep -q "unknown argument '--bogus'" "$SCRATCH/bad.err" || fail "refusal: $(cat "$SCRATCH/bad.err")"
echo "seeds_study_test: OK"
