#!/usr/bin/env python3
"""Beacon identification study: simulate_beacon frames, beacon_locate on them, counts per seed.

usage: /usr/bin/python3 scripts/beacon_eval.py BIN_DIR [--seeds 1,2,3] [--count 300]
                                              [--max-range 10] [--distractor-probability 0.5]

For every seed: `simulate_beacon --seed S --count K --max-range R --out TMP` and
`beacon_locate --truth TMP/truth.jsonl TMP/frame_*.pcd`. Prints one row per seed and the total:
frames, frames with a beacon, found, mean / max position error of the found beacons, and
**found-but-wrong**: a pose reported for a frame without a beacon, or more than --wrong-m
(default 0.5 m, the width of the beacon's matte centre: another object) or --wrong-deg (10°)
from the truth. Frames beyond the design range (6 m) are counted separately, since the detector
is specified within it. Standard library only.
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys
import tempfile


def run(cmd):
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if r.returncode != 0:
        sys.exit(f"beacon_eval: {' '.join(cmd)} failed ({r.returncode}): {r.stderr.strip()}")
    return r.stdout


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("bin_dir")
    ap.add_argument("--seeds", default="1,2,3")
    ap.add_argument("--count", type=int, default=300)
    ap.add_argument("--max-range", type=float, default=10.0)
    ap.add_argument("--distractor-probability", type=float, default=0.5)
    ap.add_argument("--wrong-m", type=float, default=0.5)
    ap.add_argument("--wrong-deg", type=float, default=10.0)
    ap.add_argument("--design-range", type=float, default=6.0)
    a = ap.parse_args()
    sim = os.path.join(a.bin_dir, "simulate_beacon")
    loc = os.path.join(a.bin_dir, "beacon_locate")
    total = dict(frames=0, beacon=0, near=0, found=0, found_near=0, wrong=0, err_sum=0.0, err_max=0.0)
    print("| seed | frames | with beacon (≤ %.0f m) | found (≤ %.0f m) | mean / max error | found-but-wrong |"
          % (a.design_range, a.design_range))
    print("|---|---|---|---|---|---|")
    for seed in a.seeds.split(","):
        with tempfile.TemporaryDirectory() as tmp:
            run([sim, "--seed", seed, "--count", str(a.count), "--max-range", str(a.max_range),
                 "--distractor-probability", str(a.distractor_probability), "--out", tmp])
            truth = {}
            with open(os.path.join(tmp, "truth.jsonl")) as f:
                for line in f:
                    t = json.loads(line)
                    truth[t["file"]] = t
            frames = sorted(glob.glob(os.path.join(tmp, "frame_*.pcd")))
            out = run([loc, "--truth", os.path.join(tmp, "truth.jsonl")] + frames)
            s = dict(frames=0, beacon=0, near=0, found=0, found_near=0, wrong=0, err_sum=0.0, err_max=0.0)
            for line in out.splitlines():
                d = json.loads(line)
                t = truth[d["file"]]
                s["frames"] += 1
                has = t["has_beacon"]
                near = has and t["range"] <= a.design_range
                s["beacon"] += has
                s["near"] += near
                if not d["found"]:
                    continue
                s["found"] += 1
                s["found_near"] += near
                if not has:
                    s["wrong"] += 1
                    continue
                err = d["error_m"]
                if err > a.wrong_m or abs(d["error_yaw_deg"]) > a.wrong_deg:
                    s["wrong"] += 1
                    continue
                s["err_sum"] += err
                s["err_max"] = max(s["err_max"], err)
            ok = max(1, s["found"] - s["wrong"])
            print(f"| {seed} | {s['frames']} | {s['beacon']} ({s['near']}) | {s['found']} ({s['found_near']}) | "
                  f"{s['err_sum'] / ok:.4f} / {s['err_max']:.3f} m | {s['wrong']} |")
            for k in total:
                total[k] = max(total[k], s[k]) if k == "err_max" else total[k] + s[k]
    ok = max(1, total["found"] - total["wrong"])
    print(f"| all | {total['frames']} | {total['beacon']} ({total['near']}) | {total['found']} ({total['found_near']}) | "
          f"{total['err_sum'] / ok:.4f} / {total['err_max']:.3f} m | {total['wrong']} |")


if __name__ == "__main__":
    main()
