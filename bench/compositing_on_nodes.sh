#!/usr/bin/env bash
# bench_compositing across simulated nodes (docs/scaling.md): a cluster of 4
# nodes of its own (deploy/slurm/local-cluster.sh, state under
# build/bench-nodes), then for each link (bare veths, and tbf limits) and
# each layout (2 nodes x 1 rank, 2 x 2, 4 x 1) one run of bench_compositing,
# whose rows show every strategy against the ping-pong of the same link and
# the scaling model's prediction: by default each row the median of 5 rounds
# (every row once a round, in turn), each round's fastest of 4 frames; under
# a tbf limit, what each node's link sent over the layout's run (tbf's
# counters: one direction each). As root. Output on stdout.
#
# Messages go eagerly up to 16 MiB (Open MPI's TCP eager limit, just above
# every compositing message of a 1080p float32 frame: half a frame, 16.6 MB;
# EAGER=0: Open MPI's default, 64 KiB, above which a message waits for its
# receiver's go, which under a tbf limit queues behind the other direction's
# data on the pair's one TCP connection and stalls the exchange;
# docs/scaling.md, "Two directions under a limit", bench/eager_limit_tbf.sh).
#
#   [RATES="none 10gbit 1gbit"] [EAGER=0] [MPIRUN_EXTRA="--mca ..."] bench/compositing_on_nodes.sh [BUILD_DIR] [-- bench_compositing options]
#   e.g. RATES=1gbit bench/compositing_on_nodes.sh build/release -- --repeat 3 --rounds 3 --best --full-frame
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build/release}
[ $# -eq 0 ] || shift
[ "${1:-}" != -- ] || shift
bench_args=("$@")
[ ${#bench_args[@]} -gt 0 ] || bench_args=(--repeat 4 --rounds 5 --best --full-frame --no-float16)
bench=$build/bench/bench_compositing
[ -x "$bench" ] || { echo "no $bench: cmake --build --preset release --target bench_compositing" >&2; exit 2; }

export VOLFARM_SLURM_DIR=${VOLFARM_SLURM_DIR:-$here/build/bench-nodes}
cluster=$here/deploy/slurm/local-cluster.sh
trap 'bash "$cluster" down >/dev/null 2>&1 || true' EXIT
bash "$cluster" up --nodes 4 --cpus 2 --share "$build" >&2
read -ra mpirun_args <<< "$(bash "$cluster" mpirun-args --no-host)"
eager=()
[ "${EAGER:-1}" = 0 ] || eager=(--mca btl_tcp_eager_limit 16777216)
echo "# mpirun $(bash "$cluster" mpirun-args --no-host) ${eager[*]} ${MPIRUN_EXTRA:-} --host LAYOUT -np RANKS $bench --no-cost-model [--link-rate RATE] ${bench_args[*]}"
# What each node's link sent (its egress: one direction each), from its tbf's counters: bytes, and how
# often the limit held packets back (overlimits) or dropped them.
sent() {
  for n in "${@}"; do
    bash "$cluster" on "$n" tc -s qdisc show dev eth0 |
      awk -v n="$n" '$1 == "Sent" {gsub(/[(),]/, " "); print n, $2, $7, $9}'  # name, bytes, dropped, overlimits
  done
}

for rate in ${RATES:-none 10gbit 1gbit}; do
  limit=()
  [ "$rate" = none ] || limit=(--link-rate "$rate")  # the model asks whether the limit binds
  for n in 1 2 3 4; do bash "$cluster" set-node "node$n" --rate "$rate"; done
  for layout in node1:1,node2:1 node1:2,node2:2 node1:1,node2:1,node3:1,node4:1; do
    ranks=0
    IFS=, read -ra slots <<< "$layout"
    for s in "${slots[@]}"; do ranks=$((ranks + ${s#*:})); done
    echo
    echo "=== link: ${rate/none/bare veth (no limit)}; hosts $layout ($(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg))"
    nodes=(); for s in "${slots[@]}"; do nodes+=("${s%%:*}"); done
    before=$(sent "${nodes[@]}")
    mpirun "${mpirun_args[@]}" "${eager[@]}" ${MPIRUN_EXTRA:-} --host "$layout" -np "$ranks" "$bench" --no-cost-model "${limit[@]}" "${bench_args[@]}" 2>&1 |
      grep -v "setpgid"
    [ "$rate" = none ] || join <(echo "$before") <(sent "${nodes[@]}") |
      awk '{printf "%s%s sent %.0f MB (tbf overlimits %d, dropped %d)", (NR > 1 ? "; " : "tbf counters over this run: "), $1, ($5 - $2) / 1e6, $7 - $4, $6 - $3} END {print ""}' || true
  done
done
