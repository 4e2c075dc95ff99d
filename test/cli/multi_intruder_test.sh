#!/bin/bash
# Several intruders and a vibration protocol from the command line: `vibrobed run --json` lists
# both intruders of a 2-intruder scene under "intruders" (ids, ratios, insertion, final state,
# mean bottom height; the same with --check-every) and the final vibration under "vibration"
# (after the protocol's step);
# a scene without intruders gives "intruders": []; `experiment` + `analyze` on the same scene
# write per-id and per-segment tables with the segments' f and Gamma, in bags and H5MD alike.
# Usage (CMake runs it from the repo root): bash test/cli/multi_intruder_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup multi_intruder_test "$@"
SCENE=$SCRATCH/two.yaml
cat > "$SCENE" <<'EOF'
name: two_intruders
container: {width_d0: 30, periodic_x: true, ceiling_d0: 120}
granule: {count: 120}
intruders:
  - {diameter_ratio: 5, mass_ratio: 1, insert_time_s: 0.2, height_d0: 30, x_d0: 8}
  - {diameter_ratio: 3, mass_ratio: 2, insert_time_s: 0.3, height_d0: 30, x_d0: 22}
vibration:
  frequency_hz: 10
  gamma: 3.6
  protocol:
    - {at_s: 0.5, frequency_hz: 12, gamma: 3.0}
run: {duration_s: 0.8}
EOF

# 1. run --json: both intruders and the final vibration.
"$BIN" run --scene "$SCENE" --seed 4 --json > "$SCRATCH/run.json" 2> "$SCRATCH/run.err" ||
  { cat "$SCRATCH/run.err" >&2; fail "run --json exited non-zero"; }
python3 - "$SCRATCH/run.json" <<'PY' || fail "run --json: $(cat "$SCRATCH/run.json")"
import json, math, sys
s = json.load(open(sys.argv[1]))
ins = s["intruders"]
assert [i["id"] for i in ins] == [0, 1], ins
want = {0: (5, 1, 0.2), 1: (3, 2, 0.3)}
W, ceiling = 30 * 1.5e-3, 120 * 1.5e-3
for i in ins:
    d, m, t0 = want[i["id"]]
    assert math.isclose(i["diameter_ratio"], d, rel_tol=1e-12), i
    assert i["mass_ratio"] == m and i["present"] is True, i
    assert t0 <= i["inserted_at_s"] < 0.8, i
    assert 0 <= i["x_m"] < W and 0 < i["y_m"] < ceiling, i
    for k in ("vx_mps", "vy_mps", "omega_radps", "x_unwrapped_m"):
        assert isinstance(i[k], float) and math.isfinite(i[k]), (k, i)
    # The mean bottom height over the samples after the insertion, at 100 Hz.
    assert 0 < i["mean_bottom_height_m"] < ceiling, i
    n = round((0.8 - i["inserted_at_s"]) * 100) + 1
    assert abs(i["bottom_samples"] - n) <= 1, (n, i)
v = s["vibration"]
assert v["frequency_hz"] == 12 and math.isclose(v["gamma"], 3.0, rel_tol=1e-12), v
A = 3.0 * 9.8 / (2 * math.pi * 12) ** 2
assert math.isclose(v["amplitude_m"], A, rel_tol=1e-12), v
assert v["changes"] == 2 and v["protocol_step"] == 0 and v["protocol_steps"] == 1, v
assert v["protocol_done"] is True and v["ramping"] is False, v
assert v["horizontal_amplitude_m"] == 0, v
PY
# --check-every samples the bottom heights at the same instants: the same "intruders".
"$BIN" run --scene "$SCENE" --seed 4 --json --check-every 0.0625 > "$SCRATCH/checked.json" 2> /dev/null ||
  fail "run --check-every exited non-zero"
python3 -c 'import json, sys; a, b = (json.load(open(p)) for p in sys.argv[1:]); assert a["intruders"] == b["intruders"] and a["events"] == b["events"], (a["intruders"], b["intruders"])' \
  "$SCRATCH/run.json" "$SCRATCH/checked.json" || fail "--check-every changed the intruders' results"
# The text summary names both intruders and the final vibration.
"$BIN" run --scene "$SCENE" --seed 4 > "$SCRATCH/run.txt" 2>&1 || fail "run (text) exited non-zero"
grep -q "^intruder 0 .*d/d0 5, m/m0 1, inserted at" "$SCRATCH/run.txt" || fail "text: no intruder 0: $(cat "$SCRATCH/run.txt")"
grep -q "^intruder 1 .*d/d0 3, m/m0 2, inserted at" "$SCRATCH/run.txt" || fail "text: no intruder 1"
grep -q "^vibration at the end f 12 Hz, Gamma 3," "$SCRATCH/run.txt" || fail "text: no final vibration"
# No intruder: an empty list, the scene's vibration.
"$BIN" run --scene config/main_experiment.yaml --duration 0.1 --set intruder.enabled=false --json \
  > "$SCRATCH/none.json" 2> /dev/null || fail "run without intruder exited non-zero"
python3 -c 'import json, sys; s = json.load(open(sys.argv[1])); assert s["intruders"] == [] and s["vibration"]["frequency_hz"] == 10 and s["vibration"]["changes"] == 0, s' \
  "$SCRATCH/none.json" || fail "no intruder: $(cat "$SCRATCH/none.json")"

# 2. experiment + analyze: per-id and per-segment tables, from bags and H5MD.
formats=(h5md)
"$BIN" experiment --help | grep -q "Trajectory format:.*bag" && formats+=(bag)
for f in "${formats[@]}"; do
  "$BIN" experiment --scene "$SCENE" --trials 2 --diameters 5 --masses 1 --seed 3 --jobs 1 \
    --format "$f" --out "$SCRATCH/ex_$f" > "$SCRATCH/ex_$f.out" 2>&1 || { cat "$SCRATCH/ex_$f.out"; fail "experiment --format $f"; }
  "$BIN" analyze "$SCRATCH/ex_$f/bags" --out "$SCRATCH/an_$f" --fit-start 0.05 --fit-end 0.5 --min-trials 1 \
    --bootstrap 20 > "$SCRATCH/an_$f.out" 2>&1 || { cat "$SCRATCH/an_$f.out"; fail "analyze ($f)"; }
  python3 - "$SCRATCH/an_$f" <<'PY' || fail "analyze ($f): $(cat "$SCRATCH/an_$f.out")"
import csv, math, sys
def rows(name):
    with open(f"{sys.argv[1]}/{name}") as fh:
        return list(csv.DictReader(l for l in fh if not l.startswith("#")))
ids = rows("diffusion_by_id.csv")
assert [(r["id"], r["mass_ratio"], r["trials"]) for r in ids] == [("0", "1", "2"), ("1", "2", "2")], ids
seg = rows("diffusion_by_segment.csv")
# The step at 0.5 s applies at the floor's next mean crossing, 0.525 s.
got = sorted({(r["segment"], float(r["t_start_s"]), r["t_end_s"], float(r["frequency_hz"]), round(float(r["gamma"]), 9)) for r in seg})
assert got == [("0", 0.0, "0.525", 10.0, 3.6), ("1", 0.525, "inf", 12.0, 3.0)], got
assert len(seg) == 4 and all(r["from_run_info"] == "0" for r in seg), seg
assert all(math.isfinite(float(r["D_m2ps"])) for r in ids + seg), (ids, seg)
# The per-type table is there as before: one row per type.
assert len(rows("diffusion.csv")) == 2
PY
done
grep -q "^Per intruder id (2 group(s)" "$SCRATCH/an_h5md/report.txt" || fail "report: no per-id table"
grep -q "^Per protocol segment (4 group(s)" "$SCRATCH/an_h5md/report.txt" || fail "report: no per-segment table"
echo "multi_intruder_test: PASS (${formats[*]})"
