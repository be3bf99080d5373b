#!/usr/bin/env bash
# Whole frames across simulated nodes (docs/scaling.md): farm-render of one
# still (JOB.xml, default: Marschner-Lobb 256^3 into 1920x1080) on 1 rank and
# on 2 nodes x 1 rank, 2 x 2 and 4 x 1 of a cluster of its own (state under
# build/frame-nodes), ROUNDS times in turn. Prints rank 0's render and
# composite times of each run, then the median of each layout beside the
# scaling model's render term: the one-rank render over min(P, cores) ranks
# that really run at once (the simulated nodes share this machine's cores)
# times the busiest rank's share of the samples (BUSIEST2 at P = 2, BUSIEST4
# at P = 4: bench_balance_work --ranks 2 and 4 give 1.16 and 1.5). As root.
#
#   bench/frames_on_nodes.sh [BUILD_DIR] [JOB.xml] [ROUNDS] [BUSIEST2] [BUSIEST4]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build/release}
job=${2:-}
rounds=${3:-3}
busiest2=${4:-1.16}
busiest4=${5:-1.5}
render=$build/worker/farm-render
[ -x "$render" ] || { echo "no $render: cmake --build --preset release --target farm-render" >&2; exit 2; }
export VOLFARM_SLURM_DIR=${VOLFARM_SLURM_DIR:-$here/build/frame-nodes}
cluster=$here/deploy/slurm/local-cluster.sh
work=$VOLFARM_SLURM_DIR.work
rm -rf "$work"
mkdir -p "$work"
if [ -z "$job" ]; then
  job=$work/ml-256-1080p.xml
  sed 's/resolution="128"/resolution="256"/; s/width="512" height="512"/width="1920" height="1080"/' \
    "$here/examples/marschner-lobb.xml" > "$job"
fi
trap 'bash "$cluster" down >/dev/null 2>&1 || true; rm -rf "$work"' EXIT
bash "$cluster" up --nodes 4 --cpus 2 --share "$build" --share "$work" >&2
read -ra mpirun_args <<< "$(bash "$cluster" mpirun-args --no-host)"
cores=$(nproc)

echo "farm-render $(basename "$job") on the simulated nodes, $rounds rounds, $cores cores shared by all nodes"
printf '%-34s %5s %10s %12s   %s\n' hosts ranks "render s" "composite s" "when, load"
for round in $(seq "$rounds"); do
  for layout in node1:1 node1:1,node2:1 node1:2,node2:2 node1:1,node2:1,node3:1,node4:1; do
    ranks=0
    IFS=, read -ra slots <<< "$layout"
    for s in "${slots[@]}"; do ranks=$((ranks + ${s#*:})); done
    when="$(date -u +%T), $(cut -d' ' -f1-3 /proc/loadavg)"
    out=$(mpirun "${mpirun_args[@]}" --host "$layout" -np "$ranks" "$render" "$job" -o "$work/frame-$ranks.png" \
      --threads 1 2>&1 | grep -v setpgid) || { echo "$out" >&2; exit 1; }
    r=$(awk '$1 == "render" && $2 ~ /^[0-9.]+$/ {print $2}' <<< "$out")
    c=$(awk '$1 == "composite" && $2 ~ /^[0-9.]+$/ {print $2}' <<< "$out")
    printf '%-34s %5d %10s %12s   %s\n' "$layout" "$ranks" "$r" "$c" "$when" | tee -a "$work/runs.txt"
  done
done
echo
echo "medians; model render = one rank's render / min(P, $cores) x the busiest share ($busiest2 at P = 2, $busiest4 at P = 4)"
printf '%-34s %5s %10s %12s %12s %8s\n' hosts ranks "render s" "model s" "composite s" "model/meas"
awk -v cores="$cores" -v b2="$busiest2" -v b4="$busiest4" '
  function median(list,   n, a, i, j, t) {
    n = split(list, a, " ")
    for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i]) { t = a[i]; a[i] = a[j]; a[j] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  { if (!($1 in r)) order[++n] = $1; r[$1] = r[$1] " " $3; c[$1] = c[$1] " " $4; p[$1] = $2 }
  END {
    one = median(r[order[1]])
    for (i = 1; i <= n; i++) {
      k = order[i]; m = median(r[k]); P = p[k]
      model = P == 1 ? one : one / (P < cores ? P : cores) * (P >= 4 ? b4 : b2)
      printf "%-34s %5d %10.2f %12.2f %12.2f %8.2f\n", k, P, m, model, median(c[k]), model / m
    }
  }' "$work/runs.txt"
