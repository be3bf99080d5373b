#!/usr/bin/env bash
# The CTest fixture around deploy/slurm/local-cluster.sh: as root with Slurm
# installed it must come up (or the Slurm tests fail); otherwise it says why
# the tests will skip, and succeeds.
set -euo pipefail
if [ "$(id -u)" -ne 0 ] || ! command -v slurmctld >/dev/null; then
  echo "slurm fixture: not root or no slurm-wlm here: the Slurm tests skip"
  exit 0
fi
exec bash "$VOLFARM_SOURCE_DIR/deploy/slurm/local-cluster.sh" "$1"
