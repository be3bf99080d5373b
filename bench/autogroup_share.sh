#!/usr/bin/env bash
# What the kernel's autogroup scheduling does to ranks on the simulated nodes
# (docs/scaling.md, "Whole frames"): with sched_autogroup_enabled, CFS shares
# the cores between sessions first and between a session's processes second.
# The rsh agent of deploy/slurm/local-cluster.sh starts each node's ranks in
# one session, so a layout's share of a loaded machine grows with its nodes,
# not its ranks. Here: 4 processes of the same fixed work (a CPU-bound loop),
# in 1 session, in 2 sessions of 2 (as 2 nodes x 2 ranks) and in 4 sessions
# (as 4 nodes x 1), ROUNDS rounds in turn; wall time of the slowest of the 4.
#
#   [ROUNDS=3] [LOOPS=20000000] bench/autogroup_share.sh
set -euo pipefail
rounds=${ROUNDS:-3}
loops=${LOOPS:-20000000}
work="s=0
for i in range($loops): s += i"
echo "sched_autogroup_enabled $(cat /proc/sys/kernel/sched_autogroup_enabled), $(nproc) cores, load $(cut -d' ' -f1-3 /proc/loadavg), $(date -u +%FT%TZ)"
one=$(python3 -c 'import time; t=time.time(); exec(open(0).read()); print(f"{time.time()-t:.2f}")' <<< "$work")
echo "one process alone: $one s"
# 4 processes in SESSIONS sessions (setsid makes a session, and with it an autogroup).
run() {
  local sessions=$1 t0 t1
  t0=$(date +%s.%N)
  for s in $(seq "$sessions"); do
    setsid -w bash -c "for p in \$(seq $((4 / sessions))); do python3 -c '$work' & done; wait" &
  done
  wait
  t1=$(date +%s.%N)
  echo "$t0 $t1" | awk '{ printf "%.2f", $2 - $1 }'
}
printf "%-8s %-26s %10s %12s\n" round layout "wall s" "/ 4 sessions"
for r in $(seq "$rounds"); do
  a=$(run 1) b=$(run 2) c=$(run 4)
  for row in "1 session of 4 (1 node x 4):$a" "2 sessions of 2 (2 x 2):$b" "4 sessions of 1 (4 x 1):$c"; do
    printf "%-8s %-26s %10s %12.2f\n" "$r" "${row%%:*}" "${row##*:}" "$(echo "${row##*:} $c" | awk '{ print $1 / $2 }')"
  done
done
echo "load after: $(cut -d' ' -f1-3 /proc/loadavg)"
