#!/usr/bin/env bash
# The whole test suite, from a fresh machine: installs what the tests need (Mesa's lavapipe
# Vulkan driver for the GPU and render tests, pkg-config), then runs unit, integration and doc
# tests, the candle room's scripted mode, rustfmt, clippy and rustdoc with warnings as errors.
# GPU tests fail without a usable adapter unless BEVY_SPH_FIRE_SKIP_GPU_TESTS=1 is set (then
# each prints a SKIPPED line). The build cache is shared across runs.
set -euo pipefail
cd "$(dirname "$0")/.."
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/bevy_sph_fire/target}"
# One build from scratch, not an edit loop: incremental caches would only cost time to write.
export CARGO_INCREMENTAL="${CARGO_INCREMENTAL:-0}"
# Mesa's window-system probes complain on every start without one.
if [ -z "${XDG_RUNTIME_DIR:-}" ]; then
  export XDG_RUNTIME_DIR="$(mktemp -d)"
fi

./scripts/install_deps.sh

# The library's unit tests and the integration binary. The examples are not linked here (each
# link of a Bevy binary costs about 15 s on two cores): clippy's `--all-targets` checks every
# one of them below, and the candle room is built to run.
#
# In two runs: the tests that need no GPU first, two at a time, then those that do (every one
# has `gpu` in its name, or is a render test) one at a time. Beside another test, lavapipe's
# worker threads slowed GPU tests tenfold: one took 33 s alone and 345 s beside a CPU test.
cargo test --lib --tests -- --skip gpu --skip render::
cargo test --lib --tests -- --test-threads 1 gpu render::
cargo test --doc
# The candle room's scripted mode renders a few frames off screen, opening the window, blowing
# a gust through it, striking a match and holding the paper over the flame on the way, and
# must exit 0.
cargo run --example candle_room -- --headless --frames 8 --open-at 2 --gust-at 3 \
  --match-at 5 --paper-at 6 --out "$CARGO_TARGET_DIR/candle_room_frames"
cargo fmt --check
# With the examples' `window` feature, so that the code a window runs is checked too (the
# tests' build above leaves the windowing stack out).
cargo clippy --all-targets --features window -- -D warnings
# With the examples and the same feature, rustdoc resolves the dependencies' features as
# clippy did, so it reuses the check build clippy just made instead of checking Bevy again.
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --lib --examples --features window
