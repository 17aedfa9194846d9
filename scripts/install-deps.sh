#!/usr/bin/env bash
# Installs the Debian 12 packages the engine needs, only those that are missing.
# Run as root (or with sudo available). Safe to run again.
set -euo pipefail
pkgs=(build-essential cmake libbullet-dev libeigen3-dev libfcl-dev catch2 libomp-dev
      libtinyobjloader-dev nlohmann-json3-dev pkgconf python3 python3-matplotlib python3-numpy
      python3-dev pybind11-dev python3-pybind11 python3-pytest libhdf5-dev
      libopenmpi-dev openmpi-bin
      clang libclang-rt-14-dev)
# clang and its runtimes (libclang-rt-14-dev: libFuzzer, ASan, UBSan for Debian's clang 14) are
# for the sanitizer and fuzzing stage (scripts/sanitize.sh); libomp-dev is clang's OpenMP.
# OpenMPI: the MPI domain decomposition (SPHFSI_MPI, docs/SCALE_OUT.md).
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all packages present"
  exit 0
fi
echo "install-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -eq 0 ] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
