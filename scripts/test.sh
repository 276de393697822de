#!/usr/bin/env bash
# Builds lidarloc with warnings as errors and runs the whole test suite.
#   scripts/test.sh [BUILD_DIR]     (default: build)
# Environment: CXX selects the compiler; LIDARLOC_SANITIZE=1 builds with ASan + UBSan;
# LIDARLOC_UNITY=0 builds the test files one by one (default 1: unity batches);
# LIDARLOC_EXTRA_CMAKE adds cache options (CI uses it to skip work another stage already does).
set -euo pipefail
cd "$(dirname "$0")/.."
dir=${1:-build}
# Unity batches of the test files by default (CMakeLists.txt, LIDARLOC_UNITY_BUILD): the suite is
# built three times in CI and batching roughly halves each build (measured: 77 s instead of 132 s
# CPU for the geometry suite under ASan). LIDARLOC_UNITY=0 checks the files one by one.
extra=()
[ "${LIDARLOC_UNITY:-1}" = 1 ] && extra+=(-DLIDARLOC_UNITY_BUILD=ON)
if [ "${LIDARLOC_SANITIZE:-0}" = 1 ]; then
  # -O1 -g1 (line tables only): a third of the compile time of -O2 -g under the sanitizers (measured:
  # 50 s vs 139 s CPU for one test file), still fast enough to run. Function names (from the
  # line tables) stay in the reports. Assertions stay ON (no NDEBUG): LIDARLOC_ASSERT and Eigen's
  # bounds checks run under the sanitizers too.
  flags="-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer"
  # GCC's -Wmaybe-uninitialized gives false positives under the sanitizers (std::function).
  case "${CXX:-c++}" in *clang*) ;; *) flags+=" -Wno-maybe-uninitialized" ;; esac
  extra+=(-DCMAKE_BUILD_TYPE=Sanitize "-DCMAKE_CXX_FLAGS_SANITIZE=-O1 -g1" "-DCMAKE_CXX_FLAGS=$flags"
          -DLIDARLOC_BUILD_BENCHMARKS=OFF)
fi
read -r -a more <<< "${LIDARLOC_EXTRA_CMAKE:-}"
# Ninja for a new build tree when it is installed (install_deps.sh installs it): it starts a
# target's compiles before the libraries it links are done and has less per-target overhead than
# make. An existing tree keeps its generator (CMake refuses to switch).
gen=()
if [ ! -f "$dir/CMakeCache.txt" ] && command -v ninja >/dev/null 2>&1; then gen=(-G Ninja); fi
cmake -S . -B "$dir" "${gen[@]}" -DLIDARLOC_WERROR=ON "${extra[@]}" "${more[@]}" >/dev/null
cmake --build "$dir" -j"$(nproc)"
ctest --test-dir "$dir" --output-on-failure -j"$(nproc)"
