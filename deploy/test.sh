#!/usr/bin/env bash
# Builds everything and runs every test (unit, multi-rank, CLI) under CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
ctest --preset release -j2
