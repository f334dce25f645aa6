# shellcheck shell=bash
# scripts/lib/harness.sh: what scripts/slurm-test, scripts/cluster-test and docker/container-test share, sourced by
# each: their common options, messages and exit codes, waiting, the temporary folder, the cleanup on exit (also on
# failure, Ctrl-C, SIGTERM or SIGHUP) and after a SIGKILL (a watchdog), the root check and the package installation.
#
# A script sources it, then calls, in this order:
#   harness_init NAME [binaries]   messages as "NAME ..."; "binaries": it takes --bin-dir/--sprout/--worker
#   harness_parse "$@"             --keep, -h/--help (and the binaries' options); any other argument goes to the
#                                  script's own `option` function, which sets `shifted` to the number of arguments
#                                  it took (0 when it does not know the first one)
#   harness_binaries               sets sprout and worker (absolute paths), or exits 2
#   need_root REASON               exits 77 (skipped: ctest's SKIP_RETURN_CODE) when not root
#   install_packages PKG...        apt-get for those not installed yet; need_commands EXE... checks the result
#   harness_temp_dir               sets T to a new /tmp/sprout-NAME.XXXXXX and installs the cleanup
#   harness_track                  marks the processes started from then on, for the cleanup and the watchdog
# The cleanup calls the script's `teardown` function (if any; it may set exit_code), then, on failure, shows the
# last lines of the files the array fail_logs names, and deletes T unless the run failed or --keep was given.
# Exit codes: 0 passed, 1 a check failed (fail), 2 bad usage or a missing prerequisite (usage_error), 77 skipped.
#
# Run as a program (bash scripts/lib/harness.sh --reap-run T), it kills every process of the run whose temporary
# folder is T (see run_pids): what the watchdog does after a killed run (harness_track).

# Every process a test starts inherits this mark, SPROUT_TEST_RUN=T (Slurm's daemons and jobs too), so that whatever
# outlives the script can be found, however far it is from the script's process tree. slurmstepd clears its
# environment, but keeps files of T open (the job's output): a process with a file or its working folder in T
# belongs to the run as well.
run_pids() { # T: the processes of that run, but this shell and the script's, one a line
  local dir=$1 me=$BASHPID files
  # Listed before grep and find start (a glob in a pipeline would list them, and they carry the mark).
  files=(/proc/[0-9]*/environ)
  {
    grep -lzxF "SPROUT_TEST_RUN=$dir" "${files[@]}" 2>/dev/null || true # environ is NUL-separated (-z)
    find /proc/[0-9]*/fd /proc/[0-9]*/cwd -maxdepth 1 \( -lname "$dir/*" -o -lname "$dir" \) 2>/dev/null || true
  } | sed -n 's|^/proc/\([0-9]*\)/.*|\1|p' | sort -u | grep -vx -e "$me" -e "$$" || true
}
reap_run() { # T: SIGKILL to every process of that run, until none is left (one may be forking)
  local round pids
  for ((round = 0; round < 20; round++)); do
    pids=$(run_pids "$1")
    [[ -n $pids ]] || return 0
    # shellcheck disable=SC2086  # a list of pids
    kill -KILL $pids 2>/dev/null || true
    sleep 0.1
  done
}

if [[ ${BASH_SOURCE[0]} == "$0" ]]; then
  if [[ ${1:-} != --reap-run || ! ${2:-} =~ ^/tmp/sprout-[a-z-]+\.[A-Za-z0-9]+$ ]]; then
    echo "harness.sh: --reap-run /tmp/sprout-NAME.XXXXXX" >&2
    exit 2
  fi
  reap_run "$2"
  exit 0
fi

harness_lib=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
repo=$(cd "$harness_lib/../.." && pwd)

harness_init() { # name [binaries]
  h_name=$1
  h_binaries=0
  [[ ${2:-} == binaries ]] && h_binaries=1
  t0=$(date +%s)
  failed=0
  keep=0
  exit_code=0
  T=""
  fail_logs=()
  fail_tail=12
  kept_note="" # what the message on a kept T says is there (default: "files kept in $T")
  wait_step=0.2 # wait_for polls 5 times a second, unless the script polls something slower
  sprout=""
  worker=""
  bin_dir=${SPROUT_BIN_DIR:-}
  tracked=0
  watchdog_command=()
}

usage() { # [exit code]: the script's header comment (from its second line to `set -euo pipefail`)
  sed -n '2,/^set -euo/p' "$0" | sed '$d' | sed 's/^# \{0,1\}//'
  exit "${1:-2}"
}
say() { printf '%s [%3ds] %s\n' "$h_name" "$(($(date +%s) - t0))" "$*"; }
usage_error() { echo "$h_name: $*" >&2; exit 2; }
skip() { echo "$h_name: skipped: $*" >&2; exit 77; }
fail() {
  failed=1
  echo "$h_name: FAIL: $*" >&2
  exit 1
}
wait_for() { # seconds description command...: until the command succeeds, else fail
  local limit=$1 what=$2 polls i
  shift 2
  # Counted in polls, not by the clock (a slow command stretches the wait), as each script did before the harness.
  polls=$(awk -v l="$limit" -v s="$wait_step" 'BEGIN {printf "%d", l / s + 0.5}')
  for ((i = 0; i < polls; i++)); do
    "$@" && return 0
    sleep "$wait_step"
  done
  fail "timed out after $limit s waiting for $what"
}

harness_parse() { # args...
  local arg
  while (($#)); do
    arg=$1
    if ((h_binaries)); then
      case $arg in
        --bin-dir | --sprout | --worker)
          (($# >= 2)) || { echo "$h_name: $arg needs a value" >&2; usage 2; }
          case $arg in
            --bin-dir) bin_dir=$2 ;;
            --sprout) sprout=$2 ;;
            --worker) worker=$2 ;;
          esac
          shift 2
          continue ;;
      esac
    fi
    case $arg in
      --keep) keep=1; shift ;;
      -h | --help) usage 0 ;;
      *)
        shifted=0
        if declare -F option >/dev/null; then option "$@"; fi
        ((shifted)) || { echo "$h_name: unknown argument '$arg'" >&2; usage 2; }
        shift "$shifted" ;;
    esac
  done
}

# --sprout/--worker, else --bin-dir or $SPROUT_BIN_DIR holding both, else this repository's build/.
harness_binaries() {
  if [[ -n $bin_dir ]]; then
    sprout=${sprout:-$bin_dir/sprout}
    worker=${worker:-$bin_dir/sprout-worker}
  fi
  sprout=${sprout:-$repo/build/coordinator/sprout}
  worker=${worker:-$repo/build/worker/sprout-worker}
  # Absolute: Slurm runs the jobs in other directories.
  sprout=$(realpath -m "$sprout")
  worker=$(realpath -m "$worker")
  local f
  for f in "$sprout" "$worker"; do
    [[ -x $f ]] ||
      usage_error "not an executable: $f (build it, or give --bin-dir / --sprout / --worker / SPROUT_BIN_DIR)"
  done
}

need_root() { ((EUID == 0)) || skip "needs root ($1)"; } # reason

install_packages() { # package...: those not installed yet, with apt-get (an update only when the install fails)
  local need=() pkg log=/tmp/$h_name-apt.log
  for pkg in "$@"; do
    dpkg-query -W -f '${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed' || need+=("$pkg")
  done
  ((${#need[@]})) || return 0
  say "installing ${need[*]}"
  export DEBIAN_FRONTEND=noninteractive
  if ! apt-get install -y -q --no-install-recommends "${need[@]}" >"$log" 2>&1; then
    apt-get update -qq >>"$log" 2>&1 || true
    apt-get install -y -q --no-install-recommends "${need[@]}" >>"$log" 2>&1 ||
      usage_error "apt-get install ${need[*]} failed (see $log)"
  fi
}
need_commands() { # executable...: each on PATH, else a missing prerequisite
  local exe
  for exe in "$@"; do
    command -v "$exe" >/dev/null || usage_error "$exe not found after installing the packages"
  done
}

harness_temp_dir() { # sets T and installs the cleanup
  T=$(mktemp -d "/tmp/sprout-$h_name.XXXXXX")
  trap harness_cleanup EXIT
  trap 'exit 130' INT TERM
  trap 'exit 129' HUP
}

# Marks every process the script starts from now on (SPROUT_TEST_RUN=T) and starts the watchdog: the cleanup and
# the watchdog then end the run's processes (run_pids). Not for container-test: podman's own helpers (conmon,
# aardvark-dns, which may serve other stacks too) would inherit the mark, or hold files of T open.
harness_track() {
  export SPROUT_TEST_RUN=$T
  tracked=1
  harness_watchdog
}

harness_cleanup() {
  local rc=$? f
  trap - EXIT INT TERM HUP
  exit_code=$rc
  if declare -F teardown >/dev/null; then teardown || true; fi
  # Whatever the teardown missed (a daemon that ignored SIGTERM, a job step Slurm did not end).
  ((tracked == 0)) || reap_run "$SPROUT_TEST_RUN"
  if ((failed)); then
    for f in "${fail_logs[@]}"; do
      [[ -f $f ]] || continue
      echo "---- $f (last lines)" >&2
      tail -n "$fail_tail" "$f" >&2
    done
  fi
  if ((exit_code == 0 && keep == 0)); then
    rm -rf "$T"
  else
    echo "$h_name: ${kept_note:-files kept in $T}" >&2
  fi
  exit "$exit_code"
}

# Outside the script's process tree (a subshell that exits at once, and setsid), so that neither a kill of its
# process group nor ctest's kill of its process tree reaches it: once the script has gone, however it went (even
# by SIGKILL, when no trap runs), it ends every process of the run, then runs the script's watchdog_command (an
# array: cluster-test deletes its namespaces so). After a normal exit there is nothing left to do. The start time
# (field 22 of /proc/PID/stat) tells the script from a later process that got its pid.
harness_watchdog() {
  local start
  start=$(awk '{print $22}' "/proc/$$/stat")
  # shellcheck disable=SC2016  # the watchdog's own variables
  (env -u SPROUT_TEST_RUN setsid bash -c '
      while [[ $(awk "{print \$22}" "/proc/$1/stat" 2>/dev/null) == "$2" ]]; do sleep 1; done
      bash "$3" --reap-run "$4"
      shift 4
      (($#)) && exec "$@"' "$h_name-watchdog" "$$" "$start" "$harness_lib/harness.sh" "$SPROUT_TEST_RUN" \
      "${watchdog_command[@]}" </dev/null >/dev/null 2>&1 &)
}
