#!/usr/bin/env bash
# The public benchmark suite (issue #28 item 7): builds the release binary and runs deploy/suite.py,
# which runs, verifies and simulates every case in examples/benchmarks/ one at a time and writes
# the table into BENCHMARKS.md and the raw results into target/suite/results.json.
# Arguments go to suite.py (--only NAME[,NAME...], --max-runs N, --sim-seconds S, --no-write).
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS=1
cargo build --release -q --workspace
exec python3 deploy/suite.py "$@"
