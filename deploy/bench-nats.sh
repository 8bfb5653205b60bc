#!/usr/bin/env bash
# NATS JetStream against local iceoryx2 on one machine (BENCHMARKS.md, "Many hosts"): wall time
# and jobs/s of `smallgain run` on N heterogeneous rooms (one class job each, degree 2, SOS form,
# --method fixed, --gain-rounds 0, no diagnosis) with 1 and 2 local workers, and through a
# loopback nats-server with 1 and 2 agents of 1 worker each; REPS repetitions each, the median
# printed, with the per-job overhead against local iceoryx2 ((T_nats - T_local) x workers / N).
# Then the overhead in isolation: one agent, SMALLGAIN_NATS_WINDOW=1 (one job outstanding at a
# time), the coordinator's median of publish -> result minus the worker's time per job, and the
# agent's median of held -> published minus the worker's time. `uptime` before and after.
# Needs nats-server.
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
common=(run "$tmp/rooms.toml" --method fixed --gain-rounds 0 --classes exact --forms sos --no-diagnose --out "$tmp/out")
median() { sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
timed() { local t0 t1; t0=$(date +%s.%N); "$@" >/dev/null 2>&1; t1=$(date +%s.%N); echo "$t1 - $t0" | bc -l; }
line() { # label seconds workers local-seconds
  awk -v l="$1" -v t="$2" -v w="$3" -v loc="${4:-}" -v n="$n" 'BEGIN {
    printf "%s: median %.2f s, %.1f jobs/s", l, t, n / t;
    if (loc != "") printf ", overhead per job vs local %.2f ms", (t - loc) * w / n * 1000;
    printf "\n" }'
}
agents() { # namespace count [env...]: starts COUNT agents, their pids in $pids
  local ns=$1 a=$2; shift 2
  pids=()
  for k in $(seq "$a"); do
    env "$@" "$bin" agent --nats "$url" --namespace "$ns" --workers 1 2>"$tmp/agent-$ns-$k.log" &
    pids+=($!)
  done
  sleep 1
}
echo "load before: $(uptime)"
declare -A loc
for w in 1 2; do
  loc[$w]=$(for r in $(seq "$reps"); do timed "$bin" "${common[@]}" --workers "$w"; done | median)
  line "local iceoryx2, $w worker(s)" "${loc[$w]}" "$w"
done
for a in 1 2; do
  t=$(for r in $(seq "$reps"); do
    # A fresh namespace per repetition: no result of an earlier one is reused.
    ns="bench${a}r${r}"
    agents "$ns" "$a"
    timed "$bin" "${common[@]}" --nats "$url" --nats-namespace "$ns"
    kill -TERM "${pids[@]}"; wait "${pids[@]}" 2>/dev/null || true
  done | median)
  line "nats, $a agent(s) x 1 worker" "$t" "$a" "${loc[$a]}"
done
echo "load: $(uptime)"
agents iso 1
SMALLGAIN_NATS_WINDOW=1 "$bin" "${common[@]}" --nats "$url" --nats-namespace iso 2>&1 >/dev/null \
  | grep 'per-job overhead' | sed 's/^/isolation, coordinator: /'
kill -TERM "${pids[@]}"; wait "${pids[@]}" 2>/dev/null || true
grep -o 'overhead [0-9.]* ms' "$tmp/agent-iso-1.log" | awk '{print $2}' | median \
  | sed 's/^/isolation, agent: median held -> published minus worker (ms): /'
echo "load after: $(uptime)"
