#!/usr/bin/env bash
# Slurm job array: one smallgain agent per array task (one node each), all pulling the jobs of
# `smallgain run --nats` from one NATS server (docs/runtime.md). Not run by CI.
#
#   sbatch --array=0-15 deploy/slurm/agents.sbatch nats://login1:4222 prod
#   smallgain run case.toml --nats nats://login1:4222 --nats-namespace prod --out out
#   scancel -s TERM <jobid>        # agents drain: finish or hand back their jobs, exit 0
#
# Credentials: export SMALLGAIN_NATS_USER / SMALLGAIN_NATS_PASSWORD before sbatch (Slurm
# forwards the environment), not on the command line.
#SBATCH --job-name=smallgain-agent
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --exclusive
#SBATCH --time=12:00:00
#SBATCH --signal=TERM@120
#SBATCH --output=smallgain-agent-%A_%a.log
set -euo pipefail
url=${1:?NATS URL}
ns=${2:-smallgain}
export OPENBLAS_NUM_THREADS=1
# One worker per core Slurm gave this task.
workers=${SLURM_CPUS_ON_NODE:-$(nproc)}
# exec: Slurm's SIGTERM reaches the agent itself.
exec smallgain agent --nats "$url" --namespace "$ns" --workers "$workers"
