#!/usr/bin/env bash
# The test command (README, .ci/run): set-up, format check, lints, then every test of the
# workspace in release mode (SDP tests are slow unoptimised).
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
export OPENBLAS_NUM_THREADS=1
cargo fmt --all -- --check
cargo clippy --release --workspace --all-targets -q -- -D warnings
cargo test --release --workspace
# The Python front: build the abi3 wheel with maturin in the same target dir (the workspace's
# crates are not rebuilt), install it into the venv of deploy/setup.sh and run its pytest tests
# (they compare against the binary built above).
venv="${SMALLGAIN_VENV:-$HOME/.cache/smallgain-venv}"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$PWD/target}"
export SMALLGAIN_BIN="$CARGO_TARGET_DIR/release/smallgain"
wheels="$CARGO_TARGET_DIR/wheels"
rm -rf "$wheels"
"$venv/bin/maturin" build --release -q -m python/Cargo.toml -i "$venv/bin/python" -o "$wheels"
"$venv/bin/pip" install -q --disable-pip-version-check --force-reinstall --no-deps "$wheels"/smallgain-*.whl
SMALLGAIN_WHEEL="$(ls "$wheels"/smallgain-*.whl)" "$venv/bin/python" -m pytest -q python/tests
