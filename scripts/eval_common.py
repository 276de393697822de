"""Helpers shared by the evaluation scripts (reloc_eval.py, reloc_track_eval.py). Standard library only."""
import math


def angle_diff(a, b):
    """a - b wrapped to (-pi, pi]."""
    d = (a - b) % (2 * math.pi)
    return d - 2 * math.pi if d > math.pi else d


def quantile(v, q):
    """The q-quantile of v (nearest rank); NaN for an empty list."""
    if not v:
        return float("nan")
    v = sorted(v)
    return v[int(q * (len(v) - 1) + 0.5)]
