#!/usr/bin/env bash
# Installs, with apt and only if missing, the system packages the tests and examples use:
# Mesa's Vulkan drivers (lavapipe, a GPU on the CPU, for machines without one), the Vulkan
# loader, pkg-config, and the X11 client libraries winit opens a window with.
#
# On Debian 12 lavapipe comes from bookworm-backports (Mesa 25): bookworm's own Mesa 22.3 runs
# the fire's compute shaders about four times slower (docs/performance.md), so the GPU
# figures measured on it say more about its code generation than about the shaders.
set -euo pipefail
sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"
export DEBIAN_FRONTEND=noninteractive
need=()
for package in mesa-vulkan-drivers libvulkan1 pkg-config libx11-6 libxcursor1 libxrandr2 \
  libxi6 libx11-xcb1 libxkbcommon-x11-0; do
  dpkg -s "$package" >/dev/null 2>&1 || need+=("$package")
done
if [ ${#need[@]} -gt 0 ]; then
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

codename="$(. /etc/os-release && echo "${VERSION_CODENAME:-}")"
mesa="$(dpkg-query -W -f='${Version}' mesa-vulkan-drivers)"
if [ "$codename" = bookworm ] && dpkg --compare-versions "$mesa" lt 25; then
  # Backports from the mirror this machine already takes bookworm from, so a local or
  # corporate mirror keeps working; deb.debian.org only where apt names none.
  mirror="$(apt-get indextargets --format '$(REPO_URI)' "Release: bookworm" \
    "Identifier: Packages" 2>/dev/null | head -n 1)"
  mirror="${mirror:-http://deb.debian.org/debian/}"
  echo "deb ${mirror} bookworm-backports main" |
    $sudo tee /etc/apt/sources.list.d/bookworm-backports.list >/dev/null
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends -t bookworm-backports mesa-vulkan-drivers
fi
