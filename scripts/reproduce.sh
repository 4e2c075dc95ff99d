#!/bin/bash
# The exact commands of the full reproduction study (docs/reproduction.md), in order:
#   0. build (Release) into BUILD_DIR;
#   1. the paper's ensemble: 48 intruder types x 100 trials x 2 s -> RUNS_DIR/ensemble/bags
#      (resumable: rerun the script after an interruption), then `vibrobed analyze`;
#   2. the wavelength tests (f, Gamma and N sweeps, 10 s each);
#   3. the Fig. 1 trajectory (m_I = m0, d_I = 15 d0, 2 s);
#   4. the figures (PNG) from the CSVs;
#   5. the sensitivity checks quoted in docs/reproduction.md (fit window, bottom-height window,
#      diameter range of the law, collapse model, ceiling), on reduced ensembles.
# Usage: bash scripts/reproduce.sh [BUILD_DIR (build-repro)] [RUNS_DIR (/work/runs)] [STEPS (all: "1 2 3 4 5")]
#        VIBROBED=/path/to/vibrobed bash scripts/reproduce.sh ...   (use that binary, do not build)
# The bags stay in RUNS_DIR (out of git); the CSVs and reports go to docs/results/, the figures
# to docs/images/. Every command is timed with /usr/bin/time -v (log files next to the outputs).
# A trial stopped by the collapse watchdog is listed in RUNS_DIR/.../failures.txt and makes
# `experiment` exit with 3; the script goes on and the analysis uses the trials that finished.
set -eo pipefail
cd "$(dirname "$0")/.."
export PATH=/usr/bin:/bin:$PATH
BUILD=${1:-build-repro}
RUNS=${2:-/work/runs}
STEPS=${3:-"1 2 3 4 5"}
RES=docs/results
mkdir -p "$RUNS" "$RES" docs/images

timed() {  # timed LOG COMMAND...: runs COMMAND under /usr/bin/time -v, prints its wall time
  local log=$1
  shift
  echo "+ $*"
  local rc=0
  /usr/bin/time -v -o "$log" "$@" || rc=$?
  grep -E "Elapsed \(wall clock\)|Maximum resident" "$log" | sed 's/^\s*/  /'
  return $rc
}
allow_failed_trials() { [ "$1" = 0 ] || [ "$1" = 3 ]; }
has() { [[ " $STEPS " == *" $1 "* ]]; }

if [ -n "$VIBROBED" ]; then
  B=$VIBROBED  # a binary given from outside (e.g. a frozen copy while the sources change): no build
else
  cmake -S . -B "$BUILD" -DCMAKE_BUILD_TYPE=Release > /dev/null
  make -C "$BUILD" -j"$(nproc)" vibrobed > /dev/null
  B=$BUILD/devel/bin/vibrobed
fi
echo "machine: $(nproc) cores, $(lscpu | grep 'Model name' | sed 's/Model name:\s*//'), load $(cut -d' ' -f1-3 /proc/loadavg)"

if has 1; then
  rc=0
  timed "$RUNS/ensemble.time" "$B" experiment --scene config/main_experiment.yaml --trials 100 --out "$RUNS/ensemble" || rc=$?
  allow_failed_trials $rc
  mkdir -p "$RES/ensemble"
  timed "$RES/ensemble/analyze.time" "$B" analyze "$RUNS/ensemble/bags" --out "$RES/ensemble"
  cp "$RUNS/ensemble/failures.txt" "$RES/ensemble/failures.txt" 2> /dev/null || true
fi

if has 2; then
  mkdir -p "$RES/wavelength"
  timed "$RES/wavelength/wavelength.time" "$B" wavelength --scene config/wavelength.yaml --duration 10 --out "$RES/wavelength"
fi

if has 3; then
  mkdir -p "$RES/fig1"
  timed "$RES/fig1/run.time" "$B" run --scene config/main_experiment.yaml --set intruder.diameter_ratio=15 \
    --set intruder.mass_ratio=1 --trajectory-csv "$RES/fig1/trajectory.csv" | tee "$RES/fig1/run_summary.txt"
fi

if has 4; then
  for d in ensemble wavelength fig1; do
    if [ -d "$RES/$d" ]; then
      /usr/bin/python3 scripts/figures.py --in "$RES/$d" --out docs/images --mass 1 --diameter 7
    fi
  done
fi

if has 5; then
  S=$RES/sensitivity
  mkdir -p "$S"
  # Analysis choices on the full ensemble: fit window, law range, bottom-height window.
  "$B" analyze "$RUNS/ensemble/bags" --out "$S/fit_0.4_1.4" --fit-start 0.4 > /dev/null
  "$B" analyze "$RUNS/ensemble/bags" --out "$S/fit_0.2_1.0" --fit-end 1.0 > /dev/null
  "$B" analyze "$RUNS/ensemble/bags" --out "$S/fit_0.1_1.4" --fit-start 0.1 > /dev/null
  "$B" analyze "$RUNS/ensemble/bags" --out "$S/law_d_ge_5" --law-min-diameter 5 > /dev/null
  "$B" analyze "$RUNS/ensemble/bags" --out "$S/height_after_0.2" --height-start 0.2 > /dev/null
  # Stability with the wavelength measured in the aperiodic box at f = 10 Hz, Gamma = 3.6,
  # 6 layers (38.2 d0 = 0.0573 m, docs/results/wavelength) instead of W = 30 d0.
  "$B" analyze "$RUNS/ensemble/bags" --out "$S/stability_lambda_38d0" --wavelength 0.0573 > /dev/null
  # Their msd.csv equals docs/results/ensemble/msd.csv (these options do not change the MSD).
  rm -f "$S"/fit_*/msd.csv "$S"/law_d_ge_5/msd.csv "$S"/height_after_0.2/msd.csv "$S"/stability_lambda_38d0/msd.csv
  # Eq. 8 fitted in linear D space (nonlinear least squares) instead of ln D: the paper does not
  # say which; a linear-space fit weights the large-D types.
  /usr/bin/python3 - "$RES/ensemble/diffusion.csv" > "$S/linear_space_fit.txt" << 'PY'
import sys
import numpy as np
rows = [l.strip().split(",") for l in open(sys.argv[1]) if not l.startswith("#")]
col = {n: i for i, n in enumerate(rows[0])}
r = np.array([[float(x) for x in row] for row in rows[1:]])
m, d = r[:, col["mass_ratio"]], r[:, col["diameter_ratio"]]
D, se = r[:, col["D_m2ps"]] * 1e4, r[:, col["D_stderr_m2ps"]] * 1e4  # cm^2/s
def fit(mask, sigma=None):
    X = np.c_[np.ones(mask.sum()), np.log(m[mask]), np.log(d[mask])]
    y = D[mask]
    w = np.ones(mask.sum()) if sigma is None else 1.0 / sigma[mask] ** 2
    p = np.linalg.lstsq(X, np.log(y), rcond=None)[0]  # start: the ln-space fit
    for _ in range(200):  # Gauss-Newton on D = exp(X p)
        pred = np.exp(X @ p)
        J = pred[:, None] * X
        A = J.T @ (w[:, None] * J)
        step = np.linalg.solve(A, J.T @ (w * (y - pred)))
        p = p + step
        if np.abs(step).max() < 1e-13:
            break
    res = y - np.exp(X @ p)
    cov = (w * res ** 2).sum() / (mask.sum() - 3) * np.linalg.inv(A)
    e = np.sqrt(np.diag(cov))
    return "k = %.2f +- %.2f cm^2/s, alpha = %.3f +- %.3f, beta = %.3f +- %.3f (n = %d)" % (
        np.exp(p[0]), np.exp(p[0]) * e[0], p[1], e[1], p[2], e[2], mask.sum())
ok = np.isfinite(D) & (D > 0)
print("Eq. 8 by nonlinear least squares in D (cm^2/s), from", sys.argv[1])
print("unweighted, all types:      ", fit(ok))
print("unweighted, d/d0 >= 3:      ", fit(ok & (d >= 3)))
print("unweighted, d/d0 >= 5:      ", fit(ok & (d >= 5)))
print("weighted by bootstrap stderr:", fit(ok, se))
PY
  # Wavelength: other seeds (the scatter of lambda between runs).
  for seed in 2 3; do
    timed "$S/wavelength_seed$seed.time" "$B" wavelength --scene config/wavelength.yaml --duration 10 --seed $seed \
      --out "$S/wavelength_seed$seed" > /dev/null
  done
  # Model choices on a reduced ensemble (4 diameters x 2 masses x 40 trials): the collapse
  # remedy's contact time, the paper's bare v_crit rule, the ceiling height, the master seed.
  # shellcheck disable=SC2054
  RED=(--scene config/main_experiment.yaml --trials 40 --diameters 3,7,15,23 --masses 1,8)
  for v in "base" "tc1e-6 --set collapse.tc_s=1e-6" "tc1e-4 --set collapse.tc_s=1e-4" \
    "vcrit --set collapse.model=vcrit" "ceiling1000 --set container.ceiling_d0=1000" "seed2 --seed 2"; do
    read -r name args <<< "$v"
    rc=0
    # shellcheck disable=SC2086
    timed "$RUNS/reduced_$name.time" "$B" experiment "${RED[@]}" $args --out "$RUNS/reduced_$name" > /dev/null || rc=$?
    allow_failed_trials $rc
    "$B" analyze "$RUNS/reduced_$name/bags" --out "$S/reduced_$name" > /dev/null
    cp "$RUNS/reduced_$name/failures.txt" "$S/reduced_$name/failures.txt" 2> /dev/null || true
  done
fi
echo "done"
