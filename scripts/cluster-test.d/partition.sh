# shellcheck shell=bash disable=SC2154,SC2317  # state from scripts/cluster-test; checks called through wait_for
# scripts/cluster-test.d/partition.sh: cluster-test's phase 2, a partition: node1's link goes down for longer
# than the lease while its worker runs jobs with checkpoints. Checks that their leases expire and they are finished
# elsewhere from node1's checkpoints, that node1's worker registers again when the link is back, and that its late
# RESULTs change nothing. Leaves cut (the jobs cut off) and stored_before (their results) for the final check.
# Sourced by scripts/cluster-test, whose helpers and state it uses.

phase_partition() {
  local c0 w1_0 cut_at late j stored_after resumed charged
  phase_sweep=ct-partition
  write_sweep "$phase_sweep" 200 211
  wait_for 30 "node1's worker to hold jobs with checkpoints" held_with_checkpoints 1
  cut=("${held[@]}")
  c0=$(coord_logs | wc -l)
  w1_0=$(lines "$(wlog 1)")
  ip -n "$hub" link set n1 down
  cut_at=$(date +%s)
  say "2. partition: node1's link down while its worker ${wid[1]} runs ${#cut[@]} jobs with checkpoints (lease $lease_s s)"
  elsewhere() { # every job of the cut done, by another worker (node1 cannot send anything)
    [[ $(sql "SELECT count(*) FROM $(results_of "${cut[@]}")") == "${#cut[@]}" ]]
  }
  wait_for $((lease_s + 40)) "node1's jobs to be leased again and finished elsewhere" elsewhere
  stored_before=$(stored "${cut[@]}")
  ip -n "$hub" link set n1 up
  say "2. all ${#cut[@]} done elsewhere after $(($(date +%s) - cut_at)) s: node1's link back up"
  back() { coord_logs | tail -n +$((c0 + 1)) | grep -q "worker ${wid[1]} ready"; }
  wait_for 60 "node1's worker to register again" back
  expired_since "$c0" "${cut[@]}" || fail "partition: not every lease of node1's jobs expired"
  late=0
  for j in "${cut[@]}"; do
    if since "$(wlog 1)" "$w1_0" | grep -q "job $j finished"; then late=$((late + 1)); fi
  done
  ((late >= 1)) || fail "partition: node1's worker finished none of its jobs while cut off (no late RESULT to check)"
  sleep 3 # its late RESULTs, sent on WELCOME, are answered by now
  stored_after=$(stored "${cut[@]}")
  [[ $stored_after == "$stored_before" ]] ||
    fail "partition: the late RESULTs changed stored results: before '$stored_before', after '$stored_after'"
  resumed_from_checkpoints "${cut[@]}"
  resumed=$(resumed_from "${cut[@]}")
  wait_for 60 "sweep $phase_sweep to complete" sweep_done
  check_results_once "$phase_sweep"
  check_leases "$phase_sweep" "${cut[@]}"
  charged=$(attempts "$phase_sweep")
  ((charged == ${#cut[@]})) || fail "partition: $charged attempts charged, expected ${#cut[@]} (one expiry per job cut off)"
  say "2. node1 back: its $late late RESULT(s) changed nothing: the first results stay (the re-leased runs',"
  say "2. from episodes $resumed); one result per job, cut-off jobs leased twice, the others once; $charged attempts"
}
