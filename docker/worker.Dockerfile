# The worker image: `sprout-worker` (connect, run, env, eval). Stateless: it keeps nothing on disk.
#
#   docker build -f docker/worker.Dockerfile -t sprout-worker .                  (from the repository root)
#   docker build -f docker/worker.Dockerfile --build-arg SPROUT_ISA=x86-64-v2 -t sprout-worker:v2 .
#
# Each stage's apt-get list is the stage's tag in scripts/packages.txt ("#@ docker: build" and
# "#@ docker: worker"); tests/build/docker_packages_test.cpp fails when they drift apart.

FROM debian:12 AS build
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update \
 && apt-get install -y --no-install-recommends \
      build-essential cmake pkg-config git \
      libode-dev libeigen3-dev libzmq3-dev libsodium-dev cppzmq-dev nlohmann-json3-dev libsqlite3-dev libspdlog-dev libcli11-dev \
      libcpp-httplib-dev \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# The context is the repository with its .git (for the build id's `git describe`); what git ignores and the keys
# stay out (docker/worker.Dockerfile.dockerignore).
COPY . .
# -march level of the build (CMake's SPROUT_ISA, default x86-64-v3: AVX2 and FMA, Haswell and later). It enters
# the build id that every result records, and results of different builds are never mixed silently: build every
# worker of one sweep with the same value. "native" means the machine that builds the image, not the one that
# runs it.
ARG SPROUT_ISA=x86-64-v3
# Network scalar (double, the reference, or float); it enters the build id too.
ARG SPROUT_SCALAR=double
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSPROUT_ISA="${SPROUT_ISA}" -DSPROUT_SCALAR="${SPROUT_SCALAR}" \
      -DSPROUT_BUILD_TESTS=OFF -DSPROUT_BUILD_BENCH=OFF \
 && cmake --build build --target sprout-worker --parallel "$(nproc)"

FROM debian:12-slim AS worker
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update \
 && apt-get install -y --no-install-recommends libzmq5 libsodium23 libspdlog1.10 libfmt9 libode8 \
 && rm -rf /var/lib/apt/lists/*
# The same fixed uid and gid as the coordinator image (10001).
RUN groupadd --system --gid 10001 sprout \
 && useradd --system --uid 10001 --gid sprout --home-dir /nonexistent --no-create-home --shell /usr/sbin/nologin sprout \
 && mkdir -p /keys
COPY --from=build /src/build/worker/sprout-worker /usr/local/bin/sprout-worker
LABEL org.opencontainers.image.title="sprout-worker" \
      org.opencontainers.image.description="Sprout worker: ODE envs and the learning agents, one runner process per slot"
USER sprout
WORKDIR /tmp
# No HEALTHCHECK: the worker has no port, and the coordinator already tracks its heartbeats (`sprout status`).
# The container stops when the worker exits; SIGTERM hands every job back within 5 s.
ENTRYPOINT ["sprout-worker"]
# --slots defaults to the host's core count, which a container's CPU limit does not change: give it explicitly.
# CURVE: the coordinator's public key at
# /keys/coordinator.pub and this worker's secret key at /keys/worker.key (docker/README.md).
CMD ["connect", "tcp://coordinator:5555", "--slots", "1", \
     "--curve-server-key", "/keys/coordinator.pub", "--curve-secret", "/keys/worker.key"]
