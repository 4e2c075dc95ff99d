#!/bin/bash
# The main job: installs what is needed, builds, and starts the node on the paper's main
# scene through roslaunch (which starts its own master). Headless by default.
# Usage: bash scripts/run_main.sh [rviz:=true] [duration:=SECONDS] [record:=true bag:=FILE] [seed:=N] ...
# Any roslaunch argument of launch/vibrobed.launch can be given. Ctrl-C stops everything.
set -eo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
for a in "$@"; do [[ "$a" == rviz:=true ]] && export VIBROBED_RVIZ=1; done
bash scripts/install_deps.sh
bash scripts/build.sh
export PATH=/usr/bin:/bin:$PATH
export ROS_HOME=${ROS_HOME:-$ROOT/build-release/ros_home}
mkdir -p "$ROS_HOME"
# shellcheck disable=SC1091
source build-release/devel/setup.bash
exec roslaunch vibrobed vibrobed.launch "$@"
