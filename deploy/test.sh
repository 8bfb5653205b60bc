#!/usr/bin/env bash
# The test command (README, .ci/run): set-up, format check, lints, then every test of the
# workspace in release mode (SDP tests are slow unoptimised), then the Python front's tests.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh build
# What only the tests need (apt packages, the Python venv) installs while cargo compiles.
tools_log="$(mktemp)"
bash deploy/setup.sh tools >"$tools_log" 2>&1 &
tools_pid=$!
export OPENBLAS_NUM_THREADS=1
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
cargo fmt --all -- --check
# Clippy lints the workspace's crates while they are compiled for the tests (clippy-driver as
# the workspace wrapper, as `cargo clippy` does for `cargo check`), so the dependencies are
# compiled once, not once for checking and once for testing. `--all-targets` covers the
# benches and examples; every later cargo call keeps the same wrapper, so nothing is rebuilt.
RUSTC_WORKSPACE_WRAPPER="$(rustup which clippy-driver 2>/dev/null || command -v clippy-driver)"
export RUSTC_WORKSPACE_WRAPPER
export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
cargo test --release --workspace --all-targets --no-run -q
if ! wait "$tools_pid"; then cat "$tools_log" >&2; exit 1; fi
cat "$tools_log" >&2
cargo test --release --workspace
# The Python front: the manylinux wheel (deploy/python-wheel.sh: maturin in the same target
# dir with the same wrapper, flags and features, so the workspace's crates are reused — a
# second compilation of one fails here — then auditwheel repair), installed into the venv of
# deploy/setup.sh; its pytest tests compare against the binary built above, and one installs
# the wheel into a fresh venv and runs the room case there.
venv="${SMALLGAIN_VENV:-$HOME/.cache/smallgain-venv}"
export SMALLGAIN_BIN="$CARGO_TARGET_DIR/release/smallgain"
wheel="$(SMALLGAIN_VENV="$venv" SMALLGAIN_WHEEL_REUSE=check bash deploy/python-wheel.sh)"
SMALLGAIN_WHEEL="$wheel" "$venv/bin/python" -m pytest -q python/tests
