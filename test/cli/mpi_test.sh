#!/bin/bash
# Distribution gives the files of a one-process run: the same small ensemble (H5MD files, whose
# bytes are deterministic) run (a) as one process, (b) as two shards --shard 0/2, 1/2 into one
# folder, (c) under `mpirun -np 2` and (d) `-np 3` (when the build has MPI); every trial file's
# SHA-256 must equal (a)'s, and each manifest must list every trial. A bad --shard is refused
# with one line.
# Usage (CMake runs it from the repo root): bash test/cli/mpi_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup mpi_test "$@"
# 2 types x 3 trials = 6 trials of 0.15 s after the insertion: -np 3 gets 2 each.
ARGS=(experiment --scene config/main_experiment.yaml --trials 3 --diameters 3,5 --masses 1
      --duration 0.75 --format h5md --seed 7 --jobs 1)
sums() {  # relative path and SHA-256 of every trial file below $1, sorted
  (cd "$1" && find bags -name '*.h5' | sort | xargs sha256sum)
}
listed() {  # trials listed in $1's manifest
  grep -c 'sha256:' "$1/manifest.yaml" || true
}

"$BIN" "${ARGS[@]}" --out "$SCRATCH/local" > "$SCRATCH/local.out" 2>&1 || { cat "$SCRATCH/local.out"; fail "local run"; }
sums "$SCRATCH/local" > "$SCRATCH/local.sums"
[ "$(wc -l < "$SCRATCH/local.sums")" = 6 ] || fail "local run: expected 6 trial files, got $(wc -l < "$SCRATCH/local.sums")"
[ "$(listed "$SCRATCH/local")" = 6 ] || fail "local manifest lists $(listed "$SCRATCH/local") trials, expected 6"

# Job-array shards into one folder, one after the other.
for i in 0 1; do
  "$BIN" "${ARGS[@]}" --shard $i/2 --out "$SCRATCH/shards" > "$SCRATCH/shard$i.out" 2>&1 || { cat "$SCRATCH/shard$i.out"; fail "shard $i/2"; }
done
grep -q "3 trials" "$SCRATCH/shard0.out" || fail "shard 0/2 did not run 3 of the 6 trials: $(cat "$SCRATCH/shard0.out")"
sums "$SCRATCH/shards" | diff "$SCRATCH/local.sums" - || fail "shards 0/2 + 1/2 differ from the local run"
[ "$(listed "$SCRATCH/shards")" = 6 ] || fail "shard manifest lists $(listed "$SCRATCH/shards") trials, expected 6"

# Bad shards: one line naming the option and what is allowed, nothing run.
for bad in 2/2 -1/2 1/0 x 1/2/3; do
  rc=0
  "$BIN" "${ARGS[@]}" --shard="$bad" --out "$SCRATCH/bad" > "$SCRATCH/bad.out" 2>&1 || rc=$?
  [ "$rc" != 0 ] || fail "--shard $bad accepted"
  [ "$(wc -l < "$SCRATCH/bad.out")" = 1 ] || fail "--shard $bad: expected a one-line error, got: $(cat "$SCRATCH/bad.out")"
  grep -q -- "--shard.*0 <= i < n" "$SCRATCH/bad.out" || fail "--shard $bad: unclear error: $(cat "$SCRATCH/bad.out")"
  [ ! -e "$SCRATCH/bad" ] || fail "--shard $bad created the folder"
done

if ! "$BIN" experiment --help | grep -q "MPI: built in"; then
  echo "mpi_test: PASS (shards only: this build has no MPI)"
  exit 0
fi
command -v mpirun > /dev/null || fail "the build has MPI but mpirun is not on the PATH (apt-get install openmpi-bin)"
MPIRUN=(mpirun --oversubscribe -np)
[ "$(id -u)" = 0 ] && MPIRUN=(mpirun --allow-run-as-root --oversubscribe -np)
for np in 2 3; do
  OMPI_MCA_btl=self,vader "${MPIRUN[@]}" $np "$BIN" "${ARGS[@]}" --out "$SCRATCH/np$np" > "$SCRATCH/np$np.out" 2>&1 ||
    { cat "$SCRATCH/np$np.out"; fail "mpirun -np $np"; }
  grep -q "($np MPI ranks)" "$SCRATCH/np$np.out" || fail "-np $np: rank 0's summary does not name $np ranks: $(cat "$SCRATCH/np$np.out")"
  grep -q "experiment: 6 trials run" "$SCRATCH/np$np.out" || fail "-np $np: rank 0 does not count 6 trials: $(cat "$SCRATCH/np$np.out")"
  sums "$SCRATCH/np$np" | diff "$SCRATCH/local.sums" - || fail "mpirun -np $np differs from the local run"
  [ "$(listed "$SCRATCH/np$np")" = 6 ] || fail "-np $np manifest lists $(listed "$SCRATCH/np$np") trials, expected 6"
  [ -z "$(find "$SCRATCH/np$np" -name '*.tmp')" ] || fail "-np $np left temporary files"
done
echo "mpi_test: PASS (local = shards = mpirun -np 2 = -np 3, 6 trials)"
