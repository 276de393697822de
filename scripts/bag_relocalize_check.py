#!/usr/bin/python3
"""relocalize --track --bag on the whole lgfloor2.bag against --requests built from the extracted files.

usage: scripts/bag_relocalize_check.py BIN_DIR [DATA_DIR]     (BIN_DIR: build/bin; DATA_DIR: ../shared/data)

The extracted files are bag_export's: /base_scan -> scans.jsonl, /tf -> poses.txt (odom -> base_link,
6 decimals). Each request is a scans.jsonl line with the bag's laser mount (0.135, 0, 0) and the
odometry interpolated at the scan's stamp between the poses.txt samples around it (none outside
them) -- what the transform buffer's lookup does for --bag. Both runs' lines are compared: status
(found, tracker, reason, stage) and pose. When Debian's python3-rosbag is importable, the requests
are also built from the bag's /tf at full precision (no 6-decimal rounding) and compared line by
line. Prints one JSON object. The fast version of this check is a tool test
(tests/tools/test_bag_inputs.cpp: the first 156 scans). Standard library only (rosbag optional).
"""
import json, math, os, subprocess, sys, tempfile

MOUNT = ', "laser_pose": [0.135, 0, 0]'


def interpolate(samples, t):
    """samples: [(t, x, y, yaw)] sorted; the pose at t, or None outside them."""
    if not samples or t < samples[0][0] or t > samples[-1][0]:
        return None
    lo, hi = 0, len(samples) - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if samples[mid][0] <= t:
            lo = mid
        else:
            hi = mid
    a, b = samples[lo], samples[hi]
    s = (t - a[0]) / (b[0] - a[0]) if b[0] > a[0] else 0.0
    yaw = math.remainder(a[3] + s * math.remainder(b[3] - a[3], 2 * math.pi), 2 * math.pi)
    return a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2]), yaw


def write_requests(path, scan_lines, stamps, samples, fmt):
    with open(path, "w") as out:
        for line, t in zip(scan_lines, stamps):
            o = interpolate(samples, t)
            odom = "" if o is None else ', "odom": [' + ", ".join(fmt % v for v in o) + "]"
            out.write('{"scan": ' + line.rstrip("\n") + MOUNT + odom + "}\n")


def run(bin_dir, args):
    r = subprocess.run([os.path.join(bin_dir, "relocalize")] + args, capture_output=True, text=True, check=True)
    lines = [json.loads(l) for l in r.stdout.splitlines()]
    for j in lines:
        for k in ("ms", "message", "stamp"):
            j.pop(k, None)
    return lines


def compare(a, b):
    status = sum(all(x.get(k) == y.get(k) for k in ("found", "tracker", "reason", "stage")) for x, y in zip(a, b))
    d = sorted(math.hypot(x["x"] - y["x"], x["y"] - y["y"]) for x, y in zip(a, b) if x["found"] and y["found"])
    yaw = max([abs(math.remainder(x["yaw"] - y["yaw"], 2 * math.pi)) for x, y in zip(a, b) if x["found"] and y["found"]] + [0])
    return {"lines": len(a), "same_status": status, "identical_lines": sum(x == y for x, y in zip(a, b)),
            "found": sum(x["found"] for x in a), "found_files": sum(y["found"] for y in b),
            "pose_diff_median_m": d[len(d) // 2] if d else 0, "pose_diff_p99_m": d[int(0.99 * len(d))] if d else 0,
            "pose_diff_max_m": d[-1] if d else 0, "yaw_diff_max_rad": yaw}


def main():
    if len(sys.argv) < 2:
        print(__doc__)
        sys.exit(2)
    bin_dir = sys.argv[1]
    data = sys.argv[2] if len(sys.argv) > 2 else os.path.join(os.path.dirname(__file__), "..", "..", "shared", "data")
    bag = os.path.join(data, "socspioneer-lgfloor", "lgfloor2.bag")
    yaml = os.path.join(data, "socspioneer-lgfloor", "lgfloor.yaml")
    with tempfile.TemporaryDirectory() as tmp:
        for topic, sub in (("/base_scan", "scan"), ("/tf", "tf")):
            subprocess.run([os.path.join(bin_dir, "bag_export"), bag, "--topic", topic, "--out", os.path.join(tmp, sub)],
                           check=True, capture_output=True)
        scan_lines = open(os.path.join(tmp, "scan", "scans.jsonl")).readlines()
        stamps = [json.loads(l)["stamp"] for l in scan_lines]
        poses = [tuple(map(float, l.split())) for l in open(os.path.join(tmp, "tf", "poses.txt")) if not l.startswith("#")]
        write_requests(os.path.join(tmp, "req.jsonl"), scan_lines, stamps, poses, "%.9f")
        from_bag = run(bin_dir, ["--map", yaml, "--track", "--bag", bag])
        from_files = run(bin_dir, ["--map", yaml, "--track", "--requests", os.path.join(tmp, "req.jsonl")])
        result = {"bag": bag, "vs_bag_export_files": compare(from_bag, from_files)}
        try:
            import rosbag  # Debian's python3-rosbag: the bag's /tf at full precision
        except ImportError:
            rosbag = None
        if rosbag is not None:
            full, scan_ns = [], []
            with rosbag.Bag(bag) as b:
                for _, msg, _ in b.read_messages(topics=["/tf"]):
                    for tr in msg.transforms:
                        if tr.header.frame_id.lstrip("/") == "odom" and tr.child_frame_id.lstrip("/") == "base_link":
                            q = tr.transform.rotation
                            yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
                            full.append((tr.header.stamp.to_nsec(), tr.transform.translation.x, tr.transform.translation.y, yaw))
                for _, msg, _ in b.read_messages(topics=["/base_scan"]):
                    scan_ns.append(msg.header.stamp.to_nsec())
            full.sort()
            write_requests(os.path.join(tmp, "req_full.jsonl"), scan_lines, scan_ns, full, "%r")
            from_full = run(bin_dir, ["--map", yaml, "--track", "--requests", os.path.join(tmp, "req_full.jsonl")])
            result["vs_full_precision_tf"] = compare(from_bag, from_full)
    print(json.dumps(result, indent=1))


main()
