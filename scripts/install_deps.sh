#!/usr/bin/env bash
# Installs, with apt and only if missing, the system packages the tests and examples use:
# Mesa's Vulkan drivers (lavapipe, a GPU on the CPU, for machines without one), the Vulkan
# loader, pkg-config, and the X11 client libraries winit opens a window with.
set -euo pipefail
need=()
for package in mesa-vulkan-drivers libvulkan1 pkg-config libx11-6 libxcursor1 libxrandr2 \
  libxi6 libx11-xcb1 libxkbcommon-x11-0; do
  dpkg -s "$package" >/dev/null 2>&1 || need+=("$package")
done
if [ ${#need[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi
