#!/bin/bash
# Installs exactly the Debian 12 packages vibrobed needs (idempotent).
# Usage (as root): bash scripts/install_deps.sh [--with-rviz]
set -eo pipefail

PKGS=(
  build-essential cmake catkin rosbash ros-core
  libroscpp-dev ros-message-generation ros-message-runtime
  libstd-msgs-dev libstd-srvs-dev libgeometry-msgs-dev libvisualization-msgs-dev
  libros-rosgraph-msgs-dev python3-rosgraph-msgs
  ros-std-msgs ros-geometry-msgs
  python3-geometry-msgs python3-visualization-msgs python3-std-srvs
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  librosbag-dev python3-rosbag librostest-dev python3-rostest
  libactionlib-dev libactionlib-msgs-dev ros-actionlib-msgs python3-actionlib
  python3-actionlib-msgs python3-actionlib-tools libtf2-ros-dev python3-tf2-ros
  libtf2-geometry-msgs-dev
  libeigen3-dev libyaml-cpp-dev libcli11-dev libfmt-dev libtbb-dev libssl-dev
  libhdf5-dev python3-h5py libopenmpi-dev openmpi-bin
  libgtest-dev libbenchmark-dev librapidcheck-dev
  python3-matplotlib python3-numpy
  clang-format
  catkin-tools catkin-lint
)
if [[ "$1" == "--with-rviz" || "${VIBROBED_RVIZ:-0}" == "1" ]]; then
  PKGS+=(rviz xvfb xauth x11-apps netpbm)
fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install_deps: all ${#PKGS[@]} packages already installed"
  exit 0
fi
SUDO=""
[[ $(id -u) -ne 0 ]] && SUDO="sudo"
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
