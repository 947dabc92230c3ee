#!/usr/bin/env bash
# Installs every Debian package iaplan needs to build, test and plot. Idempotent.
# Usage: sudo scripts/setup.sh   (runs apt-get as root; set IAPLAN_SKIP_SETUP=1 to skip entirely)
set -euo pipefail

if [ "${IAPLAN_SKIP_SETUP:-0}" = "1" ]; then
  echo "setup: IAPLAN_SKIP_SETUP=1, skipping package installation" >&2
  exit 0
fi

packages=(
  build-essential cmake ninja-build pkg-config git
  clang-format clang-tidy
  clang-14 libclang-rt-14-dev llvm-14
  sumo sumo-tools
  libeigen3-dev libnlopt-cxx-dev coinor-libipopt-dev
  libcli11-dev libgtest-dev libgmock-dev libbenchmark-dev libyaml-cpp-dev nlohmann-json3-dev
  libtorch-dev libopenblas0-pthread zlib1g-dev
  python3-matplotlib python3-numpy python3-pandas
  xvfb
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ "${#missing[@]}" -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages already installed" >&2
  exit 0
fi

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "setup: installing ${missing[*]}" >&2
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
