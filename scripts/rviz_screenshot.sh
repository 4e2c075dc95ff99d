#!/bin/bash
# Takes a picture of rviz showing the bed, headless: starts launch/vibrobed.launch with
# rviz:=true under xvfb-run, waits, grabs the X screen, stops everything.
#
#   bash scripts/rviz_screenshot.sh [OUTPUT.png] [WAIT_S] [extra roslaunch args...]
#
# Defaults: docs/images/rviz.png, 20 s of wall time after the start (the main experiment's
# intruder is inserted at t0 = 0.6 s). Needs a built workspace (VIBROBED_DEVEL, default
# build-ros/devel next to the repository, or an already sourced setup.bash) and the packages
# rviz xvfb xauth x11-apps netpbm (scripts/install_deps.sh --with-rviz).
# No `set -u`: devel/setup.bash reads unset variables.
set -eo pipefail

repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
out="${1:-$repo/docs/images/rviz.png}"
wait_s="${2:-20}"
shift 2 2>/dev/null || shift $#
export PATH=/usr/bin:$PATH  # the ROS python tools need Debian's python3

devel="${VIBROBED_DEVEL:-$repo/../build-ros/devel}"
if [[ -f "$devel/setup.bash" ]]; then
  # shellcheck disable=SC1091
  source "$devel/setup.bash"
fi
command -v roslaunch >/dev/null || { echo "rviz_screenshot: roslaunch not found" >&2; exit 1; }
for tool in xvfb-run xwd xwdtopnm pnmtopng rviz; do
  command -v "$tool" >/dev/null ||
    { echo "rviz_screenshot: $tool missing (scripts/install_deps.sh --with-rviz)" >&2; exit 1; }
done

export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"
port=$((20000 + RANDOM % 20000))
export ROS_MASTER_URI="http://localhost:$port"
display=$((90 + RANDOM % 9))
mkdir -p "$(dirname "$out")"
log="$ROS_HOME/rviz_screenshot.log"

# One shell inside xvfb-run: roslaunch in the background, then the grab, then SIGINT.
xvfb-run -n "$display" -s "-screen 0 1000x700x24" env LIBGL_ALWAYS_SOFTWARE=1 HOME="$ROS_HOME" \
  OUT="$out" WAIT_S="$wait_s" LOG="$log" bash -c '
    roslaunch -p '"$port"' vibrobed vibrobed.launch rviz:=true rviz_args:=--fullscreen "$@" >"$LOG" 2>&1 &
    pid=$!
    sleep "$WAIT_S"
    if ! kill -0 $pid 2>/dev/null; then echo "rviz_screenshot: roslaunch ended early:" >&2; tail -20 "$LOG" >&2; exit 1; fi
    xwd -root -silent | xwdtopnm 2>/dev/null | pnmtopng > "$OUT"
    kill -INT $pid
    for _ in $(seq 1 40); do kill -0 $pid 2>/dev/null || break; sleep 0.5; done
    kill -0 $pid 2>/dev/null && kill -TERM $pid
    wait $pid || true
  ' _ "$@"
echo "rviz_screenshot: wrote $out (log: $log)"
