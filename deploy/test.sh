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
