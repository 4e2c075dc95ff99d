#!/bin/bash
# `vibrobed analyze` gives the same results from H5MD files as from bags of the same trials:
# the same small ensemble is run with --format bag and --format h5md (same seeds, so the same
# samples), both are analyzed, and msd.csv and diffusion.csv must be identical (same printing
# precision). A build without the bag backend checks the H5MD half only. Also checks that h5py
# reads the H5MD file (python3-h5py) when it is installed.
# Usage (CMake runs it from the repo root): bash test/cli/h5md_formats_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup h5md_formats_test "$@"
ARGS=(experiment --scene config/main_experiment.yaml --trials 3 --diameters 3,5 --masses 1
      --duration 0.9 --seed 11 --jobs 1)
AN=(--fit-start 0.05 --fit-end 0.25 --min-trials 1)
formats=(h5md)
"$BIN" experiment --help | grep -q "Trajectory format:.*bag" && formats+=(bag)
for f in "${formats[@]}"; do
  "$BIN" "${ARGS[@]}" --format "$f" --out "$SCRATCH/$f" > "$SCRATCH/$f.out" 2>&1 || { cat "$SCRATCH/$f.out"; fail "experiment --format $f"; }
  "$BIN" analyze "$SCRATCH/$f/bags" --out "$SCRATCH/an_$f" "${AN[@]}" > "$SCRATCH/an_$f.out" 2>&1 || { cat "$SCRATCH/an_$f.out"; fail "analyze ($f)"; }
done
[ "$(find "$SCRATCH/h5md/bags" -name '*.h5' | wc -l)" = 6 ] || fail "expected 6 .h5 files"
# Two D values (one per type), finite and positive: the analysis really ran on the H5MD trials.
[ "$(grep -v "^#" "$SCRATCH/an_h5md/diffusion.csv" | tail -n +2 | grep -c "^1,[35][.0-9]*,3,[0-9]")" = 2 ] || fail "diffusion.csv: expected 2 types: $(cat "$SCRATCH/an_h5md/diffusion.csv")"
[ "$(wc -l < "$SCRATCH/an_h5md/msd.csv")" -gt 10 ] || fail "msd.csv is nearly empty"
if [ -d "$SCRATCH/bag" ]; then
  # Bags stamp samples in integer nanoseconds (ros::Time), H5MD keeps the double: the times
  # agree to 1e-9 s, so every number must agree to a relative 1e-9 (the same rows, the same
  # trial counts); anything else is a real difference.
  for csv in msd.csv diffusion.csv; do
    python3 - "$SCRATCH/an_bag/$csv" "$SCRATCH/an_h5md/$csv" <<'PY' || fail "$csv differs between bag and h5md"
import sys, math
rows = [[l.rstrip("\n").split(",") for l in open(p) if not l.startswith("#")] for p in sys.argv[1:]]
assert len(rows[0]) == len(rows[1]) > 1, "different row counts"
for a, b in zip(*rows):
    assert len(a) == len(b), (a, b)
    for x, y in zip(a, b):
        try:
            fx, fy = float(x), float(y)
        except ValueError:
            assert x == y, (x, y)
            continue
        assert (math.isnan(fx) and math.isnan(fy)) or math.isclose(fx, fy, rel_tol=1e-9, abs_tol=1e-15), (a, b)
PY
  done
  echo "h5md_formats_test: bag and h5md give the same msd.csv and diffusion.csv (to 1e-9)"
fi
if python3 -c 'import h5py' 2> /dev/null; then
  python3 - "$SCRATCH/h5md/bags/d3_m1/trial_0000.h5" <<'PY' || fail "h5py cannot read the H5MD file"
import sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    assert list(f["h5md"].attrs["version"]) == [1, 1]
    pos = f["particles/intruders/position"]
    assert pos["value"].shape[1:] == (1, 2) and pos["value"].shape[0] == pos["time"].shape[0] > 10
    assert f["observables/floor/position/value"].shape[0] == pos["time"].shape[0]
PY
fi
echo "h5md_formats_test: PASS (${formats[*]})"
