#!/usr/bin/env bash
# Regenerates BENCHMARKS.md: builds the release binary, sets up the Python peer's venv (numpy,
# scipy, clarabel; kept in ~/.cache) when the peer folder is there, and runs deploy/bench.py.
# Arguments go to bench.py (--runs N, --only a,b, --out FILE, --no-peer).
set -euo pipefail
cd "$(dirname "$0")/.."
export OPENBLAS_NUM_THREADS=1
cargo build --release -q -p smallgain
peer="${SMALLGAIN_PEER:-$PWD/../shared/peers/python-clarabel}"
venv="${SMALLGAIN_PEER_VENV:-$HOME/.cache/smallgain-peer-venv}"
if [ -d "$peer" ] && [ ! -x "$venv/bin/python" ]; then
  python3 -m venv "$venv" && "$venv/bin/pip" install -q --disable-pip-version-check numpy scipy clarabel \
    || echo "bench: the peer's venv could not be made; its rows are left out" >&2
fi
exec python3 deploy/bench.py "$@"
