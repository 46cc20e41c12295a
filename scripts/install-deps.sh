#!/usr/bin/env bash
# Installs every build and run dependency of PowderBed from Debian 12 packages.
# Idempotent: packages already present are skipped; apt-get runs only when something is missing.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libeigen3-dev libyaml-cpp-dev libhdf5-dev libnlopt-cxx-dev libnlopt-dev
  libgtest-dev libcli11-dev nlohmann-json3-dev libomp-dev
  python3 python3-matplotlib python3-h5py python3-numpy
  libopenmpi-dev openmpi-bin python3-yaml
)
# Optional extras for the LIGGGHTS side-by-side benchmark (bench/liggghts); not needed to build or test.
if [ "${POWDERBED_WITH_LIGGGHTS:-0}" = "1" ]; then
  packages+=(liggghts)
fi
# Optional: ParaView's pvbatch and Xvfb for scripts/check_paraview.py (the .xmf files in ParaView's
# own readers); not needed to build or test.
if [ "${POWDERBED_WITH_PARAVIEW:-0}" = "1" ]; then
  packages+=(paraview xvfb)
fi

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
