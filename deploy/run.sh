#!/usr/bin/env bash
# The main job on the embedded default (README): set-up, build, and certify the paper's room
# network (examples/room.toml, embedded in the binary) — classes of identical rooms, per-class
# synthesis and verification, the network bound — writing out/report.json. Extra arguments go
# to `smallgain run`, e.g. `bash deploy/run.sh examples/kuramoto.toml --out out/kuramoto`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
cargo build --release -q -p smallgain
exec target/release/smallgain run "$@"
