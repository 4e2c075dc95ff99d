#!/bin/bash
# The exact commands of the manipulation study (docs/manipulation.md), in order:
#   1. the map D(m, d, f): lambda(f, Gamma) in the aperiodic W = 100 d0 box and in the paper's
#      periodic W = 30 d0 box, then the intruder ensemble (d = 3, 7, 15, 23 d0 x m = 1, 2, 4, 8
#      m0 x TRIALS trials x 2 s) and `vibrobed analyze` at every (f, Gamma);
#   2. selectivity: two intruder types in one W = 60 d0 bed (`vibrobed select`), with each
#      alone in the same bed for comparison;
#   3. the paper's unknowns: the power law's sensitivity to the intruder's contact parameters,
#      its moment of inertia, the granule it replaces and the floor phase at insertion;
#   4. the figures (scripts/manipulation_figures.py).
# Usage: bash scripts/manipulation.sh [STEPS ("1 2 3 4")] [RUNS_DIR (/work/runs/manipulation)]
#        VIBROBED=/path/to/vibrobed ...  (that binary; default build-release/devel/bin/vibrobed)
#        TRIALS=20 JOBS=0 FREQS="6 8 10 12 15 20" GAMMAS="2.5 3.6 5" DIAMETERS=3,7,15,23
#        MASSES=1,2,4,8 WL_DURATION=10 RES=docs/results/manipulation IMAGES=docs/images ...
#        (the small versions in test/cli/manipulation_map_test.sh set these)
# Results (CSV, reports, /usr/bin/time -v logs) go to docs/results/manipulation/, the figures to
# docs/images/; the trial files stay in RUNS_DIR. Every step is resumable (experiment's manifest).
set -eo pipefail
cd "$(dirname "$0")/.."
export PATH=/usr/bin:/bin:$PATH
STEPS=${1:-"1 2 3 4"}
RUNS=${2:-/work/runs/manipulation}
B=${VIBROBED:-build-release/devel/bin/vibrobed}
TRIALS=${TRIALS:-20}
JOBS=${JOBS:-0}
FREQS=${FREQS:-"6 8 10 12 15 20"}
GAMMAS=${GAMMAS:-"2.5 3.6 5"}
DIAMETERS=${DIAMETERS:-3,7,15,23}
MASSES=${MASSES:-1,2,4,8}
WL_DURATION=${WL_DURATION:-10}
RES=${RES:-docs/results/manipulation}
IMAGES=${IMAGES:-docs/images}
mkdir -p "$RUNS" "$RES" "$IMAGES"
has() { [[ " $STEPS " == *" $1 "* ]]; }
timed() {  # timed LOG COMMAND...: /usr/bin/time -v into LOG; experiment's 3 (failed trials) is allowed
  local log=$1
  shift
  echo "+ $*"
  local rc=0
  /usr/bin/time -v -o "$log" "$@" > "${log%.time}.log" 2>&1 || rc=$?
  grep -E "Elapsed \(wall clock\)|User time" "$log" | sed 's/^\s*/  /'
  [ $rc = 0 ] || [ $rc = 3 ] || { echo "FAILED ($rc): $* (log ${log%.time}.log)"; return $rc; }
}
echo "machine: $(nproc) cores, $(lscpu | grep 'Model name' | sed 's/Model name:\s*//'), load $(cut -d' ' -f1-3 /proc/loadavg)"
comma() { echo "$*" | tr ' ' ','; }

if has 1; then
  for g in $GAMMAS; do
    mkdir -p "$RES/map/wavelength_aperiodic_g$g" "$RES/map/wavelength_periodic_g$g"
    timed "$RES/map/wavelength_aperiodic_g$g/wavelength.time" "$B" wavelength --scene config/wavelength.yaml \
      --set vibration.gamma=$g --frequencies "$(comma $FREQS)" --gammas $g --counts 600 --duration $WL_DURATION \
      --jobs $JOBS --out "$RES/map/wavelength_aperiodic_g$g"
    timed "$RES/map/wavelength_periodic_g$g/wavelength.time" "$B" wavelength --scene config/main_experiment.yaml \
      --set intruder.enabled=false --set vibration.gamma=$g --frequencies "$(comma $FREQS)" --gammas $g \
      --counts 180 --duration $WL_DURATION --jobs $JOBS --out "$RES/map/wavelength_periodic_g$g"
  done
  for g in $GAMMAS; do
    for f in $FREQS; do
      c=f${f}_g${g}
      mkdir -p "$RES/map/$c"
      timed "$RES/map/$c/experiment.time" "$B" experiment --scene config/main_experiment.yaml \
        --trials $TRIALS --diameters $DIAMETERS --masses $MASSES --jobs $JOBS \
        --set vibration.frequency_hz=$f --set vibration.gamma=$g --out "$RUNS/map/$c"
      cp "$RUNS/map/$c/failures.txt" "$RES/map/$c/failures.txt" 2> /dev/null || true
      # lambda = W = 30 d0 (the periodic box's fundamental, analyze's default); the verdict
      # with the aperiodic box's lambda(f) is computed by the figure script from diffusion.csv.
      timed "$RES/map/$c/analyze.time" "$B" analyze "$RUNS/map/$c/bags" --out "$RES/map/$c"
    done
  done
fi

if has 2; then
  SEL_FREQS=${SEL_FREQS:-"$FREQS"}
  # The pattern of the W = 60 d0 bed (config/selectivity.yaml without its intruders): its
  # stroboscopic lambda is W/2 = 30 d0 at 8-12 Hz and W at 6 Hz; none is significant at 15 and
  # 20 Hz, where the criterion keeps lambda = 30 d0 (docs/manipulation.md).
  mkdir -p "$RES/selectivity/wavelength"
  timed "$RES/selectivity/wavelength/wavelength.time" "$B" wavelength --scene config/main_experiment.yaml \
    --set intruder.enabled=false --set container.width_d0=60 --set granule.count=360 \
    --frequencies "$(comma $FREQS)" --gammas 3.6 --counts 360 --duration $WL_DURATION --jobs $JOBS \
    --out "$RES/selectivity/wavelength"
  timed "$RES/selectivity/select.time" "$B" select --scene config/selectivity.yaml \
    --pairs ${SEL_PAIRS:-15x8/3x1,23x8/7x1,3x8/23x1} --frequencies "$(comma $SEL_FREQS)" \
    --wavelengths "$(comma ${SEL_LAMBDAS:-60 30 30 30 30 30})" \
    --gammas "$(comma ${SEL_GAMMAS:-2.5 3.6 5})" --trials ${SEL_TRIALS:-20} --solo --jobs $JOBS \
    --out "$RES/selectivity"
  mkdir -p "$RES/selectivity_horizontal"
  timed "$RES/selectivity_horizontal/select.time" "$B" select --scene config/selectivity.yaml \
    --pairs ${SEL_PAIRS:-15x8/3x1,23x8/7x1,3x8/23x1} --frequencies "$(comma ${SEL_H_FREQS:-10 15})" \
    --gammas 3.6 --horizontal "$(comma ${SEL_H_AMPS:-0 1 3})" --trials ${SEL_TRIALS:-20} --jobs $JOBS \
    --out "$RES/selectivity_horizontal"
  # The demo controller's hold (docs/manipulation_controller.md): far above the map's 20 Hz.
  mkdir -p "$RES/selectivity_high_f"
  timed "$RES/selectivity_high_f/select.time" "$B" select --scene config/selectivity.yaml \
    --pairs 11x8/3x1,15x8/3x1 --frequencies 20,40,80 --gammas 3.6,5 --trials ${SEL_TRIALS:-20} \
    --solo --jobs $JOBS --out "$RES/selectivity_high_f"
fi

if has 3; then
  # Reduced ensembles (d = 3, 7, 15, 23 d0; m = 1, 8 m0), one knob at a time from the default.
  sens() {  # sens NAME --set ...
    local name=$1
    shift
    mkdir -p "$RES/sensitivity/$name"
    timed "$RES/sensitivity/$name/experiment.time" "$B" experiment --scene config/main_experiment.yaml \
      --trials ${SENS_TRIALS:-40} --diameters 3,7,15,23 --masses 1,8 --jobs $JOBS \
      --out "$RUNS/sensitivity/$name" "$@"
    timed "$RES/sensitivity/$name/analyze.time" "$B" analyze "$RUNS/sensitivity/$name/bags" \
      --out "$RES/sensitivity/$name"
  }
  sens base
  sens contact_frictionless --set intruder.contact.granule.mu=0 --set intruder.contact.wall.mu=0
  sens contact_mu0.5 --set intruder.contact.granule.mu=0.5 --set intruder.contact.wall.mu=0.5
  sens contact_elastic --set intruder.contact.granule.e0=0 --set intruder.contact.wall.e0=0
  sens contact_e0_0.8 --set intruder.contact.granule.e0=0.8 --set intruder.contact.wall.e0=0.8
  sens inertia_0.25 --set intruder.inertia_factor=0.25
  sens inertia_ring --set intruder.inertia_factor=1
  sens replaces_nearest --set intruder.replaces=nearest
  sens replaces_random --set intruder.replaces=random
  # Floor phase at insertion: t0 = 0.6 s is phase 0 of the 10 Hz floor (its lowest point).
  sens phase_0.25 --set intruder.insert_time_s=0.625
  sens phase_0.5 --set intruder.insert_time_s=0.65
  sens phase_0.75 --set intruder.insert_time_s=0.675
fi

if has 4; then
  python3 scripts/manipulation_figures.py "$RES" "$IMAGES"
fi
