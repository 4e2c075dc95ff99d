#!/bin/bash
# End-to-end check of the reproduction pipeline on a reduced study (a few intruder types, a few
# trials, short runs). It checks that the pipeline works and that its D values stay within
# ranges taken from a reference run (below), NOT the paper's numbers:
#   experiment (and its resume) -> analyze (CSVs, report, error messages) -> wavelength ->
#   run --trajectory-csv -> scripts/figures.py (PNGs; skipped if matplotlib is missing).
# Usage (CMake runs it from the repo root): bash test/cli/pipeline_test.sh VIBROBED_BINARY SCRATCH_DIR
set -eo pipefail
# shellcheck source=test/cli/lib.sh
source "$(dirname "$0")/lib.sh"
cli_test_setup pipeline_test "$@"
START=$(date +%s)
step() { echo "pipeline_test: [$(($(date +%s) - START)) s] $*"; }
[ -x "$BIN" ] || fail "$BIN is not an executable"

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
# Exit 3 (trials stopped by the collapse watchdog) is a failure here: every trial must finish.
[ "$rc" = 0 ] || { cat "$SCRATCH/exp1.err" "$SCRATCH/exp/failures.txt" >&2; fail "experiment exited with $rc"; }
NBAGS=$(find "$SCRATCH/exp/bags" -name '*.bag' | wc -l | tr -d ' ')
[ "$NBAGS" = 12 ] || fail "$NBAGS bags written, expected 12"
[ -z "$(find "$SCRATCH/exp/bags" -name '*.tmp')" ] || fail "temporary bag files left behind"
for t in d1_m1 d7_m1 d1_m4 d7_m4; do
  n=$(find "$SCRATCH/exp/bags/$t" -name '*.bag' | wc -l | tr -d ' ')
  [ "$n" = 3 ] || fail "type $t has $n bags, expected 3"
done

# --- 2. the same command again must resume: no finished trial is redone ----------------------
step "experiment again (resume)"
find "$SCRATCH/exp/bags" -name '*.bag' -printf '%p %s %T@\n' | sort > "$SCRATCH/bags_before.txt"
rc=0
"$BIN" "${EXP[@]}" > "$SCRATCH/exp2.out" 2> "$SCRATCH/exp2.err" || rc=$?
[ "$rc" = 0 ] || fail "second experiment exited with $rc"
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
# D per type within the range of a reference run, made with this very command on
# 2026-12-15 (commit 85990e1, Debian 12, 2-core AMD EPYC VM, shared):
#   vibrobed experiment --scene config/main_experiment.yaml --trials 3 --diameters 1,7 --masses 1,4
#     --duration 1.0 --set intruder.insert_time_s=0.3 --jobs 2, then
#   vibrobed analyze ... --fit-start 0.0 --fit-end 0.7 --bootstrap 200
# gave D = 1.594 +- 0.852, 2.389 +- 1.273, 1.687 +- 0.671, 4.994 +- 3.363 cm^2/s (bootstrap SE)
# for (m/m0, d/d0) = (1, 1), (1, 7), (4, 1), (4, 7). With the default collapse treatment of
# issue 9 (commit 1382f05) the same command gave 0.237, 19.3, 0.553 and 6.29 cm^2/s: three
# trials of 0.7 s give D to within a factor of about 8 only (r^2 of the (1, 1) fit: 0.09). The
# range is therefore a decade either way of the first reference: it tolerates another right
# trajectory and still catches a D off by its units (1e4 for cm^2), by W^2, or an intruder that
# stops moving (D = 0) or runs away.
column "$AN/diffusion.csv" mass_ratio > "$SCRATCH/m.txt"
column "$AN/diffusion.csv" diameter_ratio > "$SCRATCH/d.txt"
column "$AN/diffusion.csv" D_m2ps > "$SCRATCH/D.txt"
column "$AN/diffusion.csv" D_stderr_m2ps > "$SCRATCH/se.txt"
checked=0
while IFS=' ' read -r m d D se; do
  case "$m,$d" in
    1,1) lo=0.159e-4 hi=15.94e-4 ;;
    1,7) lo=0.239e-4 hi=23.89e-4 ;;
    4,1) lo=0.169e-4 hi=16.87e-4 ;;
    4,7) lo=0.499e-4 hi=49.94e-4 ;;
    *) fail "diffusion.csv: unexpected type m/m0 = $m, d/d0 = $d" ;;
  esac
  awk -v d="$D" -v lo="$lo" -v hi="$hi" 'BEGIN { exit !(d + 0 == d && d >= lo && d <= hi) }' ||
    fail "diffusion.csv: type ($m, $d): D = $D m^2/s outside the reference range [$lo, $hi]"
  awk -v s="$se" 'BEGIN { exit !(s + 0 == s && s > 0) }' || fail "diffusion.csv: type ($m, $d): bootstrap stderr $se"
  checked=$((checked + 1))
done < <(paste -d' ' "$SCRATCH/m.txt" "$SCRATCH/d.txt" "$SCRATCH/D.txt" "$SCRATCH/se.txt")
[ "$checked" = 4 ] || fail "diffusion.csv: $checked types checked, expected 4"
column "$AN/fit.csv" label > "$SCRATCH/labels.txt"
grep -qx paper "$SCRATCH/labels.txt" || fail "fit.csv has no paper row"
grep -qx unweighted "$SCRATCH/labels.txt" || fail "fit.csv has no fitted (unweighted) row"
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
expect_error "no .bag" "$SCRATCH/empty"  # "no .bag/.h5 files in ...": every format this build reads
expect_error "no such file" "$SCRATCH/does_not_exist.bag"
{ yes "not a bag" || true; } | head -c 4096 > "$SCRATCH/garbage.bag"  # deterministic garbage (yes ends by SIGPIPE)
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
