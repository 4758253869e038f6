#!/usr/bin/env bash
# Installs the Debian packages the full test suite needs (KDL, PyKDL, ROS 1 tools).
# Uses sudo when not root. Skips apt entirely when everything is already installed.
set -euo pipefail

PACKAGES=(
  # C++ shim over orocos KDL (cargo feature `kdl`)
  pkg-config g++ liborocos-kdl-dev libkdl-parser-dev libeigen3-dev
  # the original implementation's kinematics library, for the PyKDL fixture
  python3-pykdl python3-yaml
  # a TrueType font for the PNG plots of `experiment --out`
  fonts-dejavu-core
  # ROS 1 (Debian's packages): roscore, rospy peers, tf2 reference, message modules
  ros-core python3-rospy python3-rostopic python3-roslaunch python3-tf2 python3-tf2-ros
  ros-robot-state-publisher
  # rosbag record/play (fixture bags, tests/bag_rosbag_play.rs) and the bag writer of
  # tests/scripts/make_bad_bags.py
  python3-rosbag
  python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-tf2-msgs
  python3-visualization-msgs python3-nav-msgs python3-diagnostic-msgs
  # trajectory_msgs: the .msg files vendored in msg/ and the Python classes of the
  # md5 check and the trajectory-controller stand-in (tests/ros_position_outputs.rs)
  python3-trajectory-msgs ros-trajectory-msgs
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "install-deps: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "install-deps: installing ${missing[*]}"
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
