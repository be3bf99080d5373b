#!/usr/bin/env bash
# The CTest fixture around deploy/slurm/local-cluster.sh, for the cluster in
# $VOLFARM_SLURM_DIR:
#   cluster_fixture.sh up [local-cluster.sh up options]    cluster_fixture.sh down
# As root, with Slurm and Linux namespaces here, the cluster must come up (or
# the tests that need it fail). Otherwise it writes the reason into
# $VOLFARM_SLURM_DIR.skip and succeeds: the tests skip and say why.
set -euo pipefail
dir=$VOLFARM_SLURM_DIR
skip=$dir.skip
script=$VOLFARM_SOURCE_DIR/deploy/slurm/local-cluster.sh
cmd=${1:-}
[ $# -eq 0 ] || shift
rm -f "$skip"
case $cmd in
  down) exec bash "$script" down ;;
  up) ;;
  *) echo "usage: $0 up [options] | down" >&2; exit 2 ;;
esac
why=""
if [ "$(id -u)" -ne 0 ]; then
  why="not root"
elif ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  why="no slurm-wlm and munge here (deploy/install-deps.sh)"
elif [[ " $* " == *" --nodes "* ]] && ! unshare -nuimp --fork --mount-proc true 2>/dev/null; then
  why="cannot make Linux namespaces here (unshare -nuimp failed)"
fi
if [ -n "$why" ]; then
  mkdir -p "$(dirname "$skip")"
  echo "$why" > "$skip"
  echo "cluster fixture: $why: the tests that need the cluster in $dir skip"
  exit 0
fi
exec bash "$script" up "$@"
