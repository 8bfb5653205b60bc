# Container recipe for smallgain (coordinator + workers in one container; they talk through the
# container's /dev/shm). Build from the repository root:
#   docker build -f deploy/Dockerfile -t smallgain .
#   docker run --rm --shm-size=256m --cpuset-cpus=0,1 -v "$PWD/out:/out" smallgain \
#       run /cases/room-heterogeneous.toml --out /out --workers 2
FROM rust:1-bookworm AS build
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      libopenblas-dev libgfortran-12-dev pkg-config >/dev/null
WORKDIR /src
COPY . .
RUN cargo build --release -p smallgain && cp target/release/smallgain /usr/local/bin/

FROM debian:bookworm-slim
RUN apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
      libopenblas0 libgfortran5 >/dev/null && rm -rf /var/lib/apt/lists/*
COPY --from=build /usr/local/bin/smallgain /usr/local/bin/smallgain
COPY examples /cases
ENV OPENBLAS_NUM_THREADS=1
# SIGINT = Ctrl-C for the coordinator (`docker stop` sends it): partial report, clean /dev/shm.
STOPSIGNAL SIGINT
ENTRYPOINT ["smallgain"]
CMD ["run", "--out", "/out"]
