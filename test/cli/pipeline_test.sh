#!/bin/bash
# End-to-end check of the reproduction pipeline on a reduced study (a few intruder types, a few
# trials, short runs). It checks that the pipeline works, NOT the paper's numbers:
#   experiment (and its resume) -> analyze (CSVs, report, error messages) -> wavelength ->
#   run --trajectory-csv -> scripts/figures.py (PNGs; skipped if matplotlib is missing).
# Usage (CMake runs it from the repo root): bash test/cli/pipeline_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
export PATH=/usr/bin:/bin:$PATH
BIN=$(readlink -f "${1:?usage: pipeline_test.sh VIBROBED_BINARY SCRATCH_DIR}")
SCRATCH=${2:?usage: pipeline_test.sh VIBROBED_BINARY SCRATCH_DIR}
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
cd "$ROOT"
START=$(date +%s)

fail() {
  echo "pipeline_test: FAIL: $*" >&2
  exit 1
}
step() { echo "pipeline_test: [$(($(date +%s) - START)) s] $*"; }
[ -x "$BIN" ] || fail "$BIN is not an executable"
rm -rf "$SCRATCH"
mkdir -p "$SCRATCH"

# Data rows of a vibrobed CSV (comments and the header excluded).
rows() { grep -v '^#' "$1" | tail -n +2; }
# Values of column NAME of a vibrobed CSV, one per line.
column() {
  grep -v '^#' "$1" | awk -F, -v name="$2" 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == name) c = i; next }
    c { print $c } END { if (!c) exit 3 }' || fail "$1: no column $2"
}
count_rows() { rows "$1" | wc -l | tr -d ' '; }

# --- 1. a reduced ensemble: 2 diameters x 2 masses x 3 trials of 1 s, insertion at 0.3 s ----
# shellcheck disable=SC2054
EXP=(experiment --scene config/main_experiment.yaml --trials 3 --diameters 1,7 --masses 1,4 --duration 1.0
  --set intruder.insert_time_s=0.3 --out "$SCRATCH/exp" --jobs 2)
step "vibrobed ${EXP[*]}"
rc=0
"$BIN" "${EXP[@]}" > "$SCRATCH/exp1.out" 2> "$SCRATCH/exp1.err" || rc=$?
if [ "$rc" = 3 ]; then
  # Some trials stopped by the collapse watchdog: not a pipeline error, but say so.
  echo "pipeline_test: note: experiment reported failed trials:"
  cat "$SCRATCH/exp/failures.txt"
elif [ "$rc" != 0 ]; then
  cat "$SCRATCH/exp1.err" >&2
  fail "experiment exited with $rc"
fi
NBAGS=$(find "$SCRATCH/exp/bags" -name '*.bag' | wc -l | tr -d ' ')
[ "$NBAGS" -ge 8 ] || fail "only $NBAGS bags written (expected 12, at least 8)"
[ -z "$(find "$SCRATCH/exp/bags" -name '*.tmp')" ] || fail "temporary bag files left behind"
for t in d1_m1 d7_m1 d1_m4 d7_m4; do
  n=$(find "$SCRATCH/exp/bags/$t" -name '*.bag' | wc -l | tr -d ' ')
  [ "$n" -ge 2 ] || fail "type $t has $n bags (need >= 2)"
done

# --- 2. the same command again must resume: no finished trial is redone ----------------------
step "experiment again (resume)"
find "$SCRATCH/exp/bags" -name '*.bag' -printf '%p %s %T@\n' | sort > "$SCRATCH/bags_before.txt"
rc=0
"$BIN" "${EXP[@]}" > "$SCRATCH/exp2.out" 2> "$SCRATCH/exp2.err" || rc=$?
[ "$rc" = 0 ] || [ "$rc" = 3 ] || fail "second experiment exited with $rc"
grep -q "$NBAGS already done" "$SCRATCH/exp2.err" || fail "resume: expected '$NBAGS already done' in: $(head -1 "$SCRATCH/exp2.err")"
find "$SCRATCH/exp/bags" -name '*.bag' -printf '%p %s %T@\n' | sort > "$SCRATCH/bags_after.txt"
cmp -s "$SCRATCH/bags_before.txt" "$SCRATCH/bags_after.txt" || fail "resume rewrote finished bags"

# --- 3. analyze ----------------------------------------------------------------------------
# The intruders live 0.7 s here; the fit window is the whole life (with 3 trials the paper's
# [0.2, ...] window leaves the m = d = 1 type's D at the mercy of noise, often <= 0).
AN="$SCRATCH/analysis"
step "vibrobed analyze"
"$BIN" analyze "$SCRATCH/exp/bags" --out "$AN" --fit-start 0.0 --fit-end 0.7 --bootstrap 200 > "$SCRATCH/analyze.out" \
  2> "$SCRATCH/analyze.err" || { cat "$SCRATCH/analyze.err" >&2; fail "analyze exited non-zero"; }
for f in msd.csv diffusion.csv fit.csv stability.csv report.txt; do
  [ -s "$AN/$f" ] || fail "analyze did not write $f"
done
[ "$(count_rows "$AN/diffusion.csv")" = 4 ] || fail "diffusion.csv: $(count_rows "$AN/diffusion.csv") rows, expected 4 types"
[ "$(rows "$AN/msd.csv" | cut -d, -f1,2 | sort -u | wc -l | tr -d ' ')" = 4 ] || fail "msd.csv: expected 4 types"
[ "$(count_rows "$AN/stability.csv")" = 4 ] || fail "stability.csv: expected 4 grid points"
npos=0
for D in $(column "$AN/diffusion.csv" D_m2ps); do
  awk -v d="$D" 'BEGIN { exit !(d == d + 0 && d != "nan" && d != "inf" && d != "-inf") }' || fail "diffusion.csv: D = $D is not finite"
  if awk -v d="$D" 'BEGIN { exit !(d > 0) }'; then npos=$((npos + 1)); fi
done
for se in $(column "$AN/diffusion.csv" D_stderr_m2ps); do
  [ "$se" != nan ] || fail "diffusion.csv: missing bootstrap standard error"
done
column "$AN/fit.csv" label | grep -qx paper || fail "fit.csv has no paper row"
if [ "$npos" -ge 4 ]; then
  column "$AN/fit.csv" label | grep -qx unweighted || fail "fit.csv has no fitted (unweighted) row"
else
  # With 3 trials a type's D can come out <= 0; the fit then needs 4 points and must say so.
  echo "pipeline_test: note: only $npos types with D > 0; checking the report explains the missing fit"
  grep -q "not possible" "$AN/report.txt" || fail "report.txt does not explain the missing fit"
  grep -q "excluded from the fit" "$AN/report.txt" || fail "report.txt does not list the excluded types"
fi
grep -q alpha "$AN/report.txt" || fail "report.txt does not mention alpha"
grep -q beta "$AN/report.txt" || fail "report.txt does not mention beta"
grep -q "cm^2/s" "$AN/report.txt" || fail "report.txt has no cm^2/s values"
cmp -s "$AN/report.txt" "$SCRATCH/analyze.out" || fail "the printed report differs from report.txt"

# --- 4. analyze errors: one line, non-zero exit ----------------------------------------------
step "analyze error messages"
expect_error() {  # expect_error PATTERN ARGS...
  local pattern=$1
  shift
  local rc=0
  "$BIN" analyze "$@" --out "$SCRATCH/err_out" > /dev/null 2> "$SCRATCH/err.txt" || rc=$?
  [ "$rc" != 0 ] || fail "analyze $* exited 0"
  [ "$(wc -l < "$SCRATCH/err.txt" | tr -d ' ')" = 1 ] || fail "analyze $*: expected a one-line error, got: $(cat "$SCRATCH/err.txt")"
  grep -q "$pattern" "$SCRATCH/err.txt" || fail "analyze $*: error '$(cat "$SCRATCH/err.txt")' lacks '$pattern'"
}
mkdir -p "$SCRATCH/empty"
expect_error "no .bag files" "$SCRATCH/empty"
expect_error "no such file" "$SCRATCH/does_not_exist.bag"
head -c 4096 /dev/urandom > "$SCRATCH/garbage.bag"
expect_error "cannot read bag" "$SCRATCH/garbage.bag"
if command -v rosbag > /dev/null; then
  first_bag=$(find "$SCRATCH/exp/bags" -name '*.bag' | sort | head -1)
  rosbag filter "$first_bag" "$SCRATCH/run_info_only.bag" "topic == '/vibrobed/run_info'" > /dev/null 2>&1 || fail "rosbag filter failed"
  expect_error "no vibrobed/IntruderState messages" "$SCRATCH/run_info_only.bag"
else
  echo "pipeline_test: note: no rosbag command; skipping the bag-without-IntruderState check"
fi

# --- 5. wavelength: one short point (the f, Gamma and N sweeps share it) ----------------------
step "vibrobed wavelength (short)"
"$BIN" wavelength --scene config/wavelength.yaml --duration 1.5 --settle 0.5 --frequencies 10 --gammas 3.6 \
  --counts 600 --out "$SCRATCH/wl" > "$SCRATCH/wl.out" 2> "$SCRATCH/wl.err" || { cat "$SCRATCH/wl.err" >&2; fail "wavelength exited non-zero"; }
[ -s "$SCRATCH/wl/wavelength.csv" ] || fail "wavelength.csv missing"
[ "$(count_rows "$SCRATCH/wl/wavelength.csv")" = 3 ] || fail "wavelength.csv: expected 3 rows (f, gamma, N sweeps)"
[ "$(column "$SCRATCH/wl/wavelength.csv" sweep | sort | tr '\n' ' ')" = "N f gamma " ] || fail "wavelength.csv: wrong sweeps"
grep -q "^verdict:" "$SCRATCH/wl/wavelength.txt" || fail "wavelength.txt has no verdict"
grep -q "1 distinct runs" "$SCRATCH/wl.err" || fail "the shared sweep point was not simulated once"

# --- 6. run --trajectory-csv (Fig. 1) ------------------------------------------------------
step "vibrobed run --trajectory-csv"
"$BIN" run --scene config/main_experiment.yaml --duration 1.0 --set intruder.insert_time_s=0.3 \
  --set intruder.diameter_ratio=15 --set intruder.mass_ratio=1 --trajectory-csv "$SCRATCH/trajectory.csv" \
  --snapshot-every 0.25 > "$SCRATCH/run.out" 2> "$SCRATCH/run.err" || { cat "$SCRATCH/run.err" >&2; fail "run exited non-zero"; }
T="$SCRATCH/trajectory.csv"
[ -s "$T" ] || fail "trajectory.csv missing"
[ "$(column "$T" kind | grep -cx floor)" = 101 ] || fail "trajectory.csv: expected 101 floor rows (100 Hz over 1 s)"
nint=$(column "$T" kind | grep -cx intruder)
if [ "$nint" -lt 65 ] || [ "$nint" -gt 71 ]; then
  fail "trajectory.csv: $nint intruder rows, expected ~70 (0.3 s .. 1 s at 100 Hz)"
fi
[ "$(rows "$T" | awk -F, '$2 == "granule"' | cut -d, -f1 | sort -u | wc -l | tr -d ' ')" = 5 ] ||
  fail "trajectory.csv: expected 5 bed snapshots (every 0.25 s)"
grep -q "^# meta: insertion_time_s = 0.3" "$T" || fail "trajectory.csv: no insertion_time_s metadata"

# --- 7. figures ------------------------------------------------------------------------------
if /usr/bin/python3 -c "import matplotlib, numpy" 2> /dev/null; then
  step "scripts/figures.py"
  mkdir -p "$SCRATCH/all"
  cp "$AN"/*.csv "$SCRATCH/wl/wavelength.csv" "$T" "$SCRATCH/all/"
  /usr/bin/python3 scripts/figures.py --in "$SCRATCH/all" --out "$SCRATCH/png" > "$SCRATCH/figures.out" 2>&1 ||
    { cat "$SCRATCH/figures.out" >&2; fail "figures.py failed"; }
  for p in fig1_intruder_tossing fig2_msd fig3_diffusion fig_bottom_height fig_wavelength fig_stability; do
    [ -s "$SCRATCH/png/$p.png" ] || fail "figures.py did not draw $p.png"
    [ "$(head -c 4 "$SCRATCH/png/$p.png" | tail -c 3)" = PNG ] || fail "$p.png is not a PNG"
  done
else
  echo "pipeline_test: SKIP figures: /usr/bin/python3 has no matplotlib (apt-get install python3-matplotlib)"
fi

step "PASS"
