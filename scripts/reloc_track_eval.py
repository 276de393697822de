#!/usr/bin/python3
"""Kidnapped-while-driving evaluation of `relocalize --track` (docs/algorithms/reloc.md, "Tracking").

  reloc_track_eval.py --map MAP.yaml [--runs 20] [--first-seed 1] [--count 200] [--sensor hokuyo]
                      [--laser-pose X,Y,YAW] [--bin DIR] [--relocalize BIN] [--sim-args "..."]
                      [--reloc-args "..."] [--keep DIR] [--list]

For each seed (first-seed, first-seed + 1, ...) runs `simulate_kidnap --mode drive` (one drive of
--count scans with a kidnapping, docs/tools.md) and `relocalize --track` on it, then scores every
answer against the drive's ground truth. A scan is *within tolerance* when found with the position
within 0.2 m and the yaw within 3 deg of the truth; *confidently wrong* when found and not within
tolerance. A run is *re-localized* at the first post-kidnap scan that starts 10 consecutive scans
within tolerance; its latency is that scan's index minus the kidnap scan's; the target counts runs
with latency <= 20 scans (4 s at 5 Hz). Prints one line per run with --list, then the summary: runs
re-localized within 20 scans, the latencies, confidently wrong post-kidnap scans, pre-kidnap scans
within tolerance (and confidently wrong), median / p95 ms per scan, the mean people fraction.
--keep DIR keeps the request and result files. --relocalize BIN scores another relocalize binary on
the same drives. Exit code 0; 1 when a tool fails. Standard library only.
"""
import argparse
import json
import math
import os
import shlex
import subprocess
import sys
import tempfile

TOL_M = 0.2
TOL_DEG = 3.0
STREAK = 10
WITHIN = 20


def angle_diff(a, b):
    d = (a - b) % (2 * math.pi)
    return d - 2 * math.pi if d > math.pi else d


def quantile(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[int(q * (len(v) - 1) + 0.5)]


def run(cmd, out_path):
    with open(out_path, "w") as f:
        p = subprocess.run(cmd, stdout=f, stderr=subprocess.PIPE, text=True)
    if p.returncode != 0:
        sys.exit(f"reloc_track_eval: {' '.join(shlex.quote(c) for c in cmd)} failed ({p.returncode}): {p.stderr.strip()}")


def score_run(requests, results):
    """Per-run figures of one drive."""
    if len(requests) != len(results):
        sys.exit(f"reloc_track_eval: {len(requests)} requests but {len(results)} results")
    k = requests[0]["kidnap_scan"]
    ok = []
    r = {"pre": 0, "pre_ok": 0, "pre_wrong": 0, "post": 0, "post_ok": 0, "post_wrong": 0, "ms": [], "people": [],
         "wrong_stages": {}}
    for q, o in zip(requests, results):
        t = q["truth"]
        good = wrong = False
        if o.get("found"):
            e = math.hypot(o["x"] - t[0], o["y"] - t[1])
            ey = abs(math.degrees(angle_diff(o["yaw"], t[2])))
            good = e <= TOL_M and ey <= TOL_DEG
            wrong = not good
            if wrong and q["after_kidnap"]:
                st = o.get("stage", "?")
                r["wrong_stages"][st] = r["wrong_stages"].get(st, 0) + 1
        ok.append(good)
        side = "post" if q["after_kidnap"] else "pre"
        r[side] += 1
        r[side + "_ok"] += good
        r[side + "_wrong"] += wrong
        if "ms" in o:
            r["ms"].append(o["ms"])
        r["people"].append(q.get("people_fraction", 0.0))
    r["latency"] = None
    for j in range(k, len(ok) - STREAK + 1):
        if all(ok[j:j + STREAK]):
            r["latency"] = j - k
            break
    r["kidnap_scan"] = k
    return r


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--map", required=True)
    ap.add_argument("--runs", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1)
    ap.add_argument("--count", type=int, default=200)
    ap.add_argument("--sensor", default="hokuyo")
    ap.add_argument("--laser-pose", default="0.135,0,0")
    ap.add_argument("--bin", default="build/bin")
    ap.add_argument("--relocalize", default=None, help="relocalize binary (default BIN/relocalize)")
    ap.add_argument("--sim-args", default="")
    ap.add_argument("--reloc-args", default="")
    ap.add_argument("--keep", default=None)
    ap.add_argument("--list", action="store_true")
    a = ap.parse_args()
    reloc_bin = a.relocalize or os.path.join(a.bin, "relocalize")
    work = a.keep or tempfile.mkdtemp(prefix="reloc_track_")
    os.makedirs(work, exist_ok=True)
    runs = []
    for i in range(a.runs):
        seed = a.first_seed + i
        req = os.path.join(work, f"drive_{seed}.jsonl")
        res = os.path.join(work, f"track_{seed}.jsonl")
        run([os.path.join(a.bin, "simulate_kidnap"), "--map", a.map, "--seed", str(seed), "--count", str(a.count),
             "--mode", "drive", "--sensor", a.sensor, "--laser-pose", a.laser_pose] + shlex.split(a.sim_args), req)
        run([reloc_bin, "--map", a.map, "--requests", req, "--track", "--laser-pose", a.laser_pose] +
            shlex.split(a.reloc_args), res)
        requests = [json.loads(l) for l in open(req) if l.strip()]
        results = [json.loads(l) for l in open(res) if l.strip()]
        r = score_run(requests, results)
        r["seed"] = seed
        runs.append(r)
        if a.list:
            lat = "-" if r["latency"] is None else str(r["latency"])
            print(f"seed {seed}: kidnap at {r['kidnap_scan']}, re-localized after {lat} scans, "
                  f"pre {r['pre_ok']}/{r['pre']} ok ({r['pre_wrong']} wrong), "
                  f"post {r['post_ok']}/{r['post']} ok, {r['post_wrong']} confidently wrong {r['wrong_stages']}, "
                  f"median {quantile(r['ms'], 0.5):.1f} ms, max {max(r['ms']):.1f} ms", flush=True)
    lat = [r["latency"] for r in runs]
    within = sum(1 for v in lat if v is not None and v <= WITHIN)
    ever = sum(1 for v in lat if v is not None)
    tot = {k: sum(r[k] for r in runs) for k in ("pre", "pre_ok", "pre_wrong", "post", "post_ok", "post_wrong")}
    ms = [m for r in runs for m in r["ms"]]
    people = [p for r in runs for p in r["people"]]
    stages = {}
    for r in runs:
        for s, n in r["wrong_stages"].items():
            stages[s] = stages.get(s, 0) + n
    pct = lambda n, d: 100.0 * n / d if d else float("nan")
    print(f"map {os.path.basename(a.map)}, {len(runs)} runs of {a.count} scans (seeds {a.first_seed}-{a.first_seed + a.runs - 1}), "
          f"mean people fraction {sum(people) / max(1, len(people)):.3f}")
    print(f"re-localized within {WITHIN} scans: {within}/{len(runs)} (ever: {ever}); latencies "
          f"{sorted(v for v in lat if v is not None)}")
    print(f"post-kidnap: {tot['post_ok']}/{tot['post']} within tolerance ({pct(tot['post_ok'], tot['post']):.1f} %), "
          f"confidently wrong {tot['post_wrong']} ({pct(tot['post_wrong'], tot['post']):.2f} %) by stage {stages}")
    print(f"pre-kidnap: {tot['pre_ok']}/{tot['pre']} within tolerance ({pct(tot['pre_ok'], tot['pre']):.2f} %), "
          f"confidently wrong {tot['pre_wrong']} ({pct(tot['pre_wrong'], tot['pre']):.2f} %), worst run "
          f"{min((pct(r['pre_ok'], r['pre']) for r in runs), default=float('nan')):.1f} %")
    print(f"time per scan: median {quantile(ms, 0.5):.2f} ms, p95 {quantile(ms, 0.95):.1f} ms, max {max(ms, default=0):.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main())
