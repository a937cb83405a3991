#!/usr/bin/env bash
# The whole test suite (README's test command). Installs Mesa's software Vulkan driver
# (lavapipe) when no Vulkan driver is present, Xvfb, ImageMagick and python3 when missing and
# the Python packages mcap, mcap-ros2-support and rosbags, then runs every test with cargo-nextest.
set -euo pipefail
cd "$(dirname "$0")/.."

have_vulkan() {
  ls /usr/share/vulkan/icd.d/*.json /etc/vulkan/icd.d/*.json >/dev/null 2>&1 &&
    ldconfig -p 2>/dev/null | grep -q 'libvulkan\.so\.1'
}

if ! have_vulkan; then
  echo "test: no Vulkan driver found; installing Mesa lavapipe (mesa-vulkan-drivers, libvulkan1)"
  if [ "$(id -u)" = 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers libvulkan1 >/dev/null
  else
    sudo -n apt-get update -qq && sudo -n apt-get install -y -qq --no-install-recommends mesa-vulkan-drivers libvulkan1 >/dev/null ||
      { echo "test: cannot install lavapipe without root; GPU tests will fail" >&2; }
  fi
fi

# The display window's test needs an X server and screenshots (Xvfb, ImageMagick's import,
# xwininfo); the camera senders' tests need python3.
need=()
command -v Xvfb >/dev/null 2>&1 || need+=(xvfb)
command -v import >/dev/null 2>&1 || need+=(imagemagick)
command -v xwininfo >/dev/null 2>&1 || need+=(x11-utils)
command -v python3 >/dev/null 2>&1 || need+=(python3)
if [ ${#need[@]} -gt 0 ]; then
  echo "test: installing ${need[*]}"
  if [ "$(id -u)" = 0 ]; then
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
  else
    sudo -n apt-get update -qq && sudo -n apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null ||
      { echo "test: cannot install ${need[*]} without root; the window and sender tests will fail" >&2; }
  fi
fi

# The ROS tests' independent writers and readers: the Python packages mcap,
# mcap-ros2-support and rosbags.
if command -v python3 >/dev/null 2>&1 && ! python3 -c "import mcap_ros2.writer, mcap_ros2.reader, rosbags.rosbag1" 2>/dev/null; then
  echo "test: installing the Python packages mcap, mcap-ros2-support and rosbags"
  python3 -m pip install --quiet --disable-pip-version-check mcap mcap-ros2-support rosbags 2>/dev/null ||
    python3 -m pip install --quiet --disable-pip-version-check --break-system-packages mcap mcap-ros2-support rosbags ||
    { echo "test: cannot install the ROS Python packages; the ROS tests will fail" >&2; }
fi

if cargo nextest --version >/dev/null 2>&1; then
  cargo nextest run --workspace --all-targets --no-fail-fast "$@"
else
  cargo test --workspace --all-targets --no-fail-fast "$@"
fi
