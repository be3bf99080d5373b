#!/usr/bin/env bash
# Builds everything and runs every test (unit, multi-rank, CLI) under CTest,
# then a bounded run of every fuzz target.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
ctest --preset release -j2
# The libFuzzer targets (fuzz/README.md): built with clang-15 in build/fuzz,
# each run for about 60 s over its seeds; a crash, leak or hang fails the run.
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
ctest --preset fuzz
