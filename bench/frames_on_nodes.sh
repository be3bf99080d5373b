#!/usr/bin/env bash
# Whole frames across simulated nodes (docs/scaling.md): farm-render of one
# still (JOB.xml, default: Marschner-Lobb 256^3 into 1920x1080) on P = 1, 2, 3
# and 4 ranks, one a node, and on 2 nodes x 2 ranks, of a cluster of its own
# (state under build/frame-nodes), ROUNDS times in turn, one render thread a
# rank. From rank 0's statistics: its render time, its wait for the slowest
# rank before compositing (render + that wait: the slowest rank's render), the
# ranks' render imbalance (slowest / mean) and the composite time. Then the
# median of each layout beside the model's render term, with this machine's
# cores as an input (the simulated nodes share them):
#   P <= cores: render1 / P x imbalance (every rank has a core);
#   P >  cores: the ranks share the cores evenly while all run (processor
#               sharing): the slowest rank's share is render1 / P x imbalance,
#               the others' (P - imbalance) / (P - 1) of an even share each,
#               all on `cores` cores until those end, then the slowest alone.
# Both take the work as conserved (render1 over P ranks): a term that falls
# as 1/P. As root.
#
#   bench/frames_on_nodes.sh [BUILD_DIR] [JOB.xml] [ROUNDS]
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
build=${1:-$here/build/release}
job=${2:-}
rounds=${3:-3}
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

echo "farm-render $(basename "$job") on the simulated nodes, --threads 1, $rounds rounds, $cores cores shared by all nodes"
printf '%-34s %5s %9s %9s %10s %10s %12s   %s\n' hosts ranks "render s" "wait s" "slowest s" imbalance "composite s" \
  "when, load"
for round in $(seq "$rounds"); do
  for layout in node1:1 node1:1,node2:1 node1:1,node2:1,node3:1 node1:1,node2:1,node3:1,node4:1 node1:2,node2:2; do
    ranks=0
    IFS=, read -ra slots <<< "$layout"
    for s in "${slots[@]}"; do ranks=$((ranks + ${s#*:})); done
    when="$(date -u +%T), $(cut -d' ' -f1-3 /proc/loadavg)"
    out=$(mpirun "${mpirun_args[@]}" --host "$layout" -np "$ranks" "$render" "$job" -o "$work/frame-$ranks.png" \
      --threads 1 2>&1 | grep -v setpgid) || { echo "$out" >&2; exit 1; }
    r=$(awk '$1 == "render" && $2 ~ /^[0-9.]+$/ {print $2}' <<< "$out")
    c=$(awk '$1 == "composite" && $2 ~ /^[0-9.]+$/ {print $2}' <<< "$out")
    w=$(awk '$1 == "balance" && $2 == "wait" {print $3}' <<< "$out")
    i=$(awk '$1 == "imbalance" && $2 == "mean" {sub(",", "", $3); print $3}' <<< "$out")
    printf '%-34s %5d %9s %9s %10.3f %10s %12s   %s\n' "$layout" "$ranks" "$r" "${w:-0}" "$(echo "$r + ${w:-0}" | bc -l)" \
      "${i:-1}" "$c" "$when" | tee -a "$work/runs.txt"
  done
done
echo
echo "medians; model = the slowest rank's render from the one-rank render, P ranks on $cores cores (above)"
printf '%-34s %5s %9s %10s %10s %9s %9s %12s\n' hosts ranks "render s" "slowest s" imbalance "model s" "model/sl" "composite s"
awk -v cores="$cores" '
  function median(list,   n, a, i, j, t) {
    n = split(list, a, " ")
    for (i = 1; i <= n; i++) for (j = i + 1; j <= n; j++) if (a[j] < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  { if (!($1 in r)) order[++n] = $1; r[$1] = r[$1] " " $3; s[$1] = s[$1] " " $5; b[$1] = b[$1] " " $6
    c[$1] = c[$1] " " $7; p[$1] = $2 }
  END {
    one = median(r[order[1]])
    for (k = 1; k <= n; k++) {
      key = order[k]; P = p[key]; imb = median(b[key]); m = one / P
      if (P <= cores) model = m * imb
      else { a = m * (P - imb) / (P - 1); model = a * P / cores + (m * imb - a) }
      sl = median(s[key])
      printf "%-34s %5d %9.2f %10.2f %10.3f %9.2f %9.2f %12.2f\n", key, P, median(r[key]), sl, imb, model, model / sl,
        median(c[key])
    }
  }' "$work/runs.txt"
