#!/bin/bash
# rosbag record and vibrobed_recorder side by side (docs/ros.md, "Soak"): one vibrobed_node on
# the main scene at real_time_factor 0 (niced, as in scripts/soak.sh), both recorders
# subscribed to ~intruder/state, ~bed_state, ~performance and ~run_info (the node waits for
# both). STOPS times, both recorders are stopped together (SIGSTOP) for STOP_S wall seconds,
# as a loaded machine starves them, then resumed; then the node is paused, both are stopped
# with SIGINT, and each bag is read back: the k-th sample is stamped k / rate, so the samples
# missing between the first and the last are known from the stamps alone.
# Usage: scripts/recorder_vs_rosbag.sh [OUT_DIR [STOPS [STOP_S]]]
#   OUT_DIR (build-release/recorder_vs_rosbag): result.txt, recorder.txt, the logs; the bags are
#   deleted unless KEEP_BAG=1. STOPS (5), STOP_S (1.5: short enough for the node's publisher
#   queues (1000 intruder states, 200 bed states) and the sockets to hold what is published
#   meanwhile, so that what is lost is lost in the recorders' subscriber queues; longer stops
#   make the node drop too, which vibrobed_recorder then counts as lost upstream).
# Exit: 0 vibrobed_recorder's bag misses nothing and it exited 0; 1 otherwise; 2 setup failed.
# Needs scripts/build.sh first.
set -eo pipefail
cd "$(dirname "$0")/.."
export PATH=/usr/bin:/bin:$PATH  # Debian's python3 for the ROS tools
BUILD=${VIBROBED_BUILD_DIR:-build-release}
OUT=${1:-$BUILD/recorder_vs_rosbag}
STOPS=${2:-5}
STOP_S=${3:-1.5}
[[ "$STOPS" =~ ^[0-9]+$ ]] || { echo "recorder_vs_rosbag.sh: STOPS must be an integer >= 0, got '$STOPS'" >&2; exit 2; }
python3 -c "import math,sys; v=float(sys.argv[1]); sys.exit(0 if math.isfinite(v) and 0 < v <= 60 else 1)" \
  "$STOP_S" 2> /dev/null || { echo "recorder_vs_rosbag.sh: STOP_S must be seconds in (0, 60], got '$STOP_S'" >&2; exit 2; }
[ -x "$BUILD/devel/lib/vibrobed/vibrobed_recorder" ] ||
  { echo "recorder_vs_rosbag.sh: no $BUILD/devel/lib/vibrobed/vibrobed_recorder: run scripts/build.sh" >&2; exit 2; }
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
rm -f "$OUT"/rosbag.bag* "$OUT"/vibrobed.bag* "$OUT"/recorder.txt "$OUT"/result.txt
PIDS=()
# shellcheck source=scripts/lib_ros.sh
source scripts/lib_ros.sh
trap stop_pids_term EXIT
start_private_master "$OUT" recorder_vs_rosbag.sh

N=/vibrobed
TOPICS="$N/intruder/state $N/bed_state $N/performance $N/run_info"
# shellcheck disable=SC2086
/usr/lib/rosbag/record __name:=record_rosbag --tcpnodelay -O "$OUT/rosbag.bag" $TOPICS > "$OUT/rosbag.log" 2>&1 &
RB=$!
PIDS+=("$RB")
"$BUILD/devel/lib/vibrobed/vibrobed_recorder" __name:=record_vibrobed _output:="$OUT/vibrobed.bag" \
  _topics:="$TOPICS" _summary:="$OUT/recorder.txt" > "$OUT/vibrobed.log" 2>&1 &
VR=$!
PIDS+=("$VR")
nice -n 10 "$BUILD/devel/lib/vibrobed/vibrobed_node" __name:=vibrobed _scene:="$PWD/config/main_experiment.yaml" \
  _real_time_factor:=0 _wait_for_subscribers:=true _wait_for_subscribers_count:=2 \
  _intruder_rate_hz:=100 _bed_state_rate_hz:=30 > "$OUT/node.log" 2>&1 &
NODE=$!
PIDS+=("$NODE")
echo "recorder_vs_rosbag.sh: $STOPS stops of $STOP_S s, results in $OUT"
sleep 8
for _ in $(seq "$STOPS"); do
  kill -STOP "$RB" "$VR"
  sleep "$STOP_S"
  kill -CONT "$RB" "$VR"
  sleep 3
done
rosservice call $N/pause_physics > /dev/null
sleep 3
kill -INT "$RB" "$VR"
wait "$RB" || true
VR_RC=0
wait "$VR" || VR_RC=$?
kill -INT "$NODE"
wait "$NODE" || true
trap - EXIT
stop_pids_term

RC=0
python3 - "$OUT" "$VR_RC" "$STOPS" "$STOP_S" <<'EOF' || RC=$?
import os, struct, sys
import rosbag
out, vr_rc = sys.argv[1], int(sys.argv[2])
rates = {"/vibrobed/intruder/state": 100.0, "/vibrobed/bed_state": 30.0}
rec = dict(l.strip().split("=", 1) for l in open(os.path.join(out, "recorder.txt")) if "=" in l)
lines, ok = ["%s stops of %s s wall; vibrobed_recorder exit code %d" % (sys.argv[3], sys.argv[4], vr_rc)], vr_rc == 0
for topic, rate in rates.items():
    for name in ("rosbag", "vibrobed"):
        ks = []
        for _, raw, _ in rosbag.Bag(os.path.join(out, name + ".bag")).read_messages(topics=[topic], raw=True):
            _, secs, nsecs = struct.unpack_from("<III", raw[1])  # Header: seq, stamp
            ks.append(round((secs + 1e-9 * nsecs) * rate))
        missing = (ks[-1] - ks[0] + 1) - len(ks) if ks else -1
        text = "%-9s %-25s %7d samples, k = %d .. %d, %d missing in between" % (
            name + ":", topic, len(ks), ks[0] if ks else 0, ks[-1] if ks else 0, missing)
        if name == "vibrobed":
            text += "; its counts: %s received, %s written, %s dropped, %s lost upstream" % tuple(
                rec["%s[%s]" % (key, topic)] for key in ("received", "written", "dropped", "lost"))
            ok = ok and missing == 0 and ks[0] == 1
        lines.append(text)
open(os.path.join(out, "result.txt"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
sys.exit(0 if ok else 1)
EOF
[ "${KEEP_BAG:-0}" = 1 ] || rm -f "$OUT/rosbag.bag" "$OUT/vibrobed.bag"
exit $RC
