#!/bin/bash
# `vibrobed experiment` under faults (issue 10 part 2):
# 1. SIGINT (timeout -s INT) mid-run: exit 130 with one line, no *.tmp left; a resume completes
#    to bags whose SHA-256 equal an uninterrupted run's.
# 2. A full disk (a 200 KiB tmpfs; skipped with a message where mount is not permitted): exit 5
#    with one "I/O error" line, no summary, no *.tmp left, failures.txt lists no trial; with
#    the space grown, a resume completes to the uninterrupted run's bags.
# Usage (CMake runs it from the repo root): bash test/cli/experiment_faults_integrity_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup experiment_faults_integrity_test "$@"
ARGS=(experiment --scene config/main_experiment.yaml --trials 20 --diameters 1,3 --masses 1
  --duration 0.8 --seed 9 --jobs 2 --set collapse.model=tc --set collapse.tc_s=1e-5
  --set collapse.v_rebound_mps=1e-2)
sums() { (cd "$1/bags" && find . -name '*.bag' | sort | xargs sha256sum); }

"$BIN" "${ARGS[@]}" --out "$SCRATCH/clean" > /dev/null 2> "$SCRATCH/clean.err" ||
  { tail -3 "$SCRATCH/clean.err" >&2; fail "uninterrupted run failed"; }

# 1. SIGINT after 1.5 s (the clean run takes several seconds on this machine).
rc=0
timeout --preserve-status -s INT 1.5 "$BIN" "${ARGS[@]}" --out "$SCRATCH/int" > /dev/null 2> "$SCRATCH/int.err" || rc=$?
if [ "$rc" = 0 ]; then
  echo "experiment_faults_integrity_test: note: the run finished before SIGINT; interrupt not exercised"
else
  [ "$rc" = 130 ] || fail "interrupted run exited $rc, expected 130: $(tail -2 "$SCRATCH/int.err")"
  # The handler's line, then the closing line. timeout(1) sends SIGINT twice (to the child,
  # then to its process group); the copy once made the handler _exit at once without the
  # closing line (interrupt.cpp now takes a copy within 0.5 s for the same request).
  grep -q "vibrobed: stopping: files in progress are not kept" "$SCRATCH/int.err" ||
    fail "no interrupt line: $(tail -2 "$SCRATCH/int.err")"
  grep -q "^vibrobed: interrupted by signal 2 after [0-9]* new trial(s); [0-9]* finished trial(s) are in the manifest" \
    "$SCRATCH/int.err" || fail "no closing line: $(tail -2 "$SCRATCH/int.err")"
fi
[ -z "$(find "$SCRATCH/int" -name '*.tmp')" ] || fail "temporary files left: $(find "$SCRATCH/int" -name '*.tmp')"
n_before=$(find "$SCRATCH/int/bags" -name '*.bag' | wc -l)
"$BIN" "${ARGS[@]}" --out "$SCRATCH/int" > /dev/null 2> "$SCRATCH/resume.err" ||
  { tail -3 "$SCRATCH/resume.err" >&2; fail "resume failed"; }
[ "$(sums "$SCRATCH/int")" = "$(sums "$SCRATCH/clean")" ] || fail "resumed bags differ from the uninterrupted run's"
echo "experiment_faults_integrity_test: SIGINT: exit $rc with $n_before of 40 bags; resume identical"

# 2. Full disk.
MNT=$SCRATCH/small
mkdir -p "$MNT"
if ! mount -t tmpfs -o size=200k tmpfs "$MNT" 2> /dev/null; then
  echo "experiment_faults_integrity_test: note: cannot mount a tmpfs here (not root?); full-disk case skipped"
  exit 0
fi
trap 'umount "$MNT" 2>/dev/null || true' EXIT
rc=0
timeout -s KILL 120 "$BIN" "${ARGS[@]}" --out "$MNT/exp" > "$SCRATCH/full.out" 2> "$SCRATCH/full.err" || rc=$?
[ "$rc" = 5 ] || fail "full disk: exit $rc, expected 5: $(tail -3 "$SCRATCH/full.err")"
grep -q "^vibrobed: I/O error: cannot write .*\.bag\.tmp.*no space left on device" "$SCRATCH/full.err" ||
  fail "full disk: no one-line I/O error: $(tail -3 "$SCRATCH/full.err")"
[ ! -s "$SCRATCH/full.out" ] || fail "full disk: a summary was printed: $(cat "$SCRATCH/full.out")"
[ -z "$(find "$MNT/exp" -name '*.tmp')" ] || fail "full disk: temporary files left"
[ ! -s "$MNT/exp/failures.txt" ] || fail "full disk: trials listed as failures: $(cat "$MNT/exp/failures.txt")"
# Space freed: the resume completes to the uninterrupted run's bags.
mount -o remount,size=64m "$MNT" || fail "cannot grow the tmpfs"
"$BIN" "${ARGS[@]}" --out "$MNT/exp" > /dev/null 2> "$SCRATCH/full_resume.err" ||
  { tail -3 "$SCRATCH/full_resume.err" >&2; fail "resume after the full disk failed"; }
[ "$(sums "$MNT/exp")" = "$(sums "$SCRATCH/clean")" ] || fail "bags after the full disk and resume differ"
echo "experiment_faults_integrity_test: full disk: exit 5 with one line; resume identical"
