#!/bin/bash
# Node soak (docs/ros.md, "Soak"): runs vibrobed_node at real_time_factor 0 (as fast as it can)
# for DURATION_S wall seconds with vibrobed_recorder (the package's bag recorder: rosbag record's
# fixed 100-message subscriber queue dropped messages of a loaded run, see docs/ros.md) and a
# subscriber (test/ros/nodes/soak_monitor), then pauses it and checks:
#   - memory: the node's RSS, sampled every INTERVAL_S wall seconds, stays flat after the
#     warm-up (first 20 % of the run): the fitted growth over the rest is below 1 MiB;
#   - samples: the bag and the subscriber hold exactly floor(rate x T) messages of
#     ~intruder/state and ~bed_state, stamped k / rate (k = 1, 2, ...), T = the final /clock;
#   - /clock never goes backwards (subscriber);
#   - the recorder dropped and lost nothing (its own counts, ~summary) and exited 0.
# Usage: scripts/soak.sh DURATION_S [OUT_DIR]
#   OUT_DIR (default build-release/soak): summary.txt (the report), rss.csv (memory),
#   monitor.txt, recorder.txt (the recorder's counts), bag_info.txt, machine.txt (the command,
#   commit, uname -a, nproc, load average at the start and the end), loadavg.csv.
#   The bag is deleted afterwards unless KEEP_BAG=1 or a check failed.
#   Environment: SCENE (config/main_experiment.yaml), INTERVAL_S (DURATION_S / 120, at least 1),
#   NODE_NICE (10: the node, the one CPU-heavy process, runs below the recorder and the
#   subscriber; start the script itself WITHOUT nice, or the consumers starve, see docs/ros.md),
#   VIBROBED_BUILD_DIR (build-release), SOAK_NO_BUILD=1 (do not build vibrobed_node,
#   vibrobed_recorder and soak_monitor first), SOAK_RTF (0: as fast as possible, as the test suite's
#   ros_soak_60s_rtf0 runs it, alone; 2 is a rate the recorder and the subscriber keep up with
#   on a machine too busy for 0, see docs/ros.md).
# Exit: 0 every check passed, 1 a check failed, 2 bad usage or the setup failed.
set -eo pipefail
cd "$(dirname "$0")/.."
ROOT=$PWD
export PATH=/usr/bin:/bin:$PATH  # Debian's python3 for the ROS tools

usage() {
  echo "usage: scripts/soak.sh DURATION_S [OUT_DIR]  (DURATION_S: wall seconds, a number > 0)" >&2
  exit 2
}
[ $# -ge 1 ] && [ $# -le 2 ] || usage
DURATION_S=$1
python3 -c "import math,sys; v=float(sys.argv[1]); sys.exit(0 if math.isfinite(v) and v > 0 else 1)" \
  "$DURATION_S" 2>/dev/null || {
  echo "soak.sh: DURATION_S must be a finite number of seconds > 0, got '$DURATION_S'" >&2
  exit 2
}
BUILD=${VIBROBED_BUILD_DIR:-build-release}
OUT=${2:-$BUILD/soak}
SCENE=${SCENE:-$ROOT/config/main_experiment.yaml}
INTERVAL_S=${INTERVAL_S:-$(python3 -c "print(max(1.0, $DURATION_S / 120))")}
NODE_NICE=${NODE_NICE:-10}
INTRUDER_RATE_HZ=100
BED_STATE_RATE_HZ=30
CLOCK_RATE_HZ=1000

[ -f "$BUILD/devel/setup.bash" ] || { echo "soak.sh: no $BUILD/devel: run scripts/build.sh" >&2; exit 2; }
# (re-configure first: soak_monitor comes from a glob of test/ros/nodes/*.cpp). SOAK_NO_BUILD=1
# (the ctest version, after `make tests`) uses what is built.
if [ "${SOAK_NO_BUILD:-0}" != 1 ]; then
  { cmake "$BUILD" > /dev/null &&
    cmake --build "$BUILD" --target vibrobed_node vibrobed_recorder soak_monitor -- -j2 > /dev/null; } ||
    { echo "soak.sh: building vibrobed_node, vibrobed_recorder and soak_monitor failed" >&2; exit 2; }
fi
[ -x "$BUILD/devel/lib/vibrobed/soak_monitor" ] ||
  { echo "soak.sh: no $BUILD/devel/lib/vibrobed/soak_monitor: build the tests target" >&2; exit 2; }
[ -x "$BUILD/devel/lib/vibrobed/vibrobed_recorder" ] ||
  { echo "soak.sh: no $BUILD/devel/lib/vibrobed/vibrobed_recorder: run scripts/build.sh" >&2; exit 2; }
# shellcheck disable=SC1091
source "$BUILD/devel/setup.bash"
mkdir -p "$OUT"
OUT=$(cd "$OUT" && pwd)
rm -f "$OUT"/soak.bag "$OUT"/soak.bag.active "$OUT"/summary.txt "$OUT"/monitor.txt "$OUT"/recorder.txt \
  "$OUT"/loadavg.csv "$OUT"/machine.txt
# shellcheck source=scripts/lib_ros.sh
source "$ROOT/scripts/lib_ros.sh"
machine_info "$ROOT" "$(printf '%q ' env SOAK_RTF="${SOAK_RTF:-0}" NODE_NICE="$NODE_NICE" bash scripts/soak.sh "$@")" > "$OUT/machine.txt"
PIDS=()
cleanup() {
  for pid in "${PIDS[@]}"; do kill -INT "$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    alive=0
    for pid in "${PIDS[@]}"; do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ $alive = 1 ] || return 0
    sleep 0.1
  done
  for pid in "${PIDS[@]}"; do kill -KILL "$pid" 2>/dev/null || true; done
  wait 2>/dev/null || true
}
trap cleanup EXIT

start_private_master "$OUT" soak.sh

NODE=/vibrobed
# The package's recorder (rosbag record's subscriber queue is fixed at 100 messages): a queue of
# 100000 messages per topic, a 256 MiB writer buffer, TCP_NODELAY, counts in recorder.txt.
"$BUILD/devel/lib/vibrobed/vibrobed_recorder" __name:=record _output:="$OUT/soak.bag" \
  _topics:="$NODE/intruder/state $NODE/bed_state $NODE/performance $NODE/run_info" \
  _summary:="$OUT/recorder.txt" > "$OUT/record.log" 2>&1 &
RECORD_PID=$!
PIDS+=("$RECORD_PID")
# The node waits for two subscribers on /clock, ~intruder/state, ~bed_state and ~performance
# (the recorder and the monitor), so neither the bag nor the subscriber misses the first samples.
nice -n "$NODE_NICE" "$BUILD/devel/lib/vibrobed/vibrobed_node" __name:=vibrobed \
  _scene:="$SCENE" _real_time_factor:="${SOAK_RTF:-0}" _wait_for_subscribers:=true \
  _wait_for_subscribers_count:=2 _intruder_rate_hz:=$INTRUDER_RATE_HZ _bed_state_rate_hz:=$BED_STATE_RATE_HZ \
  _clock_rate_hz:=$CLOCK_RATE_HZ > "$OUT/node.log" 2>&1 &
NODE_PID=$!
PIDS+=("$NODE_PID")
"$BUILD/devel/lib/vibrobed/soak_monitor" _node:=$NODE _node_pid:=$NODE_PID \
  _recorder_pid:=$RECORD_PID _intruder_rate_hz:=$INTRUDER_RATE_HZ \
  _bed_state_rate_hz:=$BED_STATE_RATE_HZ _interval_s:="$INTERVAL_S" _csv:="$OUT/rss.csv" \
  _summary:="$OUT/monitor.txt" > "$OUT/monitor.log" 2>&1 &
MONITOR_PID=$!
PIDS+=("$MONITOR_PID")

echo "soak.sh: $DURATION_S s wall at real_time_factor ${SOAK_RTF:-0}, scene $SCENE, results in $OUT"
[ "$(nice)" -le 0 ] || echo "soak.sh: warning: running at niceness $(nice): the recorder and the" \
  "subscriber may starve under load and drop messages; the node is niced by NODE_NICE already" >&2
START=$(date +%s.%N)
END=$(python3 -c "print($START + $DURATION_S)")
LOAD_EVERY=$(python3 -c "print(max(1, round($INTERVAL_S)))")  # loop turns (about 1 s each)
echo "wall_s,load1,load5,load15" > "$OUT/loadavg.csv"
TURN=0
while python3 -c "import sys,time; sys.exit(0 if time.time() < $END else 1)"; do
  if [ $((TURN % LOAD_EVERY)) = 0 ]; then
    echo "$(python3 -c "import time; print('%.1f' % (time.time() - $START))"),$(cut -d' ' -f1-3 /proc/loadavg | tr ' ' ,)" >> "$OUT/loadavg.csv"
  fi
  TURN=$((TURN + 1))
  for pid in $NODE_PID $RECORD_PID $MONITOR_PID; do
    kill -0 "$pid" 2> /dev/null || {
      echo "soak.sh: process $pid ended early (see $OUT/*.log)" >&2
      exit 1
    }
  done
  sleep 1
done

# Pause: sim time stops at a slice end, after that slice's samples went out; the paused clock
# is republished (unchanged) at 10 Hz, so the subscriber's last /clock is the final sim time.
rosservice call $NODE/pause_physics > /dev/null
sleep 3
kill -INT "$MONITOR_PID"; wait "$MONITOR_PID" || true
kill -INT "$RECORD_PID"  # writes what it received, closes the bag, renames soak.bag.active
RECORD_RC=0
wait "$RECORD_PID" || RECORD_RC=$?
kill -INT "$NODE_PID"
NODE_RC=0
wait "$NODE_PID" || NODE_RC=$?
trap - EXIT
cleanup
{
  echo "end: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "loadavg at the end: $(cut -d' ' -f1-3 /proc/loadavg)"
} >> "$OUT/machine.txt"

rosbag info "$OUT/soak.bag" > "$OUT/bag_info.txt" 2>&1 || true
RC=0
python3 - "$OUT" "$DURATION_S" "$INTRUDER_RATE_HZ" "$BED_STATE_RATE_HZ" "$NODE_RC" "$SCENE" "$CLOCK_RATE_HZ" \
  "$RECORD_RC" <<'EOF' || RC=$?
import math, os, struct, sys
import numpy as np
import rosbag

out, duration_s, node_rc, scene = sys.argv[1], float(sys.argv[2]), int(sys.argv[5]), sys.argv[6]
clock_rate_hz, record_rc = float(sys.argv[7]), int(sys.argv[8])
rates = {"/vibrobed/intruder/state": float(sys.argv[3]), "/vibrobed/bed_state": float(sys.argv[4])}
mon = dict(line.strip().split("=", 1) for line in open(os.path.join(out, "monitor.txt")) if "=" in line)
final_clock_s = float(mon["last_clock_s"])
lines, failures = [], []

def check(ok, text):
    lines.append(("PASS " if ok else "FAIL ") + text)
    if not ok:
        failures.append(text)

lines.append("scene %s, %.0f s wall at real_time_factor %s, final /clock %.3f s (%.2f x real time)"
             % (os.path.basename(scene), duration_s, os.environ.get("SOAK_RTF", "0"),
                final_clock_s, final_clock_s / duration_s))
check(node_rc == 0, "node exit code %d after SIGINT" % node_rc)

# The recorder's own counts (vibrobed_recorder ~summary): dropped = received but not written
# (writer buffer full, write failed); lost = gaps in Header.seq (a roscpp queue overflowed).
rec_path = os.path.join(out, "recorder.txt")
rec = dict(l.strip().split("=", 1) for l in open(rec_path) if "=" in l) if os.path.exists(rec_path) else {}
check(record_rc == 0 and rec.get("state") == "closed",
      "recorder exit code %d after SIGINT, bag %s, %s" % (
          record_rc, rec.get("state", "no recorder.txt"),
          "no soak.bag.active left" if not os.path.exists(os.path.join(out, "soak.bag.active"))
          else "soak.bag.active LEFT"))
if rec:
    check(int(rec["dropped"]) == 0 and int(rec["lost"]) == 0,
          "recorder: %s received, %s written, %s dropped, %s lost upstream (all topics)"
          % (rec["received"], rec["written"], rec["dropped"], rec["lost"]))
    for topic in sorted(k[len("received["):-1] for k in rec if k.startswith("received[")):
        lines.append("INFO recorder %s: %s received, %s written, %s dropped, %s lost upstream"
                     % (topic, rec["received[%s]" % topic], rec["written[%s]" % topic],
                        rec["dropped[%s]" % topic], rec["lost[%s]" % topic]))
    lines.append("INFO recorder: peak writer buffer %.1f KiB of %.0f MiB, subscriber queue %s "
                 "messages per topic" % (int(rec["peak_buffered_bytes"]) / 1024.0,
                                         int(rec["buffer_bytes"]) / 1048576.0, rec["queue_size"]))
check(int(mon["clock_backwards"]) == 0,
      "/clock: %s ticks received, %s steps backwards" % (mon["clock_ticks"], mon["clock_backwards"]))
lines.append("INFO /clock: %s ticks received of floor(%g Hz x T) = %d published while running "
             "(plus the paused republishing at 10 Hz wall)"
             % (mon["clock_ticks"], clock_rate_hz, math.floor(clock_rate_hz * final_clock_s + 1e-6)))

# Samples: the subscriber and the bag, each stamped k / rate, k = 1 .. floor(rate T).
live = {"/vibrobed/intruder/state": ("intruder_states", "intruder_off_grid"),
        "/vibrobed/bed_state": ("bed_states", "bed_off_grid")}
bag = rosbag.Bag(os.path.join(out, "soak.bag"))
for topic, rate in rates.items():
    expected = math.floor(rate * final_clock_s + 1e-6)
    count, off_grid = int(mon[live[topic][0]]), int(mon[live[topic][1]])
    check(count == expected and off_grid == 0,
          "subscriber %s: %d messages, expected floor(%g Hz x %.3f s) = %d, %d off the k/rate grid"
          % (topic, count, rate, final_clock_s, expected, off_grid))
    k, bad, first_gap = 0, 0, None
    for _, raw, t in bag.read_messages(topics=[topic], raw=True):
        k += 1
        _, secs, nsecs = struct.unpack_from("<III", raw[1])  # Header: seq, stamp
        if abs(secs + 1e-9 * nsecs - k / rate) > 1e-6:
            bad += 1
            if first_gap is None:
                first_gap = "first gap before the sample stamped %.3f s" % (secs + 1e-9 * nsecs)
    check(k == expected and bad == 0,
          "bag %s: %d messages, expected %d, %d not stamped k/rate%s"
          % (topic, k, expected, bad, "; " + first_gap if first_gap else ""))
    written = rec.get("written[%s]" % topic)
    check(written is not None and int(written) == k,
          "bag %s: %d messages = the %s the recorder counts as written" % (topic, k, written))
bag.close()

# Memory: RSS after the warm-up (first 20 % of the run), linear fit.
data = np.genfromtxt(os.path.join(out, "rss.csv"), delimiter=",", names=True)
data = data[data["node_rss_kib"] > 0]
steady = data[(data["wall_s"] >= 0.2 * duration_s) & (data["wall_s"] <= duration_s)]  # running
for who in ("node", "recorder"):
    rss = steady[who + "_rss_kib"]
    if len(rss) < 3:
        check(who != "node", "%s RSS: only %d samples after the warm-up" % (who, len(rss)))
        continue
    slope_kib_per_s = np.polyfit(steady["wall_s"], rss, 1)[0]
    growth_kib = slope_kib_per_s * (steady["wall_s"][-1] - steady["wall_s"][0])
    text = ("%s RSS: %d samples from %.0f s to %.0f s wall, %.0f -> %.0f KiB (min %.0f, max %.0f), "
            "fitted slope %.1f KiB/h, fitted growth %.1f KiB"
            % (who, len(rss), steady["wall_s"][0], steady["wall_s"][-1], rss[0], rss[-1], rss.min(),
               rss.max(), slope_kib_per_s * 3600, growth_kib))
    if who == "node":
        check(growth_kib < 1024, text + " (limit 1024 KiB)")
    else:
        lines.append("INFO " + text)

open(os.path.join(out, "summary.txt"), "w").write("\n".join(lines) + "\n")
print("\n".join(lines))
sys.exit(1 if failures else 0)
EOF
[ "${KEEP_BAG:-0}" = 1 ] || [ "$RC" != 0 ] || rm -f "$OUT/soak.bag"
exit $RC
