#!/usr/bin/env bash
# Installs what lidarloc needs on Debian 12. Idempotent: packages already present are skipped.
#   scripts/install_deps.sh            core build + tests + benchmarks (+ OpenCV for the optional
#                                      flange image front end, so CI builds and tests it)
#   scripts/install_deps.sh --cross    also the Cortex-M4F / aarch64 cross toolchains and qemu-user
#   scripts/install_deps.sh --optional also PCL (side-by-side benchmarks)
#   scripts/install_deps.sh --bags     also the writers of the bag fixtures (python3-rosbag, Fast CDR,
#                                      node + the npm packages of scripts/bag_fixtures, installed
#                                      into that folder only)
set -euo pipefail
pkgs=(cmake g++ make ninja-build python3 libeigen3-dev libnanoflann-dev catch2 libbenchmark-dev nlohmann-json3-dev libopencv-dev
      liblz4-dev libbz2-dev libzstd-dev libsqlite3-dev)
for arg in "$@"; do
  case "$arg" in
    --cross) pkgs+=(clang gcc-arm-none-eabi libstdc++-arm-none-eabi-newlib g++-aarch64-linux-gnu qemu-user libclang-rt-14-dev) ;;
    --optional) pkgs+=(libpcl-dev) ;;
    --bags) pkgs+=(python3-rosbag python3-sensor-msgs python3-nav-msgs python3-tf2-msgs libfastcdr-dev sqlite3 nodejs); bags=1
      command -v npm >/dev/null || pkgs+=(npm) ;;  # nodesource nodejs ships npm itself
    *) echo "install_deps.sh: unknown option '$arg'" >&2; exit 2 ;;
  esac
done
bag_npm() {
  if [ "${bags:-0}" = 1 ] && [ ! -d "$(dirname "$0")/bag_fixtures/node_modules" ]; then
    (cd "$(dirname "$0")/bag_fixtures" && npm install --no-audit --no-fund)
  fi
}
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps.sh: all ${#pkgs[@]} packages present"
  bag_npm
  exit 0
fi
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
bag_npm
