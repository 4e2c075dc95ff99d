#!/bin/bash
# `vibrobed experiment` when its folder is read-only or vanishes mid-run (issue 10 part 2):
# exit 5 with one "vibrobed: I/O error: ..." line and no summary, no temporary file, no trial
# in the manifest that is not complete on disk; a resume then completes to bags whose SHA-256
# equal an uninterrupted run's.
# 1. Read-only: shard 0/2 of the trials is run into a tmpfs, the tmpfs is remounted read-only,
#    the whole run is started (it must refuse, leaving the manifest as it was), the tmpfs is made
#    writable again and the run resumes the other shard. (Skipped with a message where mount is
#    not permitted.)
# 2. Vanished: the folder is deleted (rm -rf) as soon as the first bag is in it, while the run
#    goes on; rerunning the command completes it.
# Usage (CMake runs it from the repo root): bash test/cli/experiment_folder_faults_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup experiment_folder_faults_test "$@"
ARGS=(experiment --scene config/main_experiment.yaml --trials 12 --diameters 1,3 --masses 1
  --duration 0.8 --seed 5 --set collapse.model=tc --set collapse.tc_s=1e-5
  --set collapse.v_rebound_mps=1e-2)
J2=(--jobs 2)
sums() { (cd "$1/bags" && find . -name '*.bag' | sort | xargs sha256sum); }
# The one-line I/O error of a faulted run, in FILE.err; FILE.out (stdout) empty.
one_io_error() {  # BASENAME WHAT PATTERN
  [ "$(grep -c . "$1.err")" = 1 ] || fail "$2: expected one line on stderr, got: $(cat "$1.err")"
  grep -q "^vibrobed: I/O error: .*$3" "$1.err" || fail "$2: not an I/O error line with '$3': $(cat "$1.err")"
  [ ! -s "$1.out" ] || fail "$2: a summary was printed: $(cat "$1.out")"
}

"$BIN" "${ARGS[@]}" "${J2[@]}" --out "$SCRATCH/clean" > /dev/null 2> "$SCRATCH/clean.err" ||
  { tail -3 "$SCRATCH/clean.err" >&2; fail "uninterrupted run failed"; }
[ "$(find "$SCRATCH/clean/bags" -name '*.bag' | wc -l)" = 24 ] || fail "uninterrupted run: not 24 bags"

# 2. Vanished mid-run (first: it needs no mount).
V=$SCRATCH/vanish
rc=0
"$BIN" "${ARGS[@]}" --jobs 1 --out "$V" > "$SCRATCH/vanish.out" 2> "$SCRATCH/vanish.err" &
pid=$!
while kill -0 "$pid" 2> /dev/null && [ -z "$(find "$V/bags" -name '*.bag' 2> /dev/null | head -1)" ]; do
  sleep 0.05
done
# New files may appear while rm works: delete until the folder is gone.
while [ -e "$V" ]; do rm -rf "$V" 2> /dev/null || true; done
wait "$pid" || rc=$?
# One trial takes ~0.3 s on one thread and 23 were still to run: the run cannot have ended.
[ "$rc" = 5 ] || fail "vanished folder: exit $rc, expected 5: $(tail -3 "$SCRATCH/vanish.err")"
# (without the start line and the progress bar)
tr '\r' '\n' < "$SCRATCH/vanish.err" | grep -v "^experiment: \|^\[[#.]*\] \|^ *$" > "$SCRATCH/vanish_last.err" || true
# Which line depends on the race with rm: when the run stops while rm is still deleting, the
# folder still exists and the line is the ordinary fault's ("stopped, K finished trial(s)");
# once it is gone, "no longer exists". Both are one I/O error line with exit 5, and the rerun
# below must match the uninterrupted run either way.
one_io_error "$SCRATCH/vanish_last" "vanished folder" \
  "stopped: the folder $V no longer exists\|stopped, [0-9]* finished trial(s) are in the manifest"
cp "$SCRATCH/vanish.out" "$SCRATCH/vanish_last.out"
[ ! -e "$V" ] || fail "vanished folder: the run made it again: $(find "$V" | head)"
"$BIN" "${ARGS[@]}" "${J2[@]}" --out "$V" > /dev/null 2> "$SCRATCH/vanish_resume.err" ||
  { tail -3 "$SCRATCH/vanish_resume.err" >&2; fail "rerun after the vanished folder failed"; }
[ "$(sums "$V")" = "$(sums "$SCRATCH/clean")" ] || fail "vanished folder: rerun bags differ from the uninterrupted run's"
echo "experiment_folder_faults_test: vanished folder: exit 5 with one line; rerun identical"

# 1. Read-only.
MNT=$SCRATCH/mnt
mkdir -p "$MNT"
if ! mount -t tmpfs -o size=64m tmpfs "$MNT" 2> /dev/null; then
  echo "experiment_folder_faults_test: note: cannot mount a tmpfs here (not root?); read-only case skipped"
  exit 0
fi
trap 'umount "$MNT" 2>/dev/null || true' EXIT
"$BIN" "${ARGS[@]}" "${J2[@]}" --shard 0/2 --out "$MNT/exp" > /dev/null 2> "$SCRATCH/shard0.err" ||
  { tail -3 "$SCRATCH/shard0.err" >&2; fail "shard 0/2 failed"; }
manifest_before=$(sha256sum < "$MNT/exp/manifest.yaml")
mount -o remount,ro "$MNT" || fail "cannot remount the tmpfs read-only"
rc=0
"$BIN" "${ARGS[@]}" "${J2[@]}" --out "$MNT/exp" > "$SCRATCH/ro.out" 2> "$SCRATCH/ro.err" || rc=$?
[ "$rc" = 5 ] || fail "read-only: exit $rc, expected 5: $(tail -3 "$SCRATCH/ro.err")"
one_io_error "$SCRATCH/ro" "read-only" "Read-only file system"
mount -o remount,rw "$MNT" || fail "cannot remount the tmpfs writable"
[ "$(sha256sum < "$MNT/exp/manifest.yaml")" = "$manifest_before" ] || fail "read-only: the manifest changed"
[ -z "$(find "$MNT/exp" -name '*.tmp')" ] || fail "read-only: temporary files left"
"$BIN" "${ARGS[@]}" "${J2[@]}" --out "$MNT/exp" > /dev/null 2> "$SCRATCH/ro_resume.err" ||
  { tail -3 "$SCRATCH/ro_resume.err" >&2; fail "resume after the read-only folder failed"; }
grep -q "24 trials (2 types x 12), 12 already done, 12 to run" "$SCRATCH/ro_resume.err" ||
  fail "read-only: the resume did not keep shard 0's trials: $(head -2 "$SCRATCH/ro_resume.err")"
[ "$(sums "$MNT/exp")" = "$(sums "$SCRATCH/clean")" ] || fail "read-only: resumed bags differ from the uninterrupted run's"
echo "experiment_folder_faults_test: read-only folder: exit 5 with one line, manifest unchanged; resume identical"
