#!/usr/bin/env bash
# Runs several cases at once on one host, each coordinator (and so its workers) confined to its
# own cores with taskset — the script form of the systemd template in deploy/systemd.
#
#   bash deploy/fleet.sh OUTDIR CORES:CASE [CORES:CASE ...]
#   bash deploy/fleet.sh out "0:examples/room-heterogeneous.toml" "1:examples/kuramoto.toml"
#
# CORES is a taskset list (e.g. 0-3 or 0,2); the run uses one worker per listed core. Extra
# `smallgain run` flags can be given in SMALLGAIN_RUN_FLAGS (e.g. "--method fixed").
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:?usage: fleet.sh OUTDIR CORES:CASE ...}; shift
bin=${SMALLGAIN_BIN:-target/release/smallgain}
[ -x "$bin" ] || { bash deploy/setup.sh; cargo build --release -q -p smallgain; }
pids=()
for spec in "$@"; do
  cores=${spec%%:*}; case=${spec#*:}
  name=$(basename "$case" .toml)
  n=$(taskset -c "$cores" nproc)
  mkdir -p "$out/$name"
  # shellcheck disable=SC2086
  OPENBLAS_NUM_THREADS=1 taskset -c "$cores" "$bin" run "$case" --out "$out/$name" \
    --workers "$n" ${SMALLGAIN_RUN_FLAGS:-} >"$out/$name/stdout.txt" 2>"$out/$name/stderr.txt" &
  pids+=($!)
  echo "fleet: $case on cores $cores ($n worker(s)), pid $!, output $out/$name" >&2
done
status=0
for p in "${pids[@]}"; do wait "$p" || status=$?; done
exit "$status"
