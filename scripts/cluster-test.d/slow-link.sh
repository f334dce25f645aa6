# shellcheck shell=bash disable=SC2154,SC2317  # state from scripts/cluster-test; checks called through wait_for
# scripts/cluster-test.d/slow-link.sh: cluster-test's phase 1, a slow link: node3's link delays every frame by
# 100 ms and drops 5 %, each way (tc netem, or the user-space link of scripts/lib/link_emulator.py). Checks that
# the round trip shows it, and that no lease expires, no worker is lost or reconnects, no attempt is charged, and
# node3's worker finishes jobs through it. Sourced by scripts/cluster-test, whose helpers and state it uses.

netem_stats() { # ns device: "P packets, D dropped" of its qdisc
  tc -s -n "$1" qdisc show dev "$2" | sed -n 's/.*Sent [0-9]* bytes \([0-9]*\) pkt (dropped \([0-9]*\).*/\1 packets, \2 dropped/p'
}
slow() { # on | off: node3's link delays every frame by 100 ms and drops 5 % of them, each way; off sets link_stats
  local frames dropped
  if [[ $slow_mode == netem ]]; then
    if [[ $1 == on ]]; then
      tc -n "${ns[3]}" qdisc add dev eth0 root netem delay 100ms loss 5%
      tc -n "$hub" qdisc add dev n3 root netem delay 100ms loss 5%
    else
      link_stats="node3 sent $(netem_stats "${ns[3]}" eth0), received $(netem_stats "$hub" n3)"
      tc -n "${ns[3]}" qdisc del dev eth0 root
      tc -n "$hub" qdisc del dev n3 root
    fi
  else
    if [[ $1 == on ]]; then echo "100 5"; else echo "0 0"; fi >"$T/link/control"
    # The emulator writes control.stats anew once the new values are in force (scripts/lib/link_emulator.py).
    rm -f "$T/link/control.stats"
    kill -HUP "$emu_pid"
    wait_for 5 "the link emulator to take the new values" test -s "$T/link/control.stats"
    if [[ $1 == off ]]; then
      read -r frames dropped <"$T/link/control.stats"
      link_stats="$frames frames, $dropped dropped"
      link_stats+=" ($(awk -v d="$dropped" -v f="$frames" 'BEGIN {printf "%.1f", f ? 100 * d / f : 0}') %)"
    fi
  fi
}

phase_slow_link() {
  local c0 w3_0 fast_rtt slow_rtt expired hiccups charged finished3 link_stats
  phase_sweep=ct-slow
  c0=$(coord_logs | wc -l)
  w3_0=$(lines "$(wlog 3)")
  fast_rtt=$(rtt_ms 1)
  slow on
  slow_rtt=$(rtt_ms 3)
  ((slow_rtt >= 180)) || fail "node3's round trip to node0 is $slow_rtt ms with the slow link, expected >= 180 ms"
  write_sweep "$phase_sweep" 100 135
  say "1. slow link on node3 ($slow_mode, 100 ms and 5 % each way): round trip $slow_rtt ms (node1: $fast_rtt ms); 36 jobs"
  wait_for 120 "sweep $phase_sweep to complete" sweep_done
  slow off
  expired=$(coord_logs | tail -n +$((c0 + 1)) | grep -E 'lease of job .* expired|worker .* lost' || true)
  [[ -z $expired ]] || fail "slow link: false expiries: $expired"
  hiccups=$(since "$(wlog 3)" "$w3_0" | grep -E 'no word from the coordinator|reconnecting|lost the connection' || true)
  [[ -z $hiccups ]] || fail "slow link: node3's worker lost the coordinator: $hiccups"
  charged=$(attempts "$phase_sweep")
  ((charged == 0)) || fail "slow link: $charged attempt(s) charged"
  finished3=$(since "$(wlog 3)" "$w3_0" | grep -c ' finished$' || true)
  ((finished3 >= 3)) || fail "slow link: node3's worker finished $finished3 job(s), expected at least 3"
  check_results_once "$phase_sweep"
  check_leases "$phase_sweep"
  say "1. sweep complete: node3 finished $finished3 jobs through the slow link ($link_stats)"
  say "1. no lease expired, no worker lost, no reconnect, 0 attempts"
}
