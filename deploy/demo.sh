#!/usr/bin/env bash
# The main job on a built-in dataset: installs what is missing, builds, and
# renders the Taylor-Green tour (examples/taylor-green-tour.xml) on 2 MPI ranks
# into out/taylor-green-tour.mkv, then a still of each built-in dataset.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh --target farm-render farm-convert farm-recolor
# OpenMPI refuses root unless told; CI and containers run as root.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
mkdir -p out
mpirun -np 2 build/release/worker/farm-render examples/taylor-green-tour.xml -o out/taylor-green-tour.mkv
for still in marschner-lobb sphere-shells; do
  [ -f "examples/$still.xml" ] && build/release/worker/farm-render "examples/$still.xml" -o "out/$still.png" --log-level warn
done
echo "demo: wrote out/taylor-green-tour.mkv and stills in out/"
