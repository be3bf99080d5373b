#!/bin/bash
# Many farm jobs as one Slurm job array: line i of LIST ("JOB.xml OUT") is
# array task i, each on its own allocation.
#
#   n=$(grep -c . jobs.txt)
#   sbatch --array=1-$n deploy/slurm/render-array.sbatch jobs.txt
#   sbatch --array=1-$n%4 -n 8 deploy/slurm/render-array.sbatch jobs.txt   # at most 4 at once, 8 ranks each
#
# Blank lines and lines starting with '#' are not counted. Everything else is
# as in render.sbatch.
#SBATCH --job-name=volfarm-array
#SBATCH --ntasks=2
#SBATCH --output=volfarm-array-%A_%a.log
set -euo pipefail

[ $# -eq 1 ] || { echo "usage: sbatch --array=1-N render-array.sbatch LIST" >&2; exit 2; }
[ -n "${SLURM_ARRAY_TASK_ID:-}" ] || { echo "render-array.sbatch: submit it with --array=1-N" >&2; exit 2; }
line=$(grep -v -e '^[[:space:]]*$' -e '^[[:space:]]*#' "$1" | sed -n "${SLURM_ARRAY_TASK_ID}p")
[ -n "$line" ] || { echo "render-array.sbatch: $1 has no job $SLURM_ARRAY_TASK_ID" >&2; exit 2; }
read -r job out <<<"$line"
[ -n "$job" ] && [ -n "$out" ] || { echo "render-array.sbatch: line '$line' is not 'JOB.xml OUT'" >&2; exit 2; }

render=${FARM_RENDER:-$(command -v farm-render || echo build/release/worker/farm-render)}
[ -x "$render" ] || { echo "render-array.sbatch: no farm-render ($render); set FARM_RENDER" >&2; exit 2; }
threads=${SLURM_CPUS_PER_TASK:-1}
echo "render-array.sbatch: task $SLURM_ARRAY_TASK_ID: $job -> $out on ${SLURM_NTASKS:-1} ranks x $threads threads"
exec srun --mpi=pmix "$render" "$job" -o "$out" --threads "$threads"
