#!/usr/bin/env bash
# The whole test suite, from a fresh machine: installs what the tests need (Mesa's lavapipe
# Vulkan driver for GPU tests, pkg-config), then runs unit, integration and doc tests, rustfmt,
# clippy and rustdoc with warnings as errors. The build cache is shared across runs.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/bevy_sph_fire/target}"

need=()
for package in mesa-vulkan-drivers libvulkan1 pkg-config; do
  dpkg -s "$package" >/dev/null 2>&1 || need+=("$package")
done
if [ ${#need[@]} -gt 0 ]; then
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${need[@]}"
fi

cargo test --all-targets
cargo test --doc
cargo fmt --check
cargo clippy --all-targets -- -D warnings
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps
