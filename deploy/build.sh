#!/usr/bin/env bash
# Configures and builds volfarm (Release preset, build/release) after
# installing the dependencies. Idempotent; -j2 because the heavy OpenVDB and
# Embree translation units take ~640 MB each.
set -euo pipefail
cd "$(dirname "$0")/.."
bash deploy/install-deps.sh
cmake --preset release >/dev/null
cmake --build --preset release -j2 "$@"
