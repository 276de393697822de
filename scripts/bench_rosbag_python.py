#!/usr/bin/python3
"""Times Debian's python3-rosbag iterating (and deserializing) every /base_scan LaserScan of
lgfloor2.bag, the baseline of bench_bag's BM_LgfloorLaserScans (docs/benchmarks.md, "## bag").

usage: /usr/bin/python3 scripts/bench_rosbag_python.py [BAG] [REPEATS]
Prints one JSON object: messages, best and median seconds per pass (open excluded), CPU seconds.
"""
import json
import statistics
import sys
import time

import rosbag

path = sys.argv[1] if len(sys.argv) > 1 else "../shared/data/socspioneer-lgfloor/lgfloor2.bag"
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
bag = rosbag.Bag(path)
times, cpus, n = [], [], 0
for _ in range(repeats):
    t0, c0 = time.perf_counter(), time.process_time()
    n = 0
    for _topic, msg, _t in bag.read_messages(topics=["/base_scan"]):
        n += 1 if len(msg.ranges) >= 0 else 0  # touch the deserialized ranges
    times.append(time.perf_counter() - t0)
    cpus.append(time.process_time() - c0)
print(json.dumps({"bag": path, "messages": n, "best_s": min(times), "median_s": statistics.median(times),
                  "best_cpu_s": min(cpus)}))
