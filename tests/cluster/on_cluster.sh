#!/usr/bin/env bash
# Runs an MPI program on the simulated nodes of the cluster in $VOLFARM_SLURM_DIR:
#   on_cluster.sh HOSTS PROGRAM [ARGS...]      HOSTS as mpirun's --host: node1:2,node2:2
# One rank per slot. TMPDIR is a folder every node sees (the nodes' /tmp is
# their own), removed afterwards. Exits 77 (CTest's SKIP_RETURN_CODE) with the
# reason when the cluster could not be made on this machine (cluster_fixture.sh).
set -euo pipefail
hosts=$1
shift
if [ -f "$VOLFARM_SLURM_DIR.skip" ]; then
  echo "skipped: no simulated cluster here: $(cat "$VOLFARM_SLURM_DIR.skip")"
  exit 77
fi
script=$VOLFARM_SOURCE_DIR/deploy/slurm/local-cluster.sh
ranks=0
IFS=, read -ra slots <<< "$hosts"
for s in "${slots[@]}"; do ranks=$((ranks + ${s#*:})); done
scratch=$(mktemp -d "$VOLFARM_SLURM_DIR/scratch.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
# shellcheck disable=SC2046
mpirun $(bash "$script" mpirun-args --no-host) -x TMPDIR="$scratch" --host "$hosts" -np "$ranks" "$@"
