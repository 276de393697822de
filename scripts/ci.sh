#!/usr/bin/env bash
# The full CI sequence (see .ci/run). Each stage prints a banner; build trees live in build-ci-*.
set -euo pipefail
cd "$(dirname "$0")/.."
stage() { printf '\n==== %s ====\n' "$*"; }

bash scripts/install_deps.sh --cross

# The g++ stage (.ci/run) built everything: tools, benchmarks, the header check. clang++ rebuilds
# the library and the test suites (the tools' own tests skip here; they ran under g++ and run
# again under the sanitizers).
stage "clang++ -Werror: library + test suites"
CXX=clang++ LIDARLOC_UNITY=1 LIDARLOC_EXTRA_CMAKE="-DLIDARLOC_BUILD_BENCHMARKS=OFF -DLIDARLOC_BUILD_EXAMPLES=OFF -DLIDARLOC_HEADER_CHECK=OFF" \
  bash scripts/test.sh build-ci-clang

# clang++ for the sanitizers: its ASan+UBSan build compiles in half the time of g++'s (22 s vs
# 47 s CPU for one test file at -O1) and its UBSan checks are at least as strict.
stage "clang++ AddressSanitizer + UndefinedBehaviorSanitizer: build + all tests (tools included)"
CXX=clang++ LIDARLOC_UNITY=1 LIDARLOC_SANITIZE=1 LIDARLOC_EXTRA_CMAKE="-DLIDARLOC_HEADER_CHECK=OFF" bash scripts/test.sh build-ci-asan

# Packaging and firmware are mostly single-file compiles one after another (one core busy most of
# the time): they run side by side; the packaging log is printed when both are done.
pkg_pid=""
if [ -x scripts/ci_packaging.sh ]; then
  pkg_log=$(mktemp)
  bash scripts/ci_packaging.sh >"$pkg_log" 2>&1 &
  pkg_pid=$!
fi
fw_status=0
if [ -x scripts/ci_firmware.sh ]; then
  stage "firmware: Cortex-M4F and aarch64 cross builds, aarch64 tests under qemu-user"
  bash scripts/ci_firmware.sh || fw_status=$?
fi
if [ -n "$pkg_pid" ]; then
  pkg_status=0
  wait "$pkg_pid" || pkg_status=$?
  stage "packaging: find_package, add_subdirectory, vendored headers (ran beside the firmware stage)"
  cat "$pkg_log"
  rm -f "$pkg_log"
  if [ "$pkg_status" != 0 ]; then echo "packaging FAILED (exit $pkg_status)"; exit "$pkg_status"; fi
fi
if [ "$fw_status" != 0 ]; then echo "firmware FAILED (exit $fw_status)"; exit "$fw_status"; fi
stage "CI passed"
