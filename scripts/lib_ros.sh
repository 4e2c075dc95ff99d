# Shared by the scripts that run ROS nodes outside roslaunch (soak.sh, recorder_vs_rosbag.sh,
# node_capacity.sh); sourced, not run. They keep their child pids in the array PIDS.
#   start_private_master OUT_DIR WHO
# Starts a rosmaster on a random free-looking port with ROS_HOME under OUT_DIR (logs stay with
# the results), sets /use_sim_time (the node publishes /clock), appends its pid to PIDS and
# exports ROS_MASTER_URI. Exits 2 naming WHO when the master does not come up.
start_private_master() {
  local out=$1 who=$2
  export ROS_HOME=$out/ros_home
  mkdir -p "$ROS_HOME"
  local port=$((20000 + RANDOM % 20000))
  export ROS_MASTER_URI=http://localhost:$port
  rosmaster --core -p "$port" > "$out/master.log" 2>&1 &
  PIDS+=($!)
  for _ in $(seq 50); do rosparam set /use_sim_time true 2> /dev/null && break; sleep 0.2; done
  rosparam get /use_sim_time > /dev/null || { echo "$who: the master did not start" >&2; exit 2; }
}

#   machine_info ROOT COMMAND...
# Prints what a measurement needs to name its machine: the command, the commit (and whether
# the tree had uncommitted changes), the start time, uname, cores, CPU and the load average.
machine_info() {
  local root=$1
  shift
  echo "command: $*"
  echo "commit: $(git -C "$root" rev-parse HEAD 2>/dev/null || echo unknown)$(git -C "$root" diff --quiet HEAD 2>/dev/null || echo ' (with uncommitted changes)')"
  echo "start: $(date -u '+%Y-%m-%d %H:%M:%S UTC')"
  echo "uname -a: $(uname -a)"
  echo "nproc: $(nproc)"
  echo "cpu: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | sed 's/^ *//')"
  echo "loadavg at the start: $(cut -d' ' -f1-3 /proc/loadavg)"
}

#   stop_pids_term
# Stops every pid in PIDS with SIGTERM (a background rosmaster of a script ignores SIGINT),
# resuming stopped ones first, and waits for them. For `trap stop_pids_term EXIT`.
stop_pids_term() {
  for pid in "${PIDS[@]}"; do kill -CONT "$pid" 2> /dev/null || true; kill -TERM "$pid" 2> /dev/null || true; done
  wait 2> /dev/null || true
}
