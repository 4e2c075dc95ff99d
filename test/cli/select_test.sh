#!/bin/bash
# `vibrobed select`, small: two intruder types in one bed at two settings, with the solo runs.
# Checks the bookkeeping (counts, joint table, held = max excursion <= lambda/4, Wilson
# bounds), that results do not depend on --jobs (seeds per pair and trial), the physics of the
# criterion (at Gamma = 1.5 the floor barely lifts the bed: the light intruder is held in every
# trial; at Gamma = 3.6, f = 10 Hz the pattern tosses it away in some), and one-line refusals.
# Usage (CMake runs it from the repo root): bash test/cli/select_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup select_test "$@"
SCENE=$SCRATCH/bed.yaml
cat > "$SCENE" <<'EOF2'
name: select_small
container: {width_d0: 40, periodic_x: true, ceiling_d0: 120}
granule: {count: 160}
intruders:
  - {x_d0: 10, insert_time_s: 0.3, height_d0: 30}
  - {x_d0: 30, insert_time_s: 0.3, height_d0: 30}
run: {duration_s: 1.5}
EOF2
ARGS=(select --scene "$SCENE" --pairs 9x8/3x1 --frequencies 10 --gammas 1.5,3.6 --trials 4 --solo)
"$BIN" "${ARGS[@]}" --jobs 2 --out "$SCRATCH/a" > "$SCRATCH/a.out" 2> "$SCRATCH/a.err" ||
  { cat "$SCRATCH/a.err" >&2; fail "select exited non-zero"; }
"$BIN" "${ARGS[@]}" --jobs 1 --out "$SCRATCH/b" > /dev/null 2>&1 || fail "select --jobs 1 exited non-zero"
cmp -s "$SCRATCH/a/selectivity.csv" "$SCRATCH/b/selectivity.csv" ||
  fail "selectivity.csv differs between --jobs 2 and --jobs 1"
cmp -s "$SCRATCH/a/trials.csv" "$SCRATCH/b/trials.csv" || fail "trials.csv differs between --jobs 2 and 1"
grep -q "Best setting per pair" "$SCRATCH/a/report.txt" || fail "report.txt lacks the best settings"

python3 - "$SCRATCH/a" <<'PY' || fail "tables: see above"
import csv, sys
def rows(p):
    return list(csv.DictReader(l for l in open(p) if not l.startswith("#")))
sel, tri = rows(sys.argv[1] + "/selectivity.csv"), rows(sys.argv[1] + "/trials.csv")
assert len(sel) == 4, len(sel)              # 2 settings x (pair, solo)
assert len(tri) == 2 * 4 * 4, len(tri)      # 2 settings x 4 trials x (A, B in pair; A alone; B alone)
for t in tri:
    held = float(t["max_excursion_m"]) <= float(t["lambda_m"]) / 4
    assert int(t["held"]) == held, t
    assert float(t["lambda_m"]) == 30 * 1.5e-3, t
for s in sel:
    n = int(s["trials"])
    assert n == 4 and int(s["failed"]) == 0, s
    assert abs(float(s["p_a"]) - int(s["held_a"]) / n) < 1e-9, s
    assert float(s["p_a_lo95"]) <= float(s["p_a"]) <= float(s["p_a_hi95"]), s
    if s["mode"] == "pair":
        parts = [int(s[k]) for k in ("both", "a_only", "b_only", "neither")]
        assert sum(parts) == n, s
        assert int(s["both"]) + int(s["a_only"]) == int(s["held_a"]), s
        assert int(s["both"]) + int(s["b_only"]) == int(s["held_b"]), s
        assert abs(float(s["select_a"]) - int(s["a_only"]) / n) < 1e-9, s
    # The per-trial table agrees with the counts.
    mode = {"pair": ("pair",), "solo": ("A_alone", "B_alone")}[s["mode"]]
    for role, key in (("A", "held_a"), ("B", "held_b")):
        k = sum(int(t["held"]) for t in tri if t["gamma"] == s["gamma"] and t["mode"] in mode
                and t["role"] == role)
        assert k == int(s[key]), (role, k, s)
# Physics: the light intruder B (3 d0, m0) is held at Gamma = 1.5 and not always at 3.6.
pb = {(s["gamma"], s["mode"]): float(s["p_b"]) for s in sel}
assert pb[("1.5", "pair")] == 1.0 and pb[("1.5", "solo")] == 1.0, pb
assert pb[("3.6", "pair")] < 1.0 and pb[("3.6", "solo")] < 1.0, pb
PY

refuse() {  # refuse WHAT ARGS...: exit 1 with one line naming WHAT
  local what=$1
  shift
  local rc=0
  "$BIN" select --scene "$SCENE" --out "$SCRATCH/bad" "$@" > "$SCRATCH/bad.out" 2>&1 || rc=$?
  [ $rc = 1 ] || fail "select $*: exit $rc, expected 1"
  [ "$(wc -l < "$SCRATCH/bad.out")" = 1 ] || fail "select $*: not one line: $(cat "$SCRATCH/bad.out")"
  grep -q -- "$what" "$SCRATCH/bad.out" || fail "select $*: '$what' not named: $(cat "$SCRATCH/bad.out")"
  [ ! -e "$SCRATCH/bad" ] || fail "select $*: wrote $SCRATCH/bad"
}
refuse "--pairs" --pairs 9x8
refuse "--pairs" --pairs 9x8/3
refuse "--wavelengths" --frequencies 10 --wavelengths 30,20
refuse "--hold-start" --hold-start 5
refuse "--horizontal" --horizontal -1
refuse "frequency_hz" --frequencies 1000
echo "select_test: OK"
