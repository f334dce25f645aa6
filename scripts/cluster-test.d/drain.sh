# shellcheck shell=bash disable=SC2154,SC2317  # state from scripts/cluster-test; checks called through wait_for
# scripts/cluster-test.d/drain.sh: cluster-test's phase 6, `sprout drain` of the remaining workers (node1's and
# node2's): they exit, which they do only with every RESULT acknowledged (node1's late ones included), and their
# tasks end COMPLETED. Then the whole run's check: every job of every sweep has exactly one result and nothing
# failed. Sourced by scripts/cluster-test, whose helpers and state it uses.

phase_drain() {
  local k all_jobs all_results all_done
  for k in 1 2; do
    client drain "${wid[$k]}" >"$T/out/drain-$k.txt" 2>&1 || fail "sprout drain ${wid[$k]}: $(cat "$T/out/drain-$k.txt")"
  done
  tasks_done() { [[ "$(job_state "${array}_${task[1]}") $(job_state "${array}_${task[2]}")" == "COMPLETED COMPLETED" ]]; }
  wait_for 30 "the drained tasks ${array}_${task[1]} and ${array}_${task[2]} to complete" tasks_done
  all_jobs=$(sql "SELECT count(*) FROM jobs")
  all_results=$(sql "SELECT count(*) FROM results")
  all_done=$(sql "SELECT count(*) FROM jobs WHERE state = 'done'")
  [[ $all_results == "$all_jobs" && $all_done == "$all_jobs" ]] ||
    fail "overall: $all_jobs jobs, $all_done done, $all_results results"
  [[ $(stored "${cut[@]}") == "$stored_before" ]] || fail "partition: the results of node1's cut-off jobs changed by the end"
  say "6. drained node1's and node2's workers: both exited with every RESULT acknowledged, tasks COMPLETED"
  say "all $all_jobs jobs of 5 sweeps done, one result each"
}
