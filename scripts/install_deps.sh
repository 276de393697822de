#!/usr/bin/env bash
# Installs what lidarloc needs on Debian 12. Idempotent: packages already present are skipped.
#   scripts/install_deps.sh            core build + tests + benchmarks (+ OpenCV for the optional
#                                      flange image front end, so CI builds and tests it)
#   scripts/install_deps.sh --cross    also the Cortex-M4F / aarch64 cross toolchains and qemu-user
#   scripts/install_deps.sh --optional also PCL (side-by-side benchmarks)
set -euo pipefail
pkgs=(cmake g++ make ninja-build python3 libeigen3-dev libnanoflann-dev catch2 libbenchmark-dev nlohmann-json3-dev libopencv-dev)
for arg in "$@"; do
  case "$arg" in
    --cross) pkgs+=(clang gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib g++-aarch64-linux-gnu qemu-user libclang-rt-14-dev) ;;
    --optional) pkgs+=(libpcl-dev) ;;
    *) echo "install_deps.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps.sh: all ${#pkgs[@]} packages present"
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
