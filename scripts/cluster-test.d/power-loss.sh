# shellcheck shell=bash disable=SC2154,SC2317  # state from scripts/cluster-test; checks called through wait_for
# scripts/cluster-test.d/power-loss.sh: cluster-test's phase 5, a power loss of node3: every process of it
# (slurmd, the task, the worker, its runners) is killed at once. Checks that its jobs' leases expire (one attempt
# each) and they finish elsewhere from their checkpoints. Sourced by scripts/cluster-test, whose helpers and state
# it uses.

phase_power_loss() {
  local lost c0 off_pids charged resumed
  phase_sweep=ct-power
  write_sweep "$phase_sweep" 500 511
  wait_for 30 "node3's worker to hold jobs with checkpoints" held_with_checkpoints 3
  lost=("${held[@]}")
  c0=$(coord_logs | wc -l)
  off_pids=$(power_off "${ns[3]}")
  node3_dead() { [[ -z $(ip netns pids "${ns[3]}") ]]; }
  wait_for 5 "node3's processes to die" node3_dead
  say "5. node3 loses power while its worker ${wid[3]} runs ${#lost[@]} jobs: killed at once: $off_pids"
  wait_for $((lease_s + 60)) "sweep $phase_sweep to complete" sweep_done
  check_results_once "$phase_sweep"
  check_leases "$phase_sweep" "${lost[@]}"
  coord_logs | tail -n +$((c0 + 1)) | grep -q "worker ${wid[3]} lost" || fail "power loss: ${wid[3]} was not declared lost"
  expired_since "$c0" "${lost[@]}" || fail "power loss: not every lease of node3's jobs expired"
  charged=$(attempts "$phase_sweep")
  ((charged == ${#lost[@]})) || fail "power loss: $charged attempts charged, expected ${#lost[@]} (one expiry per job lost)"
  resumed_from_checkpoints "${lost[@]}"
  resumed=$(resumed_from "${lost[@]}")
  say "5. its ${#lost[@]} leases expired (1 attempt each), the jobs finished elsewhere from episodes $resumed; one result each"
}
