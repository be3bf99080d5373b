#!/usr/bin/env bash
# Open MPI's TCP eager limit against the two-way stall under a tbf limit
# (docs/scaling.md, "Two directions under a limit"): 2 simulated nodes of its
# own (deploy/slurm/local-cluster.sh, state under build/eager-nodes), both
# links limited to RATE (1gbit), 2 x 1 ranks, one binary-swap row at 1920x1080
# (16.6 MB each way in its round, as its two-way ping-pong), the MCA variants
# below alternated for ROUNDS rounds. Per run: the frame (ms, the fastest of
# 3), the two-way ping-pong of the round's bytes (pp both ms; at the limit
# 133 ms, the two directions one after the other 265), the slowest rank's
# MPI waits within the frame, and each rank's peak memory (maxrss). As root.
#
#   [RATE=1gbit] [ROUNDS=3] [PICK="0 2"] bench/eager_limit_tbf.sh [BUILD_DIR]   (PICK: the variants by index)
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build/release}
bench=$build/bench/bench_compositing
[ -x "$bench" ] || { echo "no $bench: cmake --build --preset release --target bench_compositing" >&2; exit 2; }
rate=${RATE:-1gbit}

export VOLFARM_SLURM_DIR=${VOLFARM_SLURM_DIR:-$here/build/eager-nodes}
cluster=$here/deploy/slurm/local-cluster.sh
trap 'bash "$cluster" down >/dev/null 2>&1 || true' EXIT
bash "$cluster" up --nodes 2 --cpus 2 --share "$build" >&2
read -ra mpirun_args <<< "$(bash "$cluster" mpirun-args --no-host)"
for n in 1 2; do bash "$cluster" set-node "node$n" --rate "$rate"; done

big=33554432  # 32 MiB: above every message of a 1080p float32 frame's compositing (the largest, half a frame: 16.6 MB)
variants=(
  "default|"
  "eager 4 MiB (below the message)|--mca btl_tcp_eager_limit 4194304 --mca btl_tcp_max_send_size 4194304"
  "eager 32 MiB|--mca btl_tcp_eager_limit $big"
  "eager 32 MiB, max send 32 MiB|--mca btl_tcp_eager_limit $big --mca btl_tcp_max_send_size $big"
  "eager, rndv eager, max send 32 MiB|--mca btl_tcp_eager_limit $big --mca btl_tcp_rndv_eager_limit $big --mca btl_tcp_max_send_size $big"
  "eager 16 MiB (just above the message)|--mca btl_tcp_eager_limit 16777216"
)
echo "# $rate, hosts node1:1,node2:1, binary-swap 1920x1080 full-frame float32, --repeat 3 --best; $(date -u +%FT%TZ)"
for round in $(seq "${ROUNDS:-3}"); do
  for i in ${PICK:-${!variants[@]}}; do
    v=${variants[$i]}
    name=${v%%|*}
    read -ra mca <<< "${v#*|}"
    out=$(mpirun "${mpirun_args[@]}" "${mca[@]}" --host node1:1,node2:1 -np 2 /usr/bin/time -f "maxrss %M" \
      "$bench" --no-cost-model --link-rate "$rate" --full-frame --no-float16 --best --repeat 3 --rounds 1 \
      --sizes 1920x1080 --strategy binary-swap 2>&1 | grep -v setpgid)
    # The row: ms/frame is field 5, pp both 19, the split's wait 28 (pack / wait / ...).
    row=$(awk '$1 == "1920x1080" && $3 == "binary-swap" {printf "ms %.1f  pp both %.1f  wait %.1f", $5, $19, $28}' <<< "$out")
    rss=$(awk '$1 == "maxrss" {printf "%s%.0f", (n++ ? "/" : ""), $2 / 1024} END {print " MiB"}' <<< "$out")
    printf '%-38s round %d  %s  maxrss %s  (load %s)\n' "$name" "$round" "${row:-no row: $(tail -3 <<< "$out" | tr '\n' ' ')}" \
      "$rss" "$(cut -d' ' -f1 /proc/loadavg)"
  done
done
