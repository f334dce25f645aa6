#!/bin/bash
# Sprout workers as a Slurm job array: each array task is one `sprout-worker connect` with one slot per CPU.
#
#   sbatch --array=0-15 docker/slurm/worker.sbatch                  # endpoint from $SPROUT_SHARED/coordinator.endpoint
#   sbatch --array=0-15 docker/slurm/worker.sbatch tcp://node07:5555 # or given here (or in $SPROUT_COORDINATOR)
#   sbatch --array=0-15 --dependency=after:COORD_JOB docker/slurm/worker.sbatch   # start once the coordinator runs
#
# Options on the sbatch command line override the #SBATCH lines below. Sizing (docker/slurm/README.md):
#   --cpus-per-task=N   N slots: N jobs at once, one runner process each.
#   --mem               N x (replay buffer + 10 MB) + 10 MB for the worker, plus a margin. DDPG's replay buffer at
#                       capacity is ~335 MB on Half-Cheetah and ~816 MB on Humanoid (NFAC needs a few MB):
#                       8 slots, Humanoid: 8 x 826 + 10 = 6.6 GB -> 7G (the default below, safe for both envs);
#                       8 slots, Half-Cheetah only: 8 x 345 + 10 = 2.8 GB -> 3G.
#                       Or use --mem-per-cpu=900M (Humanoid) / 400M (Half-Cheetah), which follows --cpus-per-task.
#   --time              any: on the time limit the worker hands its jobs back (see --signal) and they run elsewhere.
#
# Environment (sbatch passes the submitting shell's environment on by default):
#   SPROUT_COORDINATOR  the coordinator endpoint, e.g. tcp://node07:5555 (the first argument wins over it)
#   SPROUT_SHARED       a directory on the shared filesystem; when no endpoint is given, it is read from
#                       $SPROUT_SHARED/coordinator.endpoint, written by coordinator.sbatch (waits for it up to
#                       SPROUT_ENDPOINT_WAIT_S seconds, default 600)
#   SPROUT_BIN_DIR      the directory holding sprout-worker (default: found on PATH); SPROUT_WORKER names the
#                       executable itself
#   SPROUT_EXIT_WHEN_IDLE=1  exit (and free the node) when no job has been offered for 3 s
#   SPROUT_KEYS         CURVE: a directory holding coordinator.pub and worker.key (a worker key pair whose .pub is
#                       in the coordinator's authorized/): the layout of docker/keys/, as for coordinator.sbatch
#   SPROUT_WORKER_ARGS  extra arguments for `sprout-worker connect`
#   SPROUT_LOG_LEVEL    the worker's log level (default info: one line per lease, result and hand-back)
#
# Signals: this script execs sprout-worker, so the worker is the batch step's main process. SIGTERM (scancel,
# preemption, and the --signal below 120 s before the time limit) makes it hand its jobs back to the coordinator,
# with no attempt charged, and exit within 5 s; Slurm's SIGKILL comes KillWait seconds (30 by default) later.
#
#SBATCH --job-name=sprout-worker
#SBATCH --array=0-3
#SBATCH --nodes=1
#SBATCH --ntasks=1
#SBATCH --cpus-per-task=8
#SBATCH --mem=7G
#SBATCH --time=24:00:00
#SBATCH --signal=B:TERM@120
#SBATCH --output=sprout-worker-%A_%a.out

set -euo pipefail

die() {
  echo "worker.sbatch: $*" >&2
  exit 2
}

endpoint=${1:-${SPROUT_COORDINATOR:-}}
if [[ -z $endpoint ]]; then
  [[ -n ${SPROUT_SHARED:-} ]] || die "no coordinator endpoint: give it as the first argument, in SPROUT_COORDINATOR, or set SPROUT_SHARED to the directory of coordinator.endpoint"
  file=$SPROUT_SHARED/coordinator.endpoint
  wait_s=${SPROUT_ENDPOINT_WAIT_S:-600}
  waited=0
  while [[ ! -s $file ]]; do
    ((waited < wait_s)) || die "$file did not appear within $wait_s s (is coordinator.sbatch running?)"
    sleep 5
    waited=$((waited + 5))
  done
  endpoint=$(head -n 1 "$file")
fi
[[ $endpoint == tcp://* || $endpoint == ipc://* ]] || die "not a ZeroMQ endpoint: '$endpoint'"

worker=${SPROUT_WORKER:-}
if [[ -z $worker ]]; then
  if [[ -n ${SPROUT_BIN_DIR:-} ]]; then worker=$SPROUT_BIN_DIR/sprout-worker; else worker=$(command -v sprout-worker || true); fi
fi
[[ -n $worker && -x $worker ]] || die "sprout-worker not found (set SPROUT_BIN_DIR or SPROUT_WORKER, or put it on PATH)"

slots=${SLURM_CPUS_PER_TASK:-1}
args=(--log-level "${SPROUT_LOG_LEVEL:-info}" connect "$endpoint" --slots "$slots")
[[ ${SPROUT_EXIT_WHEN_IDLE:-0} == 1 ]] && args+=(--exit-when-idle)
if [[ -n ${SPROUT_KEYS:-} ]]; then
  for f in coordinator.pub worker.key; do
    [[ -e $SPROUT_KEYS/$f ]] || die "SPROUT_KEYS=$SPROUT_KEYS has no $f (expected the layout of docker/keys/)"
  done
  args+=(--curve-server-key "$SPROUT_KEYS/coordinator.pub" --curve-secret "$SPROUT_KEYS/worker.key")
fi
# Deliberately unquoted: SPROUT_WORKER_ARGS is a list of words.
# shellcheck disable=SC2206
[[ -n ${SPROUT_WORKER_ARGS:-} ]] && args+=($SPROUT_WORKER_ARGS)

echo "worker.sbatch: job ${SLURM_ARRAY_JOB_ID:-${SLURM_JOB_ID:-?}}_${SLURM_ARRAY_TASK_ID:-} on $(hostname): $worker ${args[*]}"
# exec: no shell stays between Slurm and the worker, so SIGTERM reaches it and its exit status is the job's.
# The worker reports SLURM_JOB_ID, SLURM_ARRAY_JOB_ID, SLURM_ARRAY_TASK_ID and SLURMD_NODENAME in its worker_info
# (shown by `sprout status` as the "slurm job" column).
exec "$worker" "${args[@]}"
