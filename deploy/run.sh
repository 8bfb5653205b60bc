#!/usr/bin/env bash
# The main job on the embedded default (README): set-up, build, and certify the paper's room
# network (examples/room.toml, embedded in the binary) — classes of identical rooms, per-class
# synthesis and verification, the network bound — writing out/report.json; it also leaves the
# Python package installed in the venv of deploy/setup.sh. Extra arguments go
# to `smallgain run`, e.g. `bash deploy/run.sh examples/kuramoto.toml --out out/kuramoto`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/setup.sh
cargo build --release -q -p smallgain
# The Python package (`import smallgain`): a manylinux wheel, installed into the venv of
# deploy/setup.sh (SMALLGAIN_NO_PYTHON=1 skips it).
if [ -z "${SMALLGAIN_NO_PYTHON:-}" ]; then
  wheel="$(bash deploy/python-wheel.sh)"
  echo "run: installed $(basename "$wheel") into ${SMALLGAIN_VENV:-$HOME/.cache/smallgain-venv} (import smallgain)" >&2
fi
exec target/release/smallgain run "$@"
