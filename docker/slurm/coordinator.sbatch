#!/bin/bash
# The Sprout coordinator as one long Slurm job: `sprout serve` on the node's local disk, its endpoint published on
# the shared filesystem for worker.sbatch, and consistent snapshots of the database copied to the shared
# filesystem at intervals and once more on exit.
#
#   export SPROUT_SHARED=/shared/project/sprout SPROUT_KEYS=$HOME/.sprout/keys   # CURVE keys (below)
#   sbatch docker/slurm/coordinator.sbatch
#   sbatch --array=0-15 --dependency=after:$COORD_JOB docker/slurm/worker.sbatch
#   sprout submit -c "$(head -n 1 $SPROUT_SHARED/coordinator.endpoint)" sweeps/X.json \
#     --curve-server-key $SPROUT_KEYS/coordinator.pub --curve-secret $SPROUT_KEYS/client.key
#
# Environment (sbatch passes the submitting shell's environment on by default):
#   SPROUT_SHARED       required: a directory on the shared filesystem (created when missing). Written there:
#                       coordinator.endpoint (first line: the endpoint; removed on exit) and the snapshots
#   SPROUT_SNAPSHOT     the snapshot file (default $SPROUT_SHARED/sprout.db)
#   SPROUT_SNAPSHOT_S   seconds between snapshots (default 600)
#   SPROUT_DB_DIR       the local directory of the live database (default $TMPDIR, else /tmp); the database is
#                       SPROUT_DB_DIR/sprout-$USER/sprout.db. Never a network filesystem: SQLite's WAL needs a
#                       local disk. A snapshot newer than the local database is copied in before serving, so a
#                       coordinator restarted on another node (or after a wiped $TMPDIR) resumes from it.
#   SPROUT_PORT         TCP port (default 5555)
#   SPROUT_BIND_HOST    address to bind (default *, every interface); 127.0.0.1 for a single-node test
#   SPROUT_ADVERTISE_HOST  the host name workers use (default: this node's host name; 127.0.0.1 for a loopback bind)
#   SPROUT_KEYS         CURVE encryption and authentication: a directory (readable by you only) holding
#                       coordinator.key (`sprout keygen --out coordinator`), coordinator.pub, authorized/ (the
#                       *.pub of the workers and clients let in) and client.key (a client whose .pub is in
#                       authorized/, used here to see that the coordinator answers): the layout of docker/keys/
#                       (docker/README.md). worker.sbatch takes the same SPROUT_KEYS (coordinator.pub, worker.key)
#   SPROUT_INSECURE=1   without SPROUT_KEYS, required for a non-loopback bind: the traffic is not encrypted. Use it
#                       on a trusted cluster network only.
#   SPROUT_SERVE_ARGS   extra arguments for `sprout serve` (e.g. "--lease-s 600 --max-attempts 3")
#   SPROUT_BIN_DIR      the directory holding sprout (default: found on PATH); SPROUT_BIN names the executable
#
# Stopping: scancel, preemption, or the time limit (--signal below: SIGTERM to this script 300 s before it)
# stop `sprout serve`, then a final snapshot is written. The final snapshot must finish within Slurm's KillWait
# (30 s by default) after a scancel; the time-limit path leaves 300 s.
#
#SBATCH --job-name=sprout-coordinator
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=7-00:00:00
#SBATCH --signal=B:TERM@300
#SBATCH --output=sprout-coordinator-%j.out

set -uo pipefail

die() {
  echo "coordinator.sbatch: $*" >&2
  exit 2
}
log() { echo "coordinator.sbatch: $(date '+%F %T') $*"; }

[[ -n ${SPROUT_SHARED:-} ]] || die "set SPROUT_SHARED to a directory on the shared filesystem"
mkdir -p "$SPROUT_SHARED" || die "cannot create $SPROUT_SHARED"
snapshot=${SPROUT_SNAPSHOT:-$SPROUT_SHARED/sprout.db}
interval=${SPROUT_SNAPSHOT_S:-600}
[[ $interval =~ ^[0-9]+$ && $interval -ge 1 ]] || die "SPROUT_SNAPSHOT_S must be a whole number of seconds >= 1"
endpoint_file=$SPROUT_SHARED/coordinator.endpoint

sprout=${SPROUT_BIN:-}
if [[ -z $sprout ]]; then
  if [[ -n ${SPROUT_BIN_DIR:-} ]]; then sprout=$SPROUT_BIN_DIR/sprout; else sprout=$(command -v sprout || true); fi
fi
[[ -n $sprout && -x $sprout ]] || die "sprout not found (set SPROUT_BIN_DIR or SPROUT_BIN, or put it on PATH)"

db_dir=${SPROUT_DB_DIR:-${TMPDIR:-/tmp}}/sprout-${USER:-$(id -un)}
mkdir -p "$db_dir" || die "cannot create $db_dir"
db=$db_dir/sprout.db

port=${SPROUT_PORT:-5555}
bind_host=${SPROUT_BIND_HOST:-*}
serve_args=(serve --db "$db" --bind "tcp://$bind_host:$port")
probe_args=() # what `sprout status` needs to reach this coordinator
keys=${SPROUT_KEYS:-}
if [[ -n $keys ]]; then
  for f in coordinator.key coordinator.pub client.key authorized; do
    [[ -e $keys/$f ]] || die "SPROUT_KEYS=$keys has no $f (expected the layout of docker/keys/: coordinator.key, coordinator.pub, client.key, authorized/)"
  done
  serve_args+=(--curve-secret "$keys/coordinator.key" --authorized-keys "$keys/authorized")
  probe_args=(--curve-server-key "$keys/coordinator.pub" --curve-secret "$keys/client.key")
fi
case $bind_host in
  127.* | localhost) advertise=${SPROUT_ADVERTISE_HOST:-127.0.0.1} ;;
  *)
    if [[ -z $keys ]]; then
      [[ ${SPROUT_INSECURE:-0} == 1 ]] ||
        die "binding tcp://$bind_host:$port is not loopback: set SPROUT_KEYS for CURVE, or SPROUT_INSECURE=1 to serve unencrypted (trusted network only), or SPROUT_BIND_HOST=127.0.0.1"
      serve_args+=(--insecure)
    fi
    advertise=${SPROUT_ADVERTISE_HOST:-$(hostname)}
    ;;
esac
endpoint=tcp://$advertise:$port
# shellcheck disable=SC2206
[[ -n ${SPROUT_SERVE_ARGS:-} ]] && serve_args+=($SPROUT_SERVE_ARGS)

# Newest wins: the local database after a crash on this node, the snapshot after a move to another node. The
# final snapshot of a clean stop is newer than, and equal to, the local file, so copying it in changes nothing.
newest_mtime() { stat -c %Y "$@" 2>/dev/null | sort -n | tail -n 1; }
if [[ -f $snapshot ]]; then
  local_mtime=$(newest_mtime "$db" "$db-wal")
  if [[ -z $local_mtime || $(stat -c %Y "$snapshot") -gt $local_mtime ]]; then
    log "restoring $db from the snapshot $snapshot"
    rm -f "$db" "$db-wal" "$db-shm"
    { cp "$snapshot" "$db.restore" && mv "$db.restore" "$db"; } || die "cannot copy $snapshot to $db"
  fi
fi

take_snapshot() {
  [[ -f $db ]] || return 0
  local out
  out=$("$sprout" db snapshot --db "$db" "$snapshot" --force 2>&1) || {
    log "snapshot FAILED (the previous one is kept): $out"
    return 1
  }
}

log "job ${SLURM_JOB_ID:-?} on $(hostname): $sprout ${serve_args[*]}"
"$sprout" "${serve_args[@]}" &
serve_pid=$!

# The snapshot loop. Its own trap: stop between snapshots, never in the middle of one.
(
  sleep_pid=
  trap '[[ -n $sleep_pid ]] && kill "$sleep_pid" 2>/dev/null; exit 0' TERM
  while :; do
    sleep "$interval" &
    sleep_pid=$!
    wait "$sleep_pid"
    take_snapshot
  done
) &
loop_pid=$!

stopping=0
# shellcheck disable=SC2317  # invoked by the trap
on_signal() {
  stopping=1
  log "stop requested: stopping sprout serve"
  kill -TERM "$serve_pid" 2>/dev/null
}
trap on_signal TERM INT

# Publish the endpoint once the coordinator answers (a failed bind ends serve at once).
published=0
for _ in $(seq 1 30); do
  kill -0 "$serve_pid" 2>/dev/null || break
  probe_host=$bind_host
  [[ $probe_host == "*" ]] && probe_host=127.0.0.1
  if "$sprout" status -c "tcp://$probe_host:$port" "${probe_args[@]}" >/dev/null 2>&1; then
    printf '%s\n# sprout coordinator, Slurm job %s on %s, since %s, database %s\n' "$endpoint" "${SLURM_JOB_ID:-?}" \
      "$(hostname)" "$(date '+%F %T')" "$db" >"$endpoint_file.tmp.$$" && mv "$endpoint_file.tmp.$$" "$endpoint_file"
    published=1
    log "serving on $endpoint (written to $endpoint_file); snapshots every $interval s to $snapshot"
    break
  fi
  ((stopping)) && break
  sleep 1
done
((published)) || log "the coordinator did not come up: not publishing $endpoint"

# wait returns early (status > 128) when a trapped signal arrives: keep waiting until serve has really exited.
while :; do
  wait "$serve_pid"
  rc=$?
  kill -0 "$serve_pid" 2>/dev/null || break
done
if ((rc > 128)); then
  wait "$serve_pid" 2>/dev/null
  st=$?
  ((st == 127)) || rc=$st # 127: the status was already collected above
fi
log "sprout serve exited (status $rc)"

trap '' TERM INT
kill -TERM "$loop_pid" 2>/dev/null
wait "$loop_pid" 2>/dev/null
# Only our own endpoint: a newer coordinator may have published its own meanwhile.
if [[ -f $endpoint_file && $(head -n 1 "$endpoint_file") == "$endpoint" ]] && grep -q "job ${SLURM_JOB_ID:-?} on" "$endpoint_file"; then
  rm -f "$endpoint_file"
fi
take_snapshot && log "final snapshot written to $snapshot ($(stat -c %s "$snapshot") bytes)"
rm -f "$(dirname "$snapshot")/.$(basename "$snapshot").tmp-"* 2>/dev/null
if ((stopping)); then exit 0; fi
exit "$rc"
