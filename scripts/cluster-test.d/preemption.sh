# shellcheck shell=bash disable=SC2154,SC2317  # state from scripts/cluster-test; checks called through wait_for
# scripts/cluster-test.d/preemption.sh: cluster-test's phase 3, a preemption: `scontrol requeue` of node2's array
# task while it runs jobs. Checks that the worker hands its jobs back uncharged, that each continues elsewhere from
# its checkpoint, and that the requeued task starts again as a new worker. Sourced by scripts/cluster-test, whose
# helpers and state it uses.

phase_preemption() {
  local preempted w2_0 old2 handed charged resumed
  phase_sweep=ct-preempt
  write_sweep "$phase_sweep" 300 311
  wait_for 30 "node2's worker to hold jobs with checkpoints" held_with_checkpoints 2
  preempted=("${held[@]}")
  w2_0=$(lines "$(wlog 2)")
  old2=${wid[2]}
  ctl scontrol requeue "${array}_${task[2]}" || fail "scontrol requeue ${array}_${task[2]} failed"
  say "3. preemption: scontrol requeue ${array}_${task[2]}: its worker $old2 runs ${#preempted[@]} jobs with checkpoints"
  handed_back() { since "$(wlog 2)" "$w2_0" | grep -q 'stopping: handed back'; }
  wait_for 20 "node2's worker to hand its jobs back" handed_back
  handed=$(since "$(wlog 2)" "$w2_0" | sed -n 's/.*handed back \([0-9]*\) job(s).*/\1/p' | head -n 1)
  ((handed >= ${#preempted[@]})) || fail "preemption: the worker handed back $handed job(s), it held ${#preempted[@]}"
  requeued() { [[ $(job_state "${array}_${task[2]}") == PENDING ]]; }
  wait_for 20 "task ${array}_${task[2]} to be requeued (PENDING)" requeued
  wait_for 60 "sweep $phase_sweep to complete" sweep_done
  check_results_once "$phase_sweep"
  check_leases "$phase_sweep" "${preempted[@]}"
  charged=$(attempts "$phase_sweep")
  ((charged == 0)) ||
    fail "preemption: $charged attempt(s) charged: $(sql "SELECT j.id, j.last_error FROM $(in_sweep "$phase_sweep") AND j.attempts > 0")"
  resumed_from_checkpoints "${preempted[@]}"
  resumed=$(resumed_from "${preempted[@]}")
  say "3. handed back $handed jobs, 0 attempts charged, continued elsewhere from episodes $resumed"
  # Slurm holds a requeued job back for a while (BeginTime): let it start now, as a new worker on the freed node.
  ctl scontrol update JobId="${array}_${task[2]}" StartTime=now || fail "scontrol update StartTime=now failed"
  wait_for 60 "the requeued task to start a new worker on node2" worker_up 2 "$old2"
  say "3. the requeued task ${array}_${task[2]} runs again: new worker ${wid[2]}"
  # slurmctld writes its state a few seconds after a change: a power loss right after the task's start would roll
  # Slurm back to before it (Slurm's doing, not Sprout's). A no-op update forces a save; wait until it is on disk.
  touch "$T/state-mark"
  ctl scontrol update JobId="${array}_${task[2]}" Comment=restarted || fail "scontrol update Comment failed"
  state_saved() { [[ $T/state/job_state -nt $T/state-mark ]]; }
  wait_for 20 "slurmctld to save its job state" state_saved
}
