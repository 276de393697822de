#!/usr/bin/env bash
# Runs the bag fuzz targets (containers and decoders) for a bounded time each, on a clang++
# libFuzzer build, and fails on any crash, sanitizer report, leak or timeout.
#   scripts/fuzz_bags.sh [SECONDS_PER_TARGET=60] [BUILD_DIR=build-fuzz]
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-60}
build=${2:-build-fuzz}
CXX=clang++ cmake -S . -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release -DLIDARLOC_BUILD_BENCHMARKS=OFF \
  -DLIDARLOC_BUILD_EXAMPLES=OFF -DLIDARLOC_HEADER_CHECK=OFF >/dev/null
targets=(fuzz_bag_ros1 fuzz_bag_mcap fuzz_bag_sqlite fuzz_bag_messages)
cmake --build "$build" -j2 --target "${targets[@]}"
for t in "${targets[@]}"; do
  corpus="$build/tests/fuzz/bag_${t#fuzz_bag_}_seeds"
  mkdir -p "$corpus"
  echo "== $t: ${secs}s"
  "$build/bin/$t" -max_total_time="$secs" -max_len=65536 -timeout=10 -rss_limit_mb=2048 \
    -artifact_prefix="$build/" "$corpus" 2>&1 | tail -1
done
echo "fuzz_bags.sh: no crash in ${#targets[@]} targets"
