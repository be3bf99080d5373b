#!/usr/bin/env bash
# Installs every build and run dependency of volfarm from Debian 12 packages.
# Idempotent: packages already present are skipped, apt-get runs only when needed.
set -euo pipefail

PACKAGES=(
  build-essential cmake pkg-config ninja-build
  libopenmpi-dev openmpi-bin
  libembree-dev
  libopenvdb-dev libboost-iostreams-dev
  libtbb-dev
  libturbojpeg0-dev libjpeg62-turbo-dev libpng-dev zlib1g-dev
  libavcodec-dev libavformat-dev libavutil-dev libswscale-dev libx264-dev
  libzmq3-dev cppzmq-dev libsodium-dev
  libprotobuf-dev protobuf-compiler
  libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev
  libpugixml-dev libcli11-dev libsqlite3-dev
  libfreetype-dev fonts-dejavu-core libxml2-utils
  libhwy-dev
  nlohmann-json3-dev libcpp-httplib-dev
  chromium chromium-driver python3-selenium
  ffmpeg
  slurm-wlm munge
  gnuplot-nox
  help2man
  insighttoolkit5-examples libvolpack1-dev
  clang-15 libfuzzer-15-dev llvm-15
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
