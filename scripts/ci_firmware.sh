#!/usr/bin/env bash
# Firmware proof (foundation issue):
#  1. the core with float compiles and links for a Cortex-M4F without exceptions or RTTI;
#  2. the same translation unit for aarch64;
#  3. the core test suite cross-built for aarch64 passes under qemu-user.
set -euo pipefail
src=$(cd "$(dirname "$0")/.." && pwd)
work=${LIDARLOC_FIRMWARE_BUILD:-$src/build-ci-aarch64}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
flags=(-std=c++17 -O2 -Wall -Wextra -Werror -Wno-psabi -fno-exceptions -fno-rtti -I"$src/include" -I/usr/include/eigen3)

echo "-- 1. Cortex-M4F (arm-none-eabi-g++ -mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard)"
arm-none-eabi-g++ "${flags[@]}" -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard \
  -DEIGEN_DONT_VECTORIZE -c "$src/tests/firmware/firmware_core.cpp" -o "$tmp/fw_m4.o"
arm-none-eabi-g++ -mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard --specs=nosys.specs \
  -Wl,--entry=lidarloc_firmware_entry -Wl,--gc-sections "$tmp/fw_m4.o" -o "$tmp/fw_m4.elf"
arm-none-eabi-size "$tmp/fw_m4.elf"

echo "-- 2. aarch64 (g++-aarch64-linux-gnu), run under qemu-user"
aarch64-linux-gnu-g++ "${flags[@]}" -DLIDARLOC_FIRMWARE_HOSTED "$src/tests/firmware/firmware_core.cpp" \
  -o "$tmp/fw_a64"
qemu-aarch64 -L /usr/aarch64-linux-gnu "$tmp/fw_a64" && echo "   aarch64 firmware TU runs: ok"

echo "-- 3. core test suites for aarch64 under qemu-user"
# The core: views and types, filters, voxel grid, search, clustering, PCA/planes/RANSAC, the beacon;
# and scan2d, whose PLICP certificates must agree with the search where FMA contraction rounds
# (measured 2026-12-13: unity TU ≈ 25 s CPU to cross-build, 14.5 s under qemu).
core_tests=(core filters search segmentation geometry estimation sensor beacon no_exceptions scan2d)
cmake -S "$src" -B "$work" -DCMAKE_TOOLCHAIN_FILE="$src/cmake/toolchains/aarch64-linux-gnu.cmake" \
  -DLIDARLOC_WERROR=ON -DLIDARLOC_BUILD_BENCHMARKS=OFF -DLIDARLOC_BUILD_EXAMPLES=OFF \
  -DLIDARLOC_HEADER_CHECK=OFF -DLIDARLOC_UNITY_BUILD=ON >/dev/null
targets=()
for t in "${core_tests[@]}"; do targets+=(--target "test_$t"); done
cmake --build "$work" -j"$(nproc)" "${targets[@]}"
regex="^($(IFS='|'; echo "${core_tests[*]}"))\$"
ctest --test-dir "$work" --output-on-failure -R "$regex" -j"$(nproc)"
