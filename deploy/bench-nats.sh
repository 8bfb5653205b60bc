#!/usr/bin/env bash
# NATS JetStream against local iceoryx2 on one machine (BENCHMARKS.md, "Many hosts"): wall time
# of `smallgain run` on N heterogeneous rooms (one class each, degree 2, --method fixed,
# --gain-rounds 0) with 1 and 2 local workers, and through a loopback nats-server with 1 and 2
# agents of 1 worker each; REPS repetitions each, the median printed. Needs nats-server.
#
#   bash deploy/bench-nats.sh [N=200] [REPS=3]
set -euo pipefail
cd "$(dirname "$0")/.."
n=${1:-200}
reps=${2:-3}
bin=${SMALLGAIN_BIN:-${CARGO_TARGET_DIR:-target}/release/smallgain}
export OPENBLAS_NUM_THREADS=1
tmp=$(mktemp -d)
trap 'kill $(jobs -p) 2>/dev/null || true; rm -rf "$tmp"' EXIT
sed "s/^count = 100$/count = $n/" examples/room-heterogeneous.toml > "$tmp/rooms.toml"
port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
nats-server -js -a 127.0.0.1 -p "$port" -sd "$tmp/js" >/dev/null 2>&1 &
sleep 1
url="nats://127.0.0.1:$port"
common=(run "$tmp/rooms.toml" --method fixed --gain-rounds 0 --out "$tmp/out")
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
timed() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
echo "load before: $(uptime)"
for w in 1 2; do
  for r in $(seq "$reps"); do timed "$bin" "${common[@]}" --workers "$w"; done | median | sed "s/^/local iceoryx2, $w worker(s): median s /"
done
for a in 1 2; do
  for r in $(seq "$reps"); do
    # A fresh namespace per repetition: no result of an earlier one is reused.
    ns="bench${a}r${r}"
    pids=()
    for k in $(seq "$a"); do
      "$bin" agent --nats "$url" --namespace "$ns" --workers 1 2>"$tmp/agent-$ns-$k.log" &
      pids+=($!)
    done
    sleep 1
    timed "$bin" "${common[@]}" --nats "$url" --nats-namespace "$ns"
    kill -TERM "${pids[@]}"; wait "${pids[@]}" 2>/dev/null || true
  done | median | sed "s/^/nats, $a agent(s) x 1 worker: median s /"
done
echo "load after: $(uptime)"
