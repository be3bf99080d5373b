#!/usr/bin/env bash
# volfarm's compositing against IceT's (docs/scaling.md, "Against IceT"):
# bench_icet_compositing on one node (2 ranks, 4 oversubscribed) and on
# simulated nodes (2 x 1 and 2 x 2: a cluster of its own under
# BUILD_DIR/icet-nodes, removed at the end), with the column-band partials of
# bench_compositing and with full-frame ones. As root. Output on stdout.
# IceT comes with ParaView (Debian's paraview-dev, about 500 MB with paraview):
# a benchmark-only peer, installed here if missing, not by deploy/install-deps.sh.
#
#   bench/peer/compare_icet.sh [BUILD_DIR] [-- bench_icet_compositing options]
#   e.g. LAYOUTS="np2 node1:1,node2:1" PARTIALS=full bench/peer/compare_icet.sh build/release -- --repeat 10
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
build=$(realpath -m "${1:-$repo/build/release}")
[ $# -eq 0 ] || shift
[ "${1:-}" != -- ] || shift
bench_args=("$@")
[ ${#bench_args[@]} -gt 0 ] || bench_args=(--repeat 20)
if [ ! -f /usr/include/paraview-5.11/vtkicet/src/include/IceT.h ]; then
  echo "compare_icet: installing paraview-dev (IceT's headers)" >&2
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends paraview-dev >/dev/null
fi
bench=$build/bench/bench_icet_compositing
if [ ! -x "$bench" ]; then
  [ -f "$build/CMakeCache.txt" ] || { echo "compare_icet: no build in $build (bash deploy/build.sh first)" >&2; exit 2; }
  cmake "$build" >/dev/null  # finds IceT now
  cmake --build "$build" -j2 --target bench_icet_compositing >&2
fi
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1

layouts=${LAYOUTS:-np2 np4 node1:1,node2:1 node1:2,node2:2}
mpirun_args=()
if [[ $layouts == *node* ]]; then
  export VOLFARM_SLURM_DIR=${VOLFARM_SLURM_DIR:-$build/icet-nodes}
  cluster=$repo/deploy/slurm/local-cluster.sh
  trap 'bash "$cluster" down >/dev/null 2>&1 || true' EXIT
  bash "$cluster" up --nodes 2 --cpus 2 --share "$build" >&2
  read -ra mpirun_args <<< "$(bash "$cluster" mpirun-args --no-host)"
fi

for partials in ${PARTIALS:-bands full}; do
  extra=()
  [ "$partials" = bands ] || extra=(--full-frame)
  for layout in $layouts; do
    echo
    echo "=== $layout, ${partials/bands/column-band} partials ($(date -u +%FT%TZ), load $(cut -d' ' -f1-3 /proc/loadavg))"
    case $layout in
      np*) mpirun --oversubscribe --bind-to none -np "${layout#np}" "$bench" "${extra[@]}" "${bench_args[@]}" ;;
      *)
        ranks=0
        IFS=, read -ra slots <<< "$layout"
        for s in "${slots[@]}"; do ranks=$((ranks + ${s#*:})); done
        mpirun "${mpirun_args[@]}" --host "$layout" -np "$ranks" "$bench" "${extra[@]}" "${bench_args[@]}" 2>&1 |
          grep -v "setpgid" ;;
    esac
  done
done
