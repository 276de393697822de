#!/usr/bin/python3
"""Scores relocalize output against simulate_kidnap's ground truth (docs/algorithms/reloc.md).

  reloc_eval.py REQUESTS.jsonl RESULTS.jsonl [--list] [--gaps]

REQUESTS: simulate_kidnap output (each line carries "truth": [x, y, yaw]); RESULTS: the relocalize
output for it, line by line. A request is a *success* when found with the position within 0.2 m and
the yaw within 3 deg of the truth; *found-but-wrong* when found and not a success; otherwise not
found (ambiguous answers counted apart). Prints one summary line: requests, success, wrong,
ambiguous, other not found, median / p95 ms, stages. --list prints each wrong answer; --gaps prints,
for every found answer with candidates, "right|wrong score gap" (best minus runner-up score x
free-space) to study the ambiguity margin. Standard library only.
"""
import json
import math
import sys


def angle_diff(a, b):
    d = (a - b) % (2 * math.pi)
    return d - 2 * math.pi if d > math.pi else d


def quantile(v, q):
    if not v:
        return float("nan")
    v = sorted(v)
    return v[int(q * (len(v) - 1) + 0.5)]


def main():
    args = [a for a in sys.argv[1:] if not a.startswith("--")]
    flags = {a for a in sys.argv[1:] if a.startswith("--")}
    if len(args) != 2:
        print(__doc__)
        sys.exit(2)
    reqs = [json.loads(l) for l in open(args[0]) if l.strip()]
    outs = [json.loads(l) for l in open(args[1]) if l.strip()]
    if len(reqs) != len(outs):
        print(f"reloc_eval: {len(reqs)} requests but {len(outs)} results")
        sys.exit(1)
    n = len(reqs)
    ok = wrong = amb = nf = amb_has_truth = 0
    ms = []
    stages = {}
    for i, (q, r) in enumerate(zip(reqs, outs)):
        tx, ty, tyaw = q["truth"]
        if "ms" in r:
            ms.append(r["ms"])
        cands = r.get("candidates", [])

        def close(x, y, yaw):
            return math.hypot(x - tx, y - ty) <= 0.2 and abs(angle_diff(yaw, tyaw)) <= math.radians(3.0)

        if r.get("found"):
            stages[r.get("stage")] = stages.get(r.get("stage"), 0) + 1
            e = math.hypot(r["x"] - tx, r["y"] - ty)
            ey = math.degrees(abs(angle_diff(r["yaw"], tyaw)))
            good = close(r["x"], r["y"], r["yaw"])
            ok += good
            wrong += not good
            if not good and "--list" in flags:
                print(f"  wrong #{i}: {e:.2f} m {ey:.1f} deg score {r['score']:.3f} stage {r.get('stage')} "
                      f"runner_up {r.get('runner_up', 0):.3f} truth_in_candidates "
                      f"{any(close(c['x'], c['y'], c['yaw']) for c in cands)}")
            if "--gaps" in flags and len(cands) >= 2:
                g = cands[0]["score"] * cands[0]["free_space"] - cands[1]["score"] * cands[1]["free_space"]
                print(f"gap {'right' if good else 'wrong'} {g:.4f}")
        elif r.get("reason") == "ambiguous":
            amb += 1
            amb_has_truth += any(close(c["x"], c["y"], c["yaw"]) for c in cands)
        else:
            nf += 1
            if "--list" in flags:
                print(f"  not found #{i}: {r.get('reason', r.get('error'))}")
    st = " ".join(f"{k}:{v}" for k, v in sorted(stages.items()))
    print(f"{args[1]}: n {n} success {ok} ({100.0 * ok / max(1, n):.1f} %) wrong {wrong} "
          f"({100.0 * wrong / max(1, n):.1f} %) ambiguous {amb} (truth among candidates {amb_has_truth}) "
          f"not_found {nf} median_ms {quantile(ms, 0.5):.1f} p95_ms {quantile(ms, 0.95):.1f} [{st}]")


main()
