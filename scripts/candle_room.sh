#!/usr/bin/env bash
# Runs the candle-in-a-room example from a fresh machine: installs the system packages, then
# opens a window, or, with no display, renders off screen and writes PNG frames to ./frames.
# Arguments are passed to the example (see examples/candle_room.rs).
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/bevy_sph_fire/target}"
# Mesa's window-system probes complain on every start without one.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
fi
./scripts/install_deps.sh
if [ -z "${DISPLAY:-}" ] && [ -z "${WAYLAND_DISPLAY:-}" ] && [ $# -eq 0 ]; then
  echo "no display: rendering 150 frames off screen into ./frames (window opens at frame 60)"
  set -- --headless --frames 150 --open-at 60 --out frames
fi
# With a window to draw in: the tests' build has none (see Cargo.toml's `window` feature).
cargo run --features window --example candle_room -- "$@"
