# Shared by the scripts that run ROS nodes outside roslaunch (soak.sh, recorder_vs_rosbag.sh,
# node_capacity.sh); sourced, not run.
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
