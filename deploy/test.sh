#!/usr/bin/env bash
# Builds everything and runs every test (unit, multi-rank, CLI, the installed
# tree) under CTest, then the Debian package's test, then a bounded run of
# every fuzz target.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/build.sh
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
ctest --preset release -j2
# The Debian package as a user gets it: cpack, apt-get install, the installed
# tools run from /usr alone, apt-get purge, nothing left behind. System-wide,
# so after ctest, one at a time (deploy/package-test.sh).
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
$SUDO bash deploy/package-test.sh build/release
# The libFuzzer targets (fuzz/README.md): built with clang-15 in build/fuzz,
# each run for about 60 s over its seeds; a crash, leak or hang fails the run.
cmake --preset fuzz >/dev/null
cmake --build --preset fuzz
ctest --preset fuzz
