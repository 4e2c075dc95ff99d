#!/bin/bash
# The node's real-time capacity (issue 14): runs vibrobed_node at real_time_factor 1 on the
# main scene widened to W d0 (N = 6 W granules: the main scene's depth, its intruder kept) for
# SECONDS wall seconds per width, records ~performance with `rostopic echo -p`, and reports per
# width the share of one-second windows with keeping_up true after a warm-up (the lattice's
# landing and the intruder's insertion: the first WARMUP windows), and the achieved real-time
# factor. The capacity is the widest bed whose every window after the warm-up kept up.
#
#   bash scripts/node_capacity.sh [--widths 30,100,200,300] [--seconds 25] [--warmup 5]
#        [--node PATH] --out DIR
#
# Results: DIR/summary.txt (a table and the capacity), DIR/W<width>/performance.csv and the
# node's log, DIR/machine.txt. Nothing else should run on the machine meanwhile: the node is
# measured in wall time.
set -eo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export PATH=/usr/bin:/bin:$PATH  # Debian's python3 for the ROS tools
widths=30,100,200,300 seconds=25 warmup=5 out="" node=""
while [ $# -gt 0 ]; do
  case "$1" in
    --widths) widths=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --warmup) warmup=$2; shift 2 ;;
    --node) node=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    *) echo "node_capacity.sh: unknown argument '$1' (allowed: --widths, --seconds, --warmup, --node, --out)" >&2; exit 2 ;;
  esac
done
[ -n "$out" ] || { echo "node_capacity.sh: --out DIR is required" >&2; exit 2; }
python3 - "$widths" "$seconds" "$warmup" <<'EOF' || exit 2
import math, sys
w, s, u = sys.argv[1:4]
try:
    ws = [float(x) for x in w.split(",")]
    ok = all(math.isfinite(x) and 3 <= x <= 100000 for x in ws)
except ValueError:
    ok = False
if not ok:
    sys.exit("node_capacity.sh: --widths must be comma-separated widths in d0, each in [3, 100000], got '%s'" % w)
try:
    s, u = float(s), int(u)
except ValueError:
    sys.exit("node_capacity.sh: --seconds must be a number and --warmup an integer")
if not (math.isfinite(s) and s > u + 2 and u >= 0):
    sys.exit("node_capacity.sh: --seconds must exceed --warmup + 2 (windows are 1 s), got %s and %s" % (s, u))
EOF
BUILD=${VIBROBED_BUILD_DIR:-build-release}
[ -f "$BUILD/devel/setup.bash" ] || { echo "node_capacity.sh: no $BUILD/devel: run scripts/build.sh" >&2; exit 2; }
[ -n "$node" ] || node="$BUILD/devel/lib/vibrobed/vibrobed_node"
[ -x "$node" ] || { echo "node_capacity.sh: no node binary at $node" >&2; exit 2; }
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
mkdir -p "$out"
out=$(cd "$out" && pwd)
# shellcheck source=scripts/lib_ros.sh
source scripts/lib_ros.sh
machine_info "$ROOT" "$(printf '%q ' bash scripts/node_capacity.sh --widths "$widths" --seconds "$seconds" --warmup "$warmup" --out "$out")" > "$out/machine.txt"

PIDS=()
trap stop_pids_term EXIT
start_private_master "$out" node_capacity.sh

for w in ${widths//,/ }; do
  n=$(python3 -c "print(int(round(6 * $w)))")
  dir="$out/W$w"
  mkdir -p "$dir"
  rostopic echo -p /vibrobed/performance > "$dir/performance.csv" 2> "$dir/echo.log" &
  echo_pid=$!
  PIDS+=("$echo_pid")
  "$node" __name:=vibrobed _scene:="$ROOT/config/main_experiment.yaml" _real_time_factor:=1 \
    _overrides:="container.width_d0=$w; granule.count=$n" > "$dir/node.log" 2>&1 &
  node_pid=$!
  PIDS+=("$node_pid")
  sleep "$seconds"
  kill -INT "$node_pid" 2> /dev/null || true
  wait "$node_pid" 2> /dev/null || true
  kill -TERM "$echo_pid" 2> /dev/null || true
  wait "$echo_pid" 2> /dev/null || true
  echo "node_capacity.sh: W = $w d0, N = $n done" >&2
done
echo "end: $(date -u '+%Y-%m-%d %H:%M:%S UTC'), loadavg $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/machine.txt"

python3 - "$out" "$widths" "$warmup" <<'EOF'
import csv, os, statistics, sys
out, widths, warmup = sys.argv[1], sys.argv[2].split(","), int(sys.argv[3])
lines = ["| W [d0] | N | windows after warm-up | keeping_up | achieved real-time factor: median (min) | events per simulated second |",
         "|---|---|---|---|---|---|"]
capacity = None
for w in widths:
    path = os.path.join(out, "W" + w, "performance.csv")
    rows = list(csv.DictReader(open(path))) if os.path.exists(path) else []
    rows = rows[warmup:]
    n = int(round(6 * float(w)))
    if not rows:
        lines.append(f"| {w} | {n} | 0 | (no samples) | | |")
        continue
    up = [r["field.keeping_up"] in ("1", "True", "true") for r in rows]
    rtf = [float(r["field.real_time_factor"]) for r in rows]
    eps = [float(r["field.events_per_sim_second"]) for r in rows]
    lines.append(f"| {w} | {n} | {len(rows)} | {sum(up)} of {len(up)} | {statistics.median(rtf):.3f} ({min(rtf):.3f}) | {statistics.median(eps):.3g} |")
    if all(up):
        capacity = (w, n) if capacity is None or float(w) > float(capacity[0]) else capacity
with open(os.path.join(out, "summary.txt"), "w") as f:
    f.write("\n".join(lines) + "\n\n")
    f.write(("capacity: W = %s d0, N = %d (every window after the warm-up kept up at real_time_factor 1)\n" % capacity)
            if capacity else "capacity: none of the widths kept up in every window\n")
print(open(os.path.join(out, "summary.txt")).read(), end="")
EOF
