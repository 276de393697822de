#!/usr/bin/env python3
"""Golden outputs of every command-line tool: make them, check a build against them, or compare
two builds.

usage: /usr/bin/python3 scripts/golden.py make  BIN_DIR GOLDEN_DIR [--data DIR] [--only NAME,..]
       /usr/bin/python3 scripts/golden.py check BIN_DIR GOLDEN_DIR [--data DIR] [--only NAME,..]
       /usr/bin/python3 scripts/golden.py diff  BIN_A BIN_B [--data DIR] [--only NAME,..]

Every case runs one tool on fixed inputs: the real datasets (DATA_DIR, default
<source>/../shared/data or $LIDARLOC_DATA_DIR) and fixed simulator seeds (the simulators are cases
too: their files are compared by SHA-256). A case's golden file holds the exit code and the
normalised standard output: JSON keys that are timings ("ms", "*_ms", "ms_*") are removed; other
numbers are kept as printed. A case whose dataset is absent is reported MISSING: `check` then
fails when LIDARLOC_STRICT=1 (CI's strict mode), else passes it with a note.

`check` exits 0 when every case matches, 1 otherwise (printing the first differing lines of each
failing case); `diff` the same for two builds. Golden files are made by one compiler on one
architecture (CI's g++ stage on x86-64): other compilers may round differently, so they are not
checked against them. Standard library only.
"""
import argparse
import hashlib
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

SOURCE = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

TIMING_KEY = re.compile(r"^(ms|.*_ms|ms_.*)$")


def strip_timing(obj):
    if isinstance(obj, dict):
        return {k: strip_timing(v) for k, v in obj.items() if not TIMING_KEY.match(k)}
    if isinstance(obj, list):
        return [strip_timing(v) for v in obj]
    return obj


def normalise(text):
    """JSON lines lose their timing keys (order kept); other lines are kept as they are."""
    out = []
    for line in text.splitlines():
        s = line.strip()
        if s.startswith("{") or s.startswith("["):
            try:
                obj = json.loads(s)
            except json.JSONDecodeError:
                out.append(line)
                continue
            out.append(json.dumps(strip_timing(obj), separators=(",", ":")))
        else:
            out.append(line)
    return "\n".join(out) + ("\n" if out else "")


def sha_of_dir(d):
    lines = []
    for root, _, files in os.walk(d):
        for f in sorted(files):
            p = os.path.join(root, f)
            with open(p, "rb") as fh:
                data = fh.read().replace(os.path.dirname(d).encode(), b"TMP")  # files may name their own paths
            lines.append("%s %s" % (hashlib.sha256(data).hexdigest()[:16], os.path.relpath(p, d)))
    return "\n".join(sorted(lines)) + "\n"


def head_lines(src, dst, n, keep=None):
    """The first n lines of src (optionally only those for which keep(line) is true) into dst."""
    with open(src, "rb") as fi, open(dst, "wb") as fo:
        k = 0
        for line in fi:
            if keep is not None and not keep(line):
                continue
            fo.write(line)
            k += 1
            if k >= n:
                break


class Case:
    def __init__(self, name, data=(), run=None):
        self.name, self.data, self.run = name, list(data), run


def cases(D):
    """The fixed set. Each run(bin, tmp) returns (exit_code, text)."""
    lg = os.path.join(D, "socspioneer-lgfloor")
    intel = os.path.join(D, "intel-lab")
    aces = os.path.join(D, "aces")
    neb = os.path.join(D, "nebula-vlp16")
    pj = os.path.join(D, "pjlab-roundhole-board")
    odo = os.path.join(D, "optiodom-diff", "diff")

    def tool(b, name, *args, stdin=None):
        r = subprocess.run([os.path.join(b, name)] + [str(a) for a in args], input=stdin,
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=600)
        return r.returncode, r.stdout.decode("utf-8", "replace")

    def out(rc, text):
        return "exit %d\n%s" % (rc, normalise(text))

    cs = []

    # beacon
    def beacon_sim(b, t):
        rc, _ = tool(b, "simulate_beacon", "--seed", 7, "--count", 12, "--max-range", 9, "--out", t + "/b")
        frames = sorted(f for f in os.listdir(t + "/b") if f.endswith(".pcd"))
        rc2, o = tool(b, "beacon_locate", "--truth", t + "/b/truth.jsonl", *[t + "/b/" + f for f in frames])
        return "simulate_beacon exit %d\n%s" % (rc, sha_of_dir(t + "/b")) + out(rc2, o.replace(t, "TMP"))
    cs.append(Case("beacon_sim", run=beacon_sim))
    cs.append(Case("beacon_real", [neb + "/1673400472138016708.pcd"],
                   lambda b, t: out(*tool(b, "beacon_locate", "--diagnostics", neb + "/1673400472138016708.pcd"))
                   .replace(neb, "DATA")))

    def beacon_design(b, t):
        s = ""
        for args in (["--range", 6], ["--stripe-width", 0.168, "--stripe-height", 0.419],
                     ["--size", 0.5, "--distance", 10], ["--size", 0.5, "--min-rays", 3]):
            s += out(*tool(b, "beacon_design", *args))
        return s
    cs.append(Case("beacon_design", run=beacon_design))

    # lidar_check
    cs.append(Case("lidar_check", [neb + "/vlp16_packets.bin"], lambda b, t: out(*tool(
        b, "lidar_check", "--packets", neb + "/vlp16_packets.bin", "--scan-index", neb + "/vlp16_packets.txt"))))
    cs.append(Case("lidar_check_20hz", [neb + "/vlp16_packets.bin"], lambda b, t: out(*tool(
        b, "lidar_check", "--packets", neb + "/vlp16_packets.bin", "--expected-hz", 20))))

    # scan matching: an excerpt of Intel (with and without odometry), ACES whole, and slam_eval
    def intel_run(b, t, *extra):
        head_lines(intel + "/intel.clf", t + "/intel.clf", 9000)
        rc, o = tool(b, "scan_match", "--log", t + "/intel.clf", "--quiet", *extra)
        with open(t + "/traj.txt", "w") as f:
            f.write(o)
        rc2, e = tool(b, "slam_eval", "--relations", intel + "/intel.relations", "--trajectory", t + "/traj.txt")
        return out(rc, o) + "slam_eval\n" + out(rc2, e)
    cs.append(Case("scan_match_intel_excerpt", [intel + "/intel.clf"], intel_run))
    cs.append(Case("scan_match_intel_excerpt_no_odometry", [intel + "/intel.clf"],
                   lambda b, t: intel_run(b, t, "--no-odometry")))

    def aces_run(b, t):
        head_lines(aces + "/aces.clf", t + "/aces.clf", 6000)
        rc, o = tool(b, "scan_match", "--log", t + "/aces.clf", "--quiet")
        with open(t + "/traj.txt", "w") as f:
            f.write(o)
        rc2, e = tool(b, "slam_eval", "--relations", aces + "/aces.relations", "--trajectory", t + "/traj.txt")
        return out(rc, o) + "slam_eval\n" + out(rc2, e)
    cs.append(Case("scan_match_aces_excerpt", [aces + "/aces.clf"], aces_run))

    # odometry (OptiOdom: t,left,right per-cycle counts after the CSV header)
    def optiodom(b, t):
        runs = []
        for kind in ("circular", "free"):
            base = os.path.join(odo, kind)
            for sub in sorted(os.listdir(base)):
                for f in sorted(os.listdir(os.path.join(base, sub))):
                    if re.search(r"_run-[0-9]+\.csv$", f):
                        runs.append(os.path.join(base, sub, f))
        return runs

    def odometry(b, t):
        runs = optiodom(b, t)
        s = ""
        ticks, truths = [], []
        for i, r in enumerate(runs[:3]):
            tk, tr = "%s/r%d.ticks" % (t, i), "%s/r%d.truth" % (t, i)
            convert_optiodom(r, tk, tr)
            ticks.append(tk)
            truths.append(tr)
            s += "replay %s\n" % os.path.basename(r)
            s += out(*tool(b, "odometry_replay", "--ticks", tk, "--ticks-per-rev", 2796.8, "--wheel-diameter", 0.084,
                           "--wheelbase", 0.2, "--increments"))
        s += "calibrate\n" + out(*tool(b, "odometry_calibrate", "--ticks", ",".join(ticks[:2]), "--truth",
                                       ",".join(truths[:2]), "--ticks-per-rev", 2796.8, "--wheel-diameter", 0.084,
                                       "--wheelbase", 0.2, "--increments"))
        return s
    cs.append(Case("odometry_optiodom", [odo], odometry))

    # relocalization: simulated requests on the real map (every mode) and real lgfloor scans
    def kidnap(b, t, mode, sensor):
        rc, req = tool(b, "simulate_kidnap", "--map", lg + "/lgfloor.yaml", "--seed", 5, "--count", 12, "--mode", mode,
                       "--sensor", sensor)
        rc2, o = tool(b, "relocalize", "--map", lg + "/lgfloor.yaml", "--requests", "-", stdin=req.encode())
        return "simulate_kidnap exit %d sha %s\n" % (rc, hashlib.sha256(req.encode()).hexdigest()[:16]) + out(rc2, o)
    for mode in ("valid_prior", "kidnapped", "no_prior"):
        for sensor in ("hokuyo", "360"):
            cs.append(Case("relocalize_sim_%s_%s" % (mode, sensor), [lg + "/lgfloor.yaml"],
                           lambda b, t, m=mode, s=sensor: kidnap(b, t, m, s)))

    def reloc_real(b, t, *extra):
        r = subprocess.run([sys.executable, SOURCE + "/scripts/reloc_requests_from_logs.py", "lgfloor", D,
                            "--every", "10", "--first", "40"], stdout=subprocess.PIPE, check=True)
        rc, o = tool(b, "relocalize", "--map", lg + "/lgfloor.yaml", "--requests", "-", "--laser-pose", "0.135,0,0",
                     *extra, stdin=r.stdout)
        return out(rc, o)
    cs.append(Case("relocalize_real_global", [lg + "/scans.jsonl"], lambda b, t: reloc_real(b, t)))
    cs.append(Case("relocalize_real_track", [lg + "/scans.jsonl"], lambda b, t: reloc_real(b, t, "--track")))

    # flange: simulated frames with circles, the real board's holes
    def flange_sim(b, t):
        rc, _ = tool(b, "simulate_flange", "--seed", 3, "--count", 8, "--out", t + "/f")
        s = "simulate_flange exit %d\n%s" % (rc, sha_of_dir(t + "/f"))
        for i in range(8):
            fr = "%s/f/frame_%04d" % (t, i)
            s += out(*tool(b, "flange_locate", "--calib", t + "/f/calib.yaml", "--cloud", fr + ".pcd",
                           "--circles", fr + ".circles.json")).replace(t, "TMP")
        return s
    cs.append(Case("flange_sim", run=flange_sim))
    cs.append(Case("flange_holes_real", [pj + "/2022-01-18-15-25-03-449.pcd"], lambda b, t: out(*tool(
        b, "flange_holes", "--cloud", pj + "/2022-01-18-15-25-03-449.pcd", pj + "/2022-01-18-15-25-04-349.pcd"))
        .replace(pj, "DATA")))

    # bricks: a simulated arena run (colourless and colour paths) and the study
    def bricks(b, t, colour):
        args = ["--seed", 2, "--frames", 60, "--out", t + "/a"] + (["--images"] if colour else [])
        rc, _ = tool(b, "simulate_arena", *args)
        s = "simulate_arena exit %d\n%s" % (rc, sha_of_dir(t + "/a"))
        frames = sorted(t + "/a/" + f for f in os.listdir(t + "/a") if f.startswith("frame_") and f.endswith(".pcd"))
        extra = ["--camera", t + "/a/camera.yaml", "--images", t + "/a/images.txt"] if colour else []
        return s + out(*tool(b, "brick_detect", "--poses", t + "/a/POSES.txt", *extra, *frames)).replace(t, "TMP")
    cs.append(Case("bricks_sim", run=lambda b, t: bricks(b, t, False)))
    cs.append(Case("bricks_sim_colour", run=lambda b, t: bricks(b, t, True)))
    cs.append(Case("brick_study", run=lambda b, t: out(*tool(b, "brick_study", "--seeds", 2, "--frames", 60))))
    return cs


def convert_optiodom(src, ticks, truth):
    """An OptiOdom synchronised run (lines t,x,y,th,ticks_right,ticks_left; counts per 50 ms
    cycle) into the odometry tools' formats: ticks `t,left,right`, truth `t x y yaw`."""
    with open(src) as f, open(ticks, "w") as ft, open(truth, "w") as fr:
        for line in f:
            v = line.strip().split(",")
            if len(v) < 6:
                continue
            ft.write("%s,%s,%s\n" % (v[0], v[5], v[4]))
            fr.write("%s %s %s %s\n" % (v[0], v[1], v[2], v[3]))


def run_all(bin_dir, D, only):
    res = {}
    for c in cases(D):
        if only and c.name not in only:
            continue
        if not all(os.path.exists(p) for p in c.data):
            res[c.name] = None
            continue
        tmp = tempfile.mkdtemp(prefix="golden_")
        try:
            text = c.run(os.path.abspath(bin_dir), tmp)
            # Paths of this machine out of the outputs: the data folder, the temporary folder.
            for d in sorted({D, os.path.abspath(D), os.path.realpath(D)}, key=len, reverse=True):
                text = text.replace(d, "DATA")
            res[c.name] = text.replace(tmp, "TMP")
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return res


def first_diff(a, b, n=5):
    al, bl = a.splitlines(), b.splitlines()
    lines = []
    for i in range(max(len(al), len(bl))):
        x = al[i] if i < len(al) else "<end>"
        y = bl[i] if i < len(bl) else "<end>"
        if x != y:
            lines.append("    line %d\n      - %s\n      + %s" % (i + 1, x[:400], y[:400]))
            if len(lines) >= n:
                break
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("verb", choices=("make", "check", "diff"))
    ap.add_argument("a")
    ap.add_argument("b")
    ap.add_argument("--data", default=os.environ.get("LIDARLOC_DATA_DIR", os.path.join(SOURCE, "..", "shared", "data")))
    ap.add_argument("--only", default="")
    a = ap.parse_args()
    only = set(x for x in a.only.split(",") if x)
    strict = os.environ.get("LIDARLOC_STRICT", "0") == "1"
    bad = 0
    if a.verb == "make":
        os.makedirs(a.b, exist_ok=True)
        for name, text in run_all(a.a, a.data, only).items():
            if text is None:
                print("MISSING data for %s: not written" % name)
                bad += 1
                continue
            with open(os.path.join(a.b, name + ".out"), "w") as f:
                f.write(text)
            print("wrote %s (%d lines)" % (name, text.count("\n")))
        return 1 if bad else 0
    if a.verb == "check":
        got = run_all(a.a, a.data, only)
        for name, text in got.items():
            path = os.path.join(a.b, name + ".out")
            if text is None:
                print("MISSING data for %s%s" % (name, " (strict: fails)" if strict else ""))
                bad += strict
                continue
            if not os.path.exists(path):
                print("FAIL %s: no golden file %s" % (name, path))
                bad += 1
                continue
            with open(path) as f:
                want = f.read()
            if want == text:
                print("ok   %s" % name)
            else:
                print("FAIL %s\n%s" % (name, first_diff(want, text)))
                bad += 1
        extra = sorted(set(f[:-4] for f in os.listdir(a.b) if f.endswith(".out")) - set(got))
        if extra and not only:
            print("FAIL golden files without a case: %s" % ", ".join(extra))
            bad += 1
        return 1 if bad else 0
    ga, gb = run_all(a.a, a.data, only), run_all(a.b, a.data, only)
    for name in ga:
        if ga[name] is None:
            print("MISSING data for %s" % name)
            continue
        if ga[name] == gb[name]:
            print("same %s" % name)
        else:
            print("DIFF %s\n%s" % (name, first_diff(ga[name], gb[name])))
            bad += 1
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
