# shellcheck shell=bash disable=SC2154,SC2317  # state from scripts/cluster-test; checks called through wait_for
# scripts/cluster-test.d/reboot.sh: cluster-test's phase 4, the coordinator's node reboots: everything on node0
# (sprout serve, slurmctld) loses power mid-job, and 3 s later both start again from their state. Checks that every
# running lease is extended, every worker registers again and keeps its running jobs, the results of the jobs that
# finished meanwhile arrive, no lease expires, nothing is charged or run again, and Slurm still runs the array.
# Sourced by scripts/cluster-test, whose helpers and state it uses.

phase_reboot() {
  local down_pids offline log extended kept charged expired k
  # 6 jobs of 12 episodes (they finish while node0 is down: their RESULTs wait) and 6 of 36 (they run on across the
  # restart: their leases are kept), all 12 leased at once.
  phase_sweep=ct-reboot
  write_sweep "$phase_sweep" 400 405 "$episodes" 36
  midway() {
    [[ $(sql "SELECT count(DISTINCT j.lease_owner) || ' ' || count(*) FROM jobs j JOIN checkpoints c ON c.job = j.key
              WHERE j.state = 'leased' AND c.episode >= 6") == "3 12" ]]
  }
  wait_for 30 "every slot to run a job past its 6th episode" midway
  declare -A wlines=()
  for k in 1 2 3; do wlines[$k]=$(lines "$(wlog "$k")"); done
  down_pids=$(power_off "${ns[0]}")
  node0_dead() { [[ -z $(ip netns pids "${ns[0]}") ]]; }
  wait_for 5 "node0's processes to die" node0_dead
  say "4. node0 loses power with 12 jobs running: killed at once: $down_pids"
  sleep 3
  offline=0
  for k in 1 2 3; do offline=$((offline + $(since "$(wlog "$k")" "${wlines[$k]}" | grep -c ' finished$' || true))); done
  ((offline >= 1)) || fail "reboot: inconclusive: no job finished while node0 was down (no RESULT waited for the restart)"
  start_slurmctld
  start_coordinator
  say "4. node0 back: slurmctld and sprout serve restarted from their state; $offline job(s) finished while it was down"
  log=$T/log/coordinator-$coord_starts.log
  extended=$(sed -n 's/.*restart: \([0-9]*\) running lease(s) extended.*/\1/p' "$log")
  ((${extended:-0} == 12)) || fail "reboot: the restarted coordinator extended ${extended:-no} lease(s), expected 12"
  reregistered() {
    local k
    for k in 1 2 3; do grep -q "worker ${wid[$k]} ready" "$log" || return 1; done
  }
  wait_for 60 "every worker to register again" reregistered
  # A READY queued while node0 was down goes out as it was when the coordinator is back: it may still list jobs
  # that finished meanwhile, whose RESULTs follow at once. So at least the jobs still running are kept.
  kept=$(sed -n 's/.*ready: .* kept \([0-9]*\) job(s).*/\1/p' "$log" | awk '{s += $1} END {print s + 0}')
  ((kept >= 12 - offline)) || fail "reboot: the workers kept $kept job(s), $((12 - offline)) were still running"
  # The recovered tasks show as running once their nodes have registered again.
  running_tasks() { ctl squeue -h -j "$array" -t RUNNING -o %i | wc -l; }
  for ((i = 0; i < 150 && $(running_tasks) != 3; i++)); do sleep 0.2; done
  if (($(running_tasks) != 3)); then
    fail "reboot: Slurm runs $(running_tasks) task(s) of the array after slurmctld's restart, expected 3:" \
      "$(ctl squeue -h -j "$array" -o '%i %T %R' | tr '\n' ';')"
  fi
  wait_for 90 "sweep $phase_sweep to complete" sweep_done
  check_results_once "$phase_sweep"
  check_leases "$phase_sweep"
  expired=$(grep -E 'lease of job .* expired' "$log" || true)
  [[ -z $expired ]] || fail "reboot: leases expired across the restart: $expired"
  charged=$(attempts "$phase_sweep")
  ((charged == 0)) || fail "reboot: $charged attempt(s) charged"
  say "4. 12 leases extended; the 3 workers registered again, kept their $((12 - offline)) running jobs and sent"
  say "4. the $offline results; Slurm kept its 3 tasks"
  say "4. sweep complete: each job leased once, one result each, 0 attempts"
}
