#!/usr/bin/env bash
# Installs every dependency of optivol from Debian 12's packages (run as root).
# Quick when everything is already there.
set -euo pipefail
PKGS=(cmake ninja-build g++ pkg-config
      libtbb-dev zlib1g-dev libpng-dev nlohmann-json3-dev libcli11-dev
      libopenexr-dev libvtk9-dev libgdcm-dev libnanovdb-dev libopenvdb-dev libboost-iostreams-dev
      libgtest-dev libbenchmark-dev clang-format clang libclang-rt-14-dev
      python3 python3-vtk9 python3-numpy python3-meshio python3-nibabel teem-apps python3-pydicom python3-h5py python3-netcdf4 dcmtk libgdcm-tools vtk-dicom-tools python3-openvdb xvfb)
missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
