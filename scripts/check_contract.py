#!/usr/bin/python3
"""Checks a lidarloc tool's output against its command-line contract (docs/tools.md).

  check_contract.py TOOL OUTPUT_FILE

TOOL: beacon_locate | relocalize | flange_locate | brick_detect | odometry_calibrate |
      lidar_check | bag_info | scan_match | odometry_replay
Checks the shape (keys, types, ranges of angles and counts, the words of a status), not the
accuracy. JSON Lines tools: every non-empty line not starting with '#' is one object; single-object
tools (odometry_calibrate, lidar_check, bag_info): the file is one object. Exits 1 at the first
line that breaks the contract, printing the line number and why; 0 with a count when every line
conforms; 2 for bad arguments. Standard library only. The tool tests run it on every tool's output.
"""
import json
import math
import sys


class Broken(ValueError):
    pass


def need(cond, why):
    if not cond:
        raise Broken(why)


def num(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def count(v):
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


def vec(v, n):
    return isinstance(v, list) and len(v) == n and all(num(x) for x in v)


def text(v):
    return isinstance(v, str) and v != ""


def angle(d, key):
    need(num(d.get(key)), f'"{key}" must be a number')
    need(-math.pi - 1e-6 <= d[key] <= math.pi + 1e-6, f'"{key}" must be in [-pi, pi]')


def ms(d):
    need(num(d.get("ms")) and d["ms"] >= 0, '"ms" must be a non-negative number')


def found_flag(d):
    need(isinstance(d.get("found"), bool), '"found" must be true or false')
    return d["found"]


def not_found(d):
    need(text(d.get("reason")), 'a not-found line needs a non-empty "reason" string')


def beacon(d):
    need(text(d.get("file")), '"file" must be a non-empty string')
    if found_flag(d):
        for k in ("x", "y"):
            need(num(d.get(k)), f'"{k}" must be a number when found')
        angle(d, "yaw")
        need(vec(d.get("covariance"), 9), '"covariance" must be 9 numbers (row-major x, y, yaw)')
        for k in ("left_points", "right_points"):
            if k in d:
                need(count(d[k]), f'"{k}" must be a non-negative integer')
    else:
        not_found(d)
    ms(d)


def candidates(d):
    c = d.get("candidates")
    need(isinstance(c, list), '"candidates" must be a list')
    for e in c:
        need(isinstance(e, dict), "each candidate must be an object")
        for k in ("x", "y", "score"):
            need(num(e.get(k)), f'each candidate needs a numeric "{k}"')
        angle(e, "yaw")


def reloc(d):
    if found_flag(d) is False and "error" in d:
        need(text(d["error"]), '"error" must be a non-empty string')
        return
    ms(d)
    if d["found"]:
        for k in ("x", "y", "score"):
            need(num(d.get(k)), f'"{k}" must be a number when found')
        angle(d, "yaw")
        need(d.get("stage") in ("prior", "spiral", "global"), '"stage" must be prior, spiral or global')
        if "cov" in d:
            need(vec(d["cov"], 3), '"cov" must be [var x, var y, var yaw]')
    else:
        not_found(d)
        if d["reason"] == "ambiguous" or "candidates" in d:
            candidates(d)


def flange(d):
    if found_flag(d):
        need(vec(d.get("center"), 3), '"center" must be [X, Y, Z] (camera frame, m)')
        for k in ("left_px", "right_px"):
            if d.get(k) is not None:
                need(vec(d[k], 2), f'"{k}" must be [u, v] or null')
        if d.get("left_px") and d.get("right_px"):
            need(d["right_px"][0] >= d["left_px"][0], 'the right flange has the larger u')
    else:
        not_found(d)
    ms(d)


def bricks(d):
    p = d.get("pattern")
    if p is not None:
        need(isinstance(p, dict), '"pattern" must be an object or null')
        for k in ("x", "y", "phi"):
            need(num(p.get(k)), f'"pattern.{k}" must be a number')
    piles = d.get("piles", [])
    need(isinstance(piles, list), '"piles" must be a list')
    for q in piles:
        need(isinstance(q, dict), "each pile must be an object")
        need(num(q.get("x")) and num(q.get("y")), 'each pile needs numeric "x" and "y"')
        need(isinstance(q.get("colour", q.get("type")), (str, int)), 'each pile needs a "colour"')


def calib(d):
    for k in ("wheel_diameter_left", "wheel_diameter_right", "wheelbase"):
        need(num(d.get(k)) and d[k] > 0, f'"{k}" must be a positive number')


VERDICTS = ("pass", "insufficient_data", "malformed_packets", "sweep_mismatch", "rate_mismatch",
            "packet_loss", "duplicate_packets", "out_of_order")


def lidar_check(d):
    for k in ("packets", "valid_packets", "malformed_packets", "duplicate_packets", "out_of_order_packets",
              "missing_packets"):
        need(count(d.get(k)), f'"{k}" must be a non-negative integer')
    need(d["valid_packets"] <= d["packets"], '"valid_packets" cannot exceed "packets"')
    need(d.get("verdict") in VERDICTS, '"verdict" must be one of ' + ", ".join(VERDICTS))
    need(isinstance(d.get("ok"), bool), '"ok" must be true or false')
    need(d["ok"] == (d["verdict"] == "pass"), '"ok" is true exactly when the verdict is pass')
    need(isinstance(d.get("reason"), str), '"reason" must be a string')
    need(isinstance(d.get("scans"), list), '"scans" must be a list')
    need(isinstance(d.get("gaps"), list), '"gaps" must be a list')


def bag_info(d):
    need(text(d.get("file")), '"file" must be a non-empty string')
    need(d.get("format") in ("ros1", "ros2_sqlite3", "mcap"), '"format" must be ros1, ros2_sqlite3 or mcap')
    for k in ("start", "end", "duration"):
        need(num(d.get(k)), f'"{k}" must be a number (s)')
    need(d["end"] >= d["start"] and d["duration"] >= 0, 'the time range must not be negative')
    need(count(d.get("messages")), '"messages" must be a non-negative integer')
    need(isinstance(d.get("compression"), list) and all(c in ("none", "bz2", "lz4", "zstd") for c in d["compression"]),
         '"compression" must list none, bz2, lz4 or zstd')
    topics = d.get("topics")
    need(isinstance(topics, list), '"topics" must be a list')
    for t in topics:
        need(text(t.get("name")) and isinstance(t.get("type"), str), 'each topic needs "name" and "type"')
        need(count(t.get("count")), 'each topic needs a non-negative integer "count"')
        need(isinstance(t.get("serialization"), str), 'each topic needs a "serialization" string')
    names = [t["name"] for t in topics]
    need(names == sorted(names), "topics must be sorted by name")
    need(sum(t["count"] for t in topics) == d["messages"], '"messages" must be the sum of the topic counts')


def text4(line):
    f = line.split()
    need(len(f) >= 4, 'each line must be "t x y yaw"')
    try:
        v = [float(x) for x in f[:4]]
    except ValueError:
        raise Broken("non-numeric field")
    need(all(math.isfinite(x) for x in v), "non-finite field")
    need(-math.pi - 1e-6 <= v[3] <= math.pi + 1e-6, "yaw must be in [-pi, pi]")


LINES = {"beacon_locate": beacon, "relocalize": reloc, "flange_locate": flange, "brick_detect": bricks}
OBJECT = {"odometry_calibrate": calib, "lidar_check": lidar_check, "bag_info": bag_info}
TEXT = {"scan_match": text4, "odometry_replay": text4}


def main():
    if len(sys.argv) != 3 or sys.argv[1] not in {**LINES, **OBJECT, **TEXT}:
        print(__doc__)
        sys.exit(2)
    tool, path = sys.argv[1], sys.argv[2]
    try:
        content = open(path, encoding="utf-8").read()
    except (OSError, UnicodeDecodeError) as e:
        print(f"{path}: cannot read: {e}")
        sys.exit(1)
    if tool in OBJECT:
        try:
            d = json.loads(content)
            need(isinstance(d, dict), "the output must be one JSON object")
            OBJECT[tool](d)
        except (Broken, json.JSONDecodeError) as e:
            print(f"{path}: {tool} contract broken: {e}")
            sys.exit(1)
        print(f"{path}: 1 object conforms")
        return
    n = 0
    for i, line in enumerate(content.splitlines(), 1):
        line = line.strip()
        if not line or line.startswith("#"):
            continue
        try:
            if tool in LINES:
                d = json.loads(line)
                need(isinstance(d, dict), "each line must be one JSON object")
                LINES[tool](d)
            else:
                TEXT[tool](line)
        except (Broken, json.JSONDecodeError) as e:
            print(f"{path}:{i}: {tool} contract broken: {e}")
            sys.exit(1)
        n += 1
    if n == 0:
        print(f"{path}: no output lines")
        sys.exit(1)
    print(f"{path}: {n} lines conform")


if __name__ == "__main__":
    main()
