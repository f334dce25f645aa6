# The coordinator image: `sprout` only (serve, submit, status, query, figure, db, keygen). It holds no ODE and no
# Eigen, and no sprout-worker: `sprout run`, `env` and `eval` need the worker image.
#
#   docker build -f docker/coordinator.Dockerfile -t sprout-coordinator .        (from the repository root)
#   docker build -f docker/coordinator.Dockerfile --build-arg SPROUT_ISA=x86-64 -t sprout-coordinator .
#
# Each stage's apt-get list is the stage's tag in scripts/packages.txt ("#@ docker: build" and
# "#@ docker: coordinator"); tests/build/docker_packages_test.cpp fails when they drift apart.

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
# stay out (docker/coordinator.Dockerfile.dockerignore).
COPY . .
# -march level of the build (CMake's SPROUT_ISA). It enters the build id; the coordinator's own code is not
# numeric, so x86-64 is enough for it, but the default follows the project's (x86-64-v3).
ARG SPROUT_ISA=x86-64-v3
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DSPROUT_ISA="${SPROUT_ISA}" \
      -DSPROUT_BUILD_TESTS=OFF -DSPROUT_BUILD_BENCH=OFF \
 && cmake --build build --target sprout --parallel "$(nproc)"

FROM debian:12-slim AS coordinator
ARG DEBIAN_FRONTEND=noninteractive
RUN apt-get update \
 && apt-get install -y --no-install-recommends libzmq5 libsodium23 libspdlog1.10 libfmt9 libsqlite3-0 libcpp-httplib0.11 libjs-dygraphs \
 && rm -rf /var/lib/apt/lists/*
# A fixed uid and gid (10001) so that volumes, key files and Kubernetes' fsGroup can name them.
RUN groupadd --system --gid 10001 sprout \
 && useradd --system --uid 10001 --gid sprout --home-dir /data --no-create-home --shell /usr/sbin/nologin sprout \
 && mkdir -p /data /keys \
 && chown sprout:sprout /data
COPY --from=build /src/build/coordinator/sprout /usr/local/bin/sprout
LABEL org.opencontainers.image.title="sprout-coordinator" \
      org.opencontainers.image.description="Sprout coordinator: sweeps, the SQLite store and the ZeroMQ broker"
USER sprout
WORKDIR /data
# The database and its -wal and -shm files: one directory on the container's local disk (WAL needs it; no NFS).
VOLUME ["/data"]
EXPOSE 5555
# Cheap: the coordinator accepts TCP connections on its port (bash's /dev/tcp; nothing extra installed). A bare
# connection that sends no ZMTP greeting is dropped by libzmq before any CURVE or ZAP step.
HEALTHCHECK --interval=30s --timeout=5s --start-period=20s --retries=3 \
  CMD ["bash", "-c", "exec 3<>/dev/tcp/127.0.0.1/5555"]
ENTRYPOINT ["sprout"]
# CURVE by default: mount the
# coordinator's secret key at /keys/coordinator.key and the workers' *.pub files in /keys/authorized (docker/README.md).
CMD ["serve", "--db", "/data/sprout.db", "--bind", "tcp://0.0.0.0:5555", \
     "--curve-secret", "/keys/coordinator.key", "--authorized-keys", "/keys/authorized"]
