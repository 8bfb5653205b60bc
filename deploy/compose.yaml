# A NATS server and two agents on one machine, for trying the many-hosts path in containers
# (not run by CI). Build the image first: `docker build -t smallgain -f deploy/Dockerfile .`
# Then `docker compose -f deploy/compose.yaml up -d` and, from the host,
#   smallgain run examples/room-heterogeneous.toml --nats nats://127.0.0.1:4222 --out out
# On real hosts run one agent per host instead (deploy/systemd/smallgain-agent.service).
services:
  nats:
    image: nats:2.9
    command: ["-js", "-sd", "/data"]
    ports: ["4222:4222"]
    volumes: ["nats-data:/data"]
  agent:
    image: smallgain
    depends_on: [nats]
    command: ["smallgain", "agent", "--nats", "nats://nats:4222", "--workers", "2"]
    environment:
      OPENBLAS_NUM_THREADS: "1"
    # iceoryx2 shared memory between the agent and its workers lives in /dev/shm.
    shm_size: "256m"
    stop_signal: SIGTERM
    stop_grace_period: 2m
    deploy:
      replicas: 2
volumes:
  nats-data: {}
