#!/bin/bash
# `vibrobed tradeoff` on a tiny configuration (the t_c sweep of the main bed, 2 seeds of 0.4 s,
# no wavelength or intruder runs; about 5 s on 2 cores): the table has one row per setting, the
# reference row is its own zero error, a setting equal to the reference reuses its runs, and
# the figures show the physics the sweep is about: a longer TC time t_c makes more collisions
# elastic, so the bed gets hotter (significantly, at t_c = 1e-4 and 3e-4 s) and cheaper (fewer
# events per simulated second, monotonically from the reference 3e-6 s on).
# Usage (CMake runs it from the repo root): bash test/cli/tradeoff_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup tradeoff_test "$@"
rc=0
"$BIN" tradeoff --seeds 2 --wavelength-seeds 0 --trials 0 --duration 0.4 --steady-from 0.2 --knobs tc_s \
  --sample-rate 200 --jobs 2 --out "$SCRATCH/tr" > "$SCRATCH/tr.out" 2> "$SCRATCH/tr.err" || rc=$?
[ "$rc" = 0 ] || { cat "$SCRATCH/tr.err" >&2; fail "tradeoff exited with $rc"; }
for f in tradeoff.csv tradeoff.txt profiles.csv runs.csv; do
  [ -s "$SCRATCH/tr/$f" ] || fail "tradeoff did not write $f"
done
/usr/bin/python3 - "$SCRATCH/tr/tradeoff.csv" <<'PY' || fail "tradeoff.csv: see above"
import csv, sys
rows = list(csv.DictReader(l for l in open(sys.argv[1]) if not l.startswith("#")))
def fail(msg):
    print("tradeoff.csv: " + msg, file=sys.stderr)
    sys.exit(1)
values = [r["value"] for r in rows]
if [r["knob"] for r in rows] != ["reference"] + ["tc_s"] * 6:
    fail("rows %s, expected the reference and 6 tc_s settings" % [r["knob"] for r in rows])
if values[1:] != ["1e-06", "3e-06", "1e-05", "3e-05", "0.0001", "0.0003"]:
    fail("tc_s values %s" % values[1:])
f = lambda r, k: float(r[k])
ref = rows[0]
if ref["tc_s"] != "3e-06" or ref["collapse_model"] != "tc":
    fail("the reference is not the accurate preset (tc, t_c = 3e-6 s)")
for r in rows:
    if int(r["bed_runs"]) != 2 or int(r["bed_stopped"]) != 0:
        fail("row %s: %s bed runs, %s stopped (expected 2, 0)" % (r["row"], r["bed_runs"], r["bed_stopped"]))
    if not f(r, "T_bed_m2ps2") > 0:
        fail("row %s: T_bed = %s" % (r["row"], r["T_bed_m2ps2"]))
if f(ref, "dT_bed_rel") != 0 or f(ref, "T_profile_err_rel") != 0 or f(ref, "n_profile_err_rel") != 0:
    fail("the reference row's own errors are not 0")
same = rows[2]
if same["same_as"] != "0":
    fail("tc_s = 3e-6 (the reference value) does not reuse the reference runs")
for k in ("T_bed_m2ps2", "bed_events_per_sim_s", "h_cm_d0"):
    if same[k] != ref[k]:
        fail("tc_s = 3e-6 differs from the reference in %s" % k)
# Hotter with longer t_c, beyond 3 standard errors at 1e-4 and 3e-4 s.
for r in rows[5:7]:
    if not f(r, "dT_bed_rel") > 3 * f(r, "dT_bed_sigma_rel"):
        fail("tc_s = %s: dT_bed = %s +- %s, expected a significant rise" % (r["value"], r["dT_bed_rel"], r["dT_bed_sigma_rel"]))
# Cheaper with longer t_c.
ev = [f(r, "bed_events_per_sim_s") for r in rows[2:7]]
if any(b >= a for a, b in zip(ev, ev[1:])):
    fail("events per simulated second not decreasing with t_c: %s" % ev)
print("tradeoff.csv: T_bed %s m^2/s^2 .. %s, events/sim s %s" % (rows[0]["T_bed_m2ps2"], rows[6]["T_bed_m2ps2"], ev))
PY
# runs.csv: 2 seeds x 6 distinct settings (the reused one is not rerun).
nruns=$(grep -v '^#' "$SCRATCH/tr/runs.csv" | tail -n +2 | wc -l | tr -d ' ')
[ "$nruns" = 12 ] || fail "runs.csv: $nruns runs, expected 12"
grep -q "^reference " "$SCRATCH/tr/tradeoff.txt" || fail "tradeoff.txt has no reference line"
# An unknown knob is refused with an error naming it.
rc=0
"$BIN" tradeoff --seeds 2 --knobs bogus --out "$SCRATCH/bad" > /dev/null 2> "$SCRATCH/bad.err" || rc=$?
[ "$rc" != 0 ] || fail "--knobs bogus accepted"
grep -q bogus "$SCRATCH/bad.err" || fail "error does not name the knob: $(cat "$SCRATCH/bad.err")"
echo "tradeoff_test: PASS"
