#!/bin/bash
# The closed-loop manipulation demo's study (docs/manipulation_controller.md): runs
# launch/manipulation_demo.launch at real_time_factor 0 for seeds 1..SEEDS, in closed and in
# open mode (seed 1 closed, seed 1 open, seed 2 closed, ...: one run at a time, the two modes
# under the same load), and collects the controllers' result files into OUT/results.csv and a
# summary (success rate per mode with a Wilson 95 % interval, mean time within tolerance, B's
# displacement, wall time per run, the command, the machine and the date) into OUT/summary.txt.
#
# Usage: bash scripts/manipulation_demo_study.sh [SEEDS=20] [DURATION=60]
#   environment: OUT (default docs/results/manipulation/demo), EVAL_S (default 20),
#   OPEN_SWITCH_S (default DURATION - EVAL_S: the open protocol holds over the evaluation
#   window), TARGET_X_D0 (default 45), ROS_PORT (default 11811: its own master, not 11311),
#   VIBROBED_BUILD_DIR (default build-release).
# Exit status: 0 when every run ended with status 0 and wrote its result, else 1.
set -eo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
export PATH=/usr/bin:/bin:$PATH   # Debian's python3 for the ROS tools
SEEDS=${1:-20}
DURATION=${2:-60}
case $SEEDS in '' | *[!0-9]* | 0) echo "manipulation_demo_study: SEEDS = '$SEEDS': allowed: an integer >= 1" >&2; exit 2 ;; esac
python3 -c "import sys; d = float(sys.argv[1]); assert d > 0 and d == d" "$DURATION" 2>/dev/null || {
  echo "manipulation_demo_study: DURATION = '$DURATION': allowed: a number of simulated seconds > 0" >&2; exit 2; }
EVAL_S=${EVAL_S:-20}
OPEN_SWITCH_S=${OPEN_SWITCH_S:-$(python3 -c "import sys; print(float(sys.argv[1]) - float(sys.argv[2]))" "$DURATION" "$EVAL_S")}
TARGET_X_D0=${TARGET_X_D0:-45}
OUT=${OUT:-$ROOT/docs/results/manipulation/demo}
BUILD=${VIBROBED_BUILD_DIR:-build-release}
PORT=${ROS_PORT:-11811}
[ -f "$BUILD/devel/setup.bash" ] || { echo "manipulation_demo_study: no $BUILD/devel/setup.bash: run scripts/build.sh first" >&2; exit 2; }
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
export ROS_MASTER_URI=http://localhost:$PORT
mkdir -p "$OUT/runs" "$OUT/logs"
SCRATCH=$(mktemp -d /tmp/vibrobed-manip-study.XXXXXX)
export ROS_HOME=$SCRATCH/ros_home
mkdir -p "$ROS_HOME"
COMMAND="bash scripts/manipulation_demo_study.sh $SEEDS $DURATION (EVAL_S=$EVAL_S OPEN_SWITCH_S=$OPEN_SWITCH_S TARGET_X_D0=$TARGET_X_D0)"
START=$(date -u +%Y-%m-%dT%H:%M:%SZ)
echo "manipulation_demo_study: $COMMAND -> $OUT ($START)"
status=0
: > "$OUT/runs.txt"
for seed in $(seq 1 "$SEEDS"); do
  for mode in closed open; do
    result=$OUT/runs/${mode}_${seed}.yaml
    log=$OUT/logs/${mode}_${seed}.log
    rm -f "$result"
    t0=$(date +%s.%N)
    rc=0
    roslaunch -p "$PORT" vibrobed manipulation_demo.launch duration:="$DURATION" seed:="$seed" \
      mode:="$mode" real_time_factor:=0 eval_s:="$EVAL_S" open_switch_s:="$OPEN_SWITCH_S" \
      target_x_d0:="$TARGET_X_D0" result_file:="$result" > "$log" 2>&1 || rc=$?
    t1=$(date +%s.%N)
    wall=$(python3 -c "import sys; print('%.2f' % (float(sys.argv[2]) - float(sys.argv[1])))" "$t0" "$t1")
    summary=$(sed 's/\x1b\[[0-9;]*m//g' "$log" | grep -o "manipulation_controller: $mode seed.*" | tail -1 || true)
    echo "$mode $seed $rc $wall" >> "$OUT/runs.txt"
    echo "  $mode seed $seed: exit $rc, ${wall} s wall: ${summary:-no summary line}"
    if [ "$rc" != 0 ] || [ ! -f "$result" ]; then status=1; fi
  done
done
rm -rf "$SCRATCH"

python3 - "$OUT" "$COMMAND" "$START" <<'PY'
import csv, math, os, platform, subprocess, sys
out, command, start = sys.argv[1:4]
runs = [l.split() for l in open(os.path.join(out, "runs.txt")) if l.strip()]
rows, keys = [], []
for mode, seed, rc, wall in runs:
    row = {"mode": mode, "seed": seed, "launch_exit_status": rc, "launch_wall_s": wall}
    path = os.path.join(out, "runs", f"{mode}_{seed}.yaml")
    if os.path.exists(path):
        for line in open(path):
            if line.startswith("#") or ": " not in line:
                continue
            k, v = line.rstrip("\n").split(": ", 1)
            row[k] = v
            if k not in keys:
                keys.append(k)
    rows.append(row)
cols = ["mode", "seed", "launch_exit_status", "launch_wall_s"] + [k for k in keys if k not in ("mode", "seed")]
with open(os.path.join(out, "results.csv"), "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=cols, restval="")
    w.writeheader()
    for r in rows:
        w.writerow(r)

def wilson(k, n, z=1.959964):
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    c = (p + z * z / (2 * n)) / (1 + z * z / n)
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (max(0.0, c - h), min(1.0, c + h))

def num(r, k):
    try:
        v = float(r.get(k, "nan").replace(".nan", "nan"))
    except ValueError:
        return float("nan")
    return v

def mean_sd(vals):
    vals = [v for v in vals if v == v]
    if not vals:
        return "n/a"
    m = sum(vals) / len(vals)
    sd = math.sqrt(sum((v - m) ** 2 for v in vals) / (len(vals) - 1)) if len(vals) > 1 else 0.0
    return f"{m:.2f} +- {sd:.2f} (n = {len(vals)})"

lines = [f"# vibrobed closed-loop manipulation demo study (docs/manipulation_controller.md)",
         f"command: {command}",
         f"date: {start} .. " + subprocess.run(["date", "-u", "+%Y-%m-%dT%H:%M:%SZ"], capture_output=True, text=True).stdout.strip(),
         "uname -a: " + subprocess.run(["uname", "-a"], capture_output=True, text=True).stdout.strip(),
         "nproc: " + subprocess.run(["nproc"], capture_output=True, text=True).stdout.strip(),
         "cpu: " + next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?"),
         "success: A within tolerance_d0 of the target at every ~intruders sample of the last eval_s s of sim time",
         ""]
# The controller's settings as each run recorded them: one set, unless a file was edited
# while the study ran (config/manipulation_controller.yaml is read by every roslaunch).
setting_keys = ["target_x_d0", "tolerance_d0", "release_d0", "free_frequency_hz", "free_gamma",
                "hold_frequency_hz", "hold_gamma", "filter_s", "enter_debounce_s",
                "leave_debounce_s", "duration_s", "eval_s"]
sets = {}
for r in rows:
    key = tuple((k, r.get(k, "?")) for k in setting_keys)
    sets.setdefault(key, []).append(f"{r['mode']}_{r['seed']}")
for key, who in sets.items():
    lines.append(("settings: " if len(sets) == 1 else f"settings ({len(who)} runs): ")
                 + ", ".join(f"{k} {v}" for k, v in key))
if len(sets) > 1:
    lines.append("WARNING: the runs used different settings (see above): the rates below mix them")
lines.append("")
for mode in ("closed", "open"):
    rs = [r for r in rows if r["mode"] == mode]
    done = [r for r in rs if r.get("success") in ("true", "false")]
    k = sum(1 for r in done if r["success"] == "true")
    n = len(rs)
    lo, hi = wilson(k, n)
    lines.append(f"[{mode}] runs {n}, with a result {len(done)} (a run without one counts as a failure)")
    lines.append(f"  success {k}/{n} = {k / n if n else float('nan'):.2f}, Wilson 95 % interval [{lo:.2f}, {hi:.2f}]")
    lines.append("  A in tolerance over the evaluation window [s]: " + mean_sd([num(r, "a_in_tolerance_eval_s") for r in done]))
    lines.append("  A final distance to the target [d0]: " + mean_sd([num(r, "a_final_distance_d0") for r in done]))
    lines.append("  A first within tolerance at [s]: " + mean_sd([num(r, "a_first_reach_s") for r in done]) + " (runs where it never was: "
                 + str(sum(1 for r in done if num(r, "a_first_reach_s") != num(r, "a_first_reach_s"))) + ")")
    lines.append("  time in the hold setting [s]: " + mean_sd([num(r, "hold_time_s") for r in done]))
    lines.append("  switches free <-> hold applied: " + mean_sd([num(r, "switches") for r in done]))
    lines.append("  A RMS displacement over the hold [d0]: " + mean_sd([num(r, "a_rms_displacement_hold_d0") for r in done]))
    lines.append("  B RMS displacement over the hold [d0]: " + mean_sd([num(r, "b_rms_displacement_hold_d0") for r in done]))
    lines.append("  |B net displacement over the hold| [d0]: " + mean_sd([abs(num(r, "b_net_displacement_hold_d0")) for r in done]))
    lines.append("  |B net displacement, whole run| [d0]: " + mean_sd([abs(num(r, "b_net_displacement_d0")) for r in done]))
    lines.append("  wall time per run, roslaunch included [s]: " + mean_sd([float(r["launch_wall_s"]) for r in rs]))
    lines.append("  launch exit status != 0: " + str(sum(1 for r in rs if r["launch_exit_status"] != "0")))
    lines.append("")
open(os.path.join(out, "summary.txt"), "w").write("\n".join(lines))
print("\n".join(lines))
PY
exit $status
