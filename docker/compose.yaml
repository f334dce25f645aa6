# Sprout on one Docker host: one coordinator (its database on a named volume, port 5555) and N workers.
# Paths are relative to this file (docker/); the build context is the repository root. docker/README.md has the
# whole walk-through:
#
#   docker compose -f docker/compose.yaml build
#   docker compose -f docker/compose.yaml run --rm keygen                      # once: CURVE keys in docker/keys/
#   docker compose -f docker/compose.yaml up -d
#   docker compose -f docker/compose.yaml up -d --scale worker=8               # more (or fewer) workers
#   docker compose -f docker/compose.yaml exec coordinator \
#     sprout submit /sweeps/smoke.json --curve-server-key /keys/coordinator.pub --curve-secret /keys/client.key
#
# CURVE: the options --curve-secret and --authorized-keys of `sprout serve`, --curve-server-key and --curve-secret
# of `sprout-worker connect` (and of the client commands submit, status, ...), and `sprout keygen --out PREFIX`
# (PREFIX.key secret, PREFIX.pub public, Z85 text) are described in the README (CURVE). Keys are bind-mounted
# read-only, one file at a time, so that each container sees only the keys it needs: the coordinator its secret
# key, the authorised public keys and a client key pair for `sprout submit/status/...` run inside it; a worker
# the coordinator's public key and its own secret key. All workers here share one key pair (docker/keys/worker.*);
# give each machine its own when workers run elsewhere (docker/README.md).
# The key files are in docker/keys/, or in the folder that SPROUT_KEYS names (an absolute path, or one relative to
# docker/): docker/container-test keeps its keys in a temporary folder that way.
#
# Linted with dclint (npm), minus no-build-and-image: "image" next to "build" names the built image, which the
# keygen service and docker/k8s/ reuse.

x-build-args: &build-args
  # -march level (CMake's SPROUT_ISA): every worker of a sweep must share it, it enters the build id.
  SPROUT_ISA: ${SPROUT_ISA:-x86-64-v3}

name: sprout

services:
  coordinator:
    image: sprout-coordinator:${SPROUT_TAG:-latest}
    build:
      context: ..
      dockerfile: docker/coordinator.Dockerfile
      args: *build-args
    volumes:
      - sprout-db:/data
      - type: bind
        source: ${SPROUT_KEYS:-./keys}/coordinator.key
        target: /keys/coordinator.key
        read_only: true
      - type: bind
        source: ${SPROUT_KEYS:-./keys}/authorized
        target: /keys/authorized
        read_only: true
      # For the client commands run in this container (submit, status, cancel, retry, drain).
      - type: bind
        source: ${SPROUT_KEYS:-./keys}/coordinator.pub
        target: /keys/coordinator.pub
        read_only: true
      - type: bind
        source: ${SPROUT_KEYS:-./keys}/client.key
        target: /keys/client.key
        read_only: true
      # Sweep files for `sprout submit /sweeps/...` inside the container.
      - type: bind
        source: ../sweeps
        target: /sweeps
        read_only: true
    ports:
      # On every interface, for workers on other machines: CURVE encrypts and the ZAP allow-list admits only the
      # keys in docker/keys/authorized/. "127.0.0.1:5555:5555" keeps it on this host.
      - '0.0.0.0:5555:5555'
    command:
      - serve
      - --db
      - /data/sprout.db
      - --bind
      - tcp://0.0.0.0:5555
      - --curve-secret
      - /keys/coordinator.key
      - --authorized-keys
      - /keys/authorized
    restart: unless-stopped
    init: true
    # SIGTERM: the coordinator stops cleanly; workers keep their jobs through its restart (lease grace).
    stop_grace_period: 30s

  # `docker compose -f docker/compose.yaml run --rm keygen` (after `build`): creates the key pairs missing in
  # docker/keys/ (coordinator, worker, client; it never replaces one), copies the worker and client public keys
  # into authorized/, and gives the secret keys to the images' user (uid 10001, mode 0600).
  keygen:
    image: sprout-coordinator:${SPROUT_TAG:-latest}
    volumes:
      - type: bind
        source: ${SPROUT_KEYS:-./keys}
        target: /keys
    command:
      - >-
        set -e;
        mkdir -p authorized;
        test -e coordinator.key || sprout keygen --out coordinator;
        test -e worker.key || sprout keygen --out worker;
        test -e client.key || sprout keygen --out client;
        cp worker.pub client.pub authorized/;
        chown 10001:10001 coordinator.key worker.key client.key;
        chmod 0600 coordinator.key worker.key client.key;
        chmod 0644 coordinator.pub worker.pub client.pub authorized/worker.pub authorized/client.pub;
        ls -l . authorized
    entrypoint: ["/bin/sh", "-c"]
    working_dir: /keys
    user: "0:0"
    profiles: ["keygen"]

  worker:
    image: sprout-worker:${SPROUT_TAG:-latest}
    build:
      context: ..
      dockerfile: docker/worker.Dockerfile
      args:
        <<: *build-args
        SPROUT_SCALAR: ${SPROUT_SCALAR:-double}
    depends_on:
      - coordinator
    volumes:
      - type: bind
        source: ${SPROUT_KEYS:-./keys}/coordinator.pub
        target: /keys/coordinator.pub
        read_only: true
      - type: bind
        source: ${SPROUT_KEYS:-./keys}/worker.key
        target: /keys/worker.key
        read_only: true
    command:
      - connect
      - tcp://coordinator:5555
      - --slots
      - "${SPROUT_SLOTS:-1}"
      - --curve-server-key
      - /keys/coordinator.pub
      - --curve-secret
      - /keys/worker.key
    # Not "always": a worker told `sprout drain WORKER` exits 0 and stays stopped.
    restart: on-failure
    deploy:
      # N workers; `up --scale worker=N` overrides it.
      replicas: 2
      resources:
        # Per slot: a job needs about 1 core, Half-Cheetah DDPG up to ~350 MB with a full replay buffer, Humanoid
        # up to ~830 MB. These figures fit one Humanoid slot; multiply them by SPROUT_SLOTS.
        limits:
          cpus: "1"
          memory: 1g
        reservations:
          memory: 512m
    init: true
    # SIGTERM hands every job back within 5 s (a second signal stops at once); the jobs are leased again.
    stop_grace_period: 30s

volumes:
  sprout-db:
