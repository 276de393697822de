#!/usr/bin/env bash
# Regenerates the committed bag fixtures of tests/bag/data with the real writers: Debian's
# python3-rosbag (ROS 1), Fast CDR + sqlite3 (ROS 2 sqlite3) and @mcap/core with Foxglove's ROS
# serializers (MCAP; npm packages installed into this folder by scripts/install_deps.sh --bags).
#   scripts/bag_fixtures/make_fixtures.sh [OUT_DIR]      (default tests/bag/data)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$here/../../tests/bag/data}
mkdir -p "$out"
/usr/bin/python3 "$here/make_ros1.py" "$out"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
g++ -std=c++17 -O1 "$here/make_ros2_sqlite.cpp" -lfastcdr -lsqlite3 -lzstd -o "$tmp/make_ros2_sqlite"
"$tmp/make_ros2_sqlite" "$out"
[ -d "$here/node_modules" ] || (cd "$here" && npm install --no-audit --no-fund)
node "$here/make_mcap.mjs" "$out"
echo "make_fixtures.sh: fixtures written to $out"
