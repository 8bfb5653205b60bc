#!/usr/bin/env bash
# The main job on the embedded default (README): set-up, build, and synthesise + verify the
# control sub-barrier certificate of the paper's room network (examples/room.toml, embedded
# in the binary). Extra arguments go to `smallgain csbc`, e.g. `bash deploy/run.sh --json`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
cargo build --release -q -p smallgain
exec target/release/smallgain csbc "$@"
