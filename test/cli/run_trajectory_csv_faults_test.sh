#!/bin/bash
# `vibrobed run --trajectory-csv FILE` streams FILE.tmp and renames it to FILE at the end
# (issue 10 part 1): whatever stops the run leaves nothing under FILE and no FILE.tmp.
# 1. A complete run: FILE with 101 floor rows (100 Hz over 1 s), no temporary file.
# 2. SIGINT (timeout -s INT) during a 300 s run: exit 130 with the closing line, no file.
# 3. A full disk (a 64 KiB tmpfs) and 4. a read-only folder (a read-only tmpfs): exit 5 with
#    one "I/O error" line naming FILE.tmp, no file. (3 and 4 are skipped with a message where
#    mount is not permitted.)
# Usage (CMake runs it from the repo root): bash test/cli/run_trajectory_csv_faults_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup run_trajectory_csv_faults_test "$@"
RUN=(run --scene config/main_experiment.yaml --set intruder.diameter_ratio=15 --snapshot-every 0.25)
# Nothing under the final name and no temporary file next to it.
no_file() {  # DIR WHAT
  [ -z "$(find "$1" -name 't.csv*')" ] || fail "$2: files left: $(find "$1" -name 't.csv*')"
}

# 1. Complete.
mkdir -p "$SCRATCH/ok"
"$BIN" "${RUN[@]}" --duration 1 --trajectory-csv "$SCRATCH/ok/t.csv" > /dev/null 2> "$SCRATCH/ok.err" ||
  fail "complete run failed: $(tail -2 "$SCRATCH/ok.err")"
[ "$(grep -c '^[^#]*,floor,' "$SCRATCH/ok/t.csv")" = 101 ] || fail "complete run: expected 101 floor rows"
[ "$(find "$SCRATCH/ok" -name '*.tmp' | wc -l)" = 0 ] || fail "complete run: temporary file left"

# 2. SIGINT: a 300 s run cannot end within 2 s (about 30 s on the 2-core VM), so the signal lands.
mkdir -p "$SCRATCH/int"
rc=0
timeout --preserve-status -s INT 2 "$BIN" "${RUN[@]}" --duration 300 --trajectory-csv "$SCRATCH/int/t.csv" \
  > "$SCRATCH/int.out" 2> "$SCRATCH/int.err" || rc=$?
[ "$rc" = 130 ] || fail "SIGINT: exit $rc, expected 130: $(tail -2 "$SCRATCH/int.err")"
grep -q "^vibrobed: interrupted by signal 2; no trajectory file written" "$SCRATCH/int.err" ||
  fail "SIGINT: no closing line: $(tail -2 "$SCRATCH/int.err")"
no_file "$SCRATCH/int" "SIGINT"
echo "run_trajectory_csv_faults_test: complete run and SIGINT ok"

# 3. and 4. need mounts.
MNT=$SCRATCH/mnt
mkdir -p "$MNT"
if ! mount -t tmpfs -o size=64k tmpfs "$MNT" 2> /dev/null; then
  echo "run_trajectory_csv_faults_test: note: cannot mount a tmpfs here (not root?); full-disk and read-only cases skipped"
  exit 0
fi
trap 'umount "$MNT" 2>/dev/null || true' EXIT
rc=0
"$BIN" "${RUN[@]}" --duration 3 --trajectory-csv "$MNT/t.csv" > "$SCRATCH/full.out" 2> "$SCRATCH/full.err" || rc=$?
[ "$rc" = 5 ] || fail "full disk: exit $rc, expected 5: $(tail -2 "$SCRATCH/full.err")"
[ "$(grep -c . "$SCRATCH/full.err")" = 1 ] || fail "full disk: not one line: $(cat "$SCRATCH/full.err")"
grep -q "^vibrobed: I/O error: cannot write '$MNT/t.csv.tmp': No space left on device" "$SCRATCH/full.err" ||
  fail "full disk: unexpected message: $(cat "$SCRATCH/full.err")"
no_file "$MNT" "full disk"

umount "$MNT"
mount -t tmpfs -o size=1m,ro tmpfs "$MNT" || fail "cannot mount a read-only tmpfs"
rc=0
"$BIN" "${RUN[@]}" --duration 2 --trajectory-csv "$MNT/t.csv" > "$SCRATCH/ro.out" 2> "$SCRATCH/ro.err" || rc=$?
[ "$rc" = 5 ] || fail "read-only: exit $rc, expected 5: $(tail -2 "$SCRATCH/ro.err")"
[ "$(cat "$SCRATCH/ro.err")" = "vibrobed: I/O error: cannot create '$MNT/t.csv.tmp': Read-only file system" ] ||
  fail "read-only: unexpected message: $(cat "$SCRATCH/ro.err")"
[ ! -s "$SCRATCH/ro.out" ] || fail "read-only: a summary was printed"
no_file "$MNT" "read-only"
echo "run_trajectory_csv_faults_test: full disk and read-only folder: exit 5 with one line, no file"
