#!/usr/bin/env bash
# Installs the Debian 12 packages magmas needs (listed below; README, Quick start). Idempotent:
# does nothing when all are installed. Works as root, or as a user with sudo.
set -euo pipefail
PACKAGES=(libeigen3-dev coinor-libipopt-dev libceres-dev libnlopt-cxx-dev libfftw3-dev
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev libgtest-dev libgmock-dev libbenchmark-dev
  libboost-math-dev pkgconf cmake g++ gnuplot-nox ccache
  clang libclang-rt-14-dev
  chromium
  libopenmpi-dev openmpi-bin
  libslicot-dev
  pybind11-dev python3-dev python3-numpy python3-pytest python3-matplotlib)
missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#PACKAGES[@]} Debian packages are installed" >&2
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root or sudo to install: ${missing[*]}" >&2; exit 1; }
  SUDO="sudo"
fi
echo "setup: installing ${missing[*]}" >&2
$SUDO apt-get update -q
$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}"
