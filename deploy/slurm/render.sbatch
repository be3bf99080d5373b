#!/bin/bash
# One farm job as one Slurm batch job: the whole job on the allocation's ranks.
#
#   sbatch deploy/slurm/render.sbatch JOB.xml OUT            # 2 ranks
#   sbatch -n 16 -c 4 deploy/slurm/render.sbatch JOB.xml OUT  # 16 ranks, 4 threads each
#
# OUT is an image, a video (.mkv) or a folder for sample images, as for
# farm-render. Relative paths are from the job's folder (sbatch --chdir, else
# the folder sbatch ran in).
# farm-render is $FARM_RENDER, else the one in PATH, else build/release/worker/
# of that folder. Ranks start with srun --mpi=pmix (Debian's OpenMPI speaks
# PMIx); VOLFARM_LAUNCH=mpirun uses mpirun inside the allocation instead.
#SBATCH --job-name=volfarm-render
#SBATCH --ntasks=2
#SBATCH --output=volfarm-render-%j.log
set -euo pipefail

[ $# -eq 2 ] || { echo "usage: sbatch render.sbatch JOB.xml OUT" >&2; exit 2; }
job=$1
out=$2

render=${FARM_RENDER:-$(command -v farm-render || echo build/release/worker/farm-render)}
[ -x "$render" ] || { echo "render.sbatch: no farm-render ($render); set FARM_RENDER" >&2; exit 2; }
threads=${SLURM_CPUS_PER_TASK:-1}

echo "render.sbatch: $job -> $out on ${SLURM_NTASKS:-1} ranks x $threads threads, nodes ${SLURM_JOB_NODELIST:-?} (job ${SLURM_JOB_ID:-?})"
if [ "${VOLFARM_LAUNCH:-srun}" = mpirun ]; then
  export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  exec mpirun --bind-to none -np "${SLURM_NTASKS:-1}" "$render" "$job" -o "$out" --threads "$threads"
fi
exec srun --mpi=pmix "$render" "$job" -o "$out" --threads "$threads"
