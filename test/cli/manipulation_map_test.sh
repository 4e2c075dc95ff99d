#!/bin/bash
# The map D(m, d, f) of scripts/manipulation.sh, small: 4 types x 3 trials at f = 10 and 15 Hz
# (Gamma = 3.6), the wavelength in both boxes (2 s), `analyze` per f, and the tables and
# figures of scripts/manipulation_figures.py. Checks that every point is in summary.csv with
# its held fraction and both stability verdicts computed from its own D (Eq. 9, D <= f
# lambda^2 / 8), that Eq. 8 is refitted per f, and the physics every map must show: at fixed
# Gamma a higher f (smaller amplitude, A ~ f^-2) makes the light large intruder diffuse less.
# Usage (CMake runs it from the repo root): bash test/cli/manipulation_map_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup manipulation_map_test "$@"
VIBROBED=$BIN TRIALS=3 JOBS=2 FREQS="10 15" GAMMAS="3.6" DIAMETERS=3,15 MASSES=1,8 WL_DURATION=2 \
  RES=$SCRATCH/res IMAGES=$SCRATCH/img bash scripts/manipulation.sh "1 4" "$SCRATCH/runs" \
  > "$SCRATCH/log" 2>&1 || { cat "$SCRATCH/log" >&2; fail "scripts/manipulation.sh exited non-zero"; }
for f in fig_map_D_vs_f.png fig_map_stable_region.png fig_map_exponents.png; do
  [ -s "$SCRATCH/img/$f" ] || fail "no figure $f"
done
python3 - "$SCRATCH/res" <<'PY' || fail "tables: see above"
import csv, sys
res = sys.argv[1]
def rows(p):
    return list(csv.DictReader(l for l in open(p) if not l.startswith("#")))
summ = rows(res + "/map/summary.csv")
assert len(summ) == 2 * 4, len(summ)
W = 30 * 1.5e-3
for s in summ:
    f, D = float(s["frequency_hz"]), float(s["D_m2ps"])
    assert int(s["trials"]) == 3, s
    assert 0.0 <= float(s["held_fraction"]) <= 1.0, s
    assert int(s["stable_lambda_W"]) == (D <= f * W * W / 8), s
    lf = float(s["lambda_free_strobe_m"])
    want = "no_pattern" if lf != lf else str(int(D <= f * lf * lf / 8))
    assert s["stable_lambda_free"] == want, s
    im = rows(res + f"/map/f{s['frequency_hz'].rstrip('0').rstrip('.')}_g3.6/immobile.csv")
    assert len(im) == 4, im
exps = rows(res + "/map/exponents.csv")
assert sorted(float(e["frequency_hz"]) for e in exps) == [10.0, 15.0], exps
D = {(float(s["frequency_hz"]), float(s["mass_ratio"]), float(s["diameter_ratio"])):
     float(s["D_m2ps"]) for s in summ}
assert D[(15.0, 1.0, 15.0)] < D[(10.0, 1.0, 15.0)], D
PY
echo "manipulation_map_test: OK"
