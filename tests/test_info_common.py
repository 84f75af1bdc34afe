"""Comparison of rsv info --json with numpy, shared by test_info and test_real_data."""
import numpy as np

from rsvtest import check

LEVELS = (1, 5, 25, 50, 75, 95, 99)


def nearest_rank(v, p):
    s = np.sort(v)
    return float(s[max(int(np.ceil(p / 100 * len(s))) - 1, 0)])


def compare(info, q, threshold, label):
    finite = np.all(np.isfinite(q), axis=1)
    keep = finite & (q[:, 3] >= threshold)
    k = q[keep]
    check(info["samples"]["read"] == len(q), f"{label}: read")
    check(info["samples"]["kept"] == keep.sum(), f"{label}: kept {info['samples']['kept']} vs {keep.sum()}")
    # a finite intensity below the threshold drops a sample whatever its coordinates
    below = np.isfinite(q[:, 3]) & (q[:, 3] < threshold)
    check(info["samples"]["dropped"]["nonfinite"] == (~finite & ~below).sum(), f"{label}: nonfinite")
    check(info["samples"]["dropped"]["threshold"] == below.sum(), f"{label}: threshold")
    check(np.allclose(info["bounds"]["lo"], k[:, :3].min(axis=0), rtol=0, atol=1e-12), f"{label}: lo")
    check(np.allclose(info["bounds"]["hi"], k[:, :3].max(axis=0), rtol=0, atol=1e-12), f"{label}: hi")
    inten = k[:, 3].astype(np.float32)
    check(info["intensity"]["max"] == inten.max() and info["intensity"]["min"] == inten.min(),
          f"{label}: intensity range")
    check(abs(info["intensity"]["mean"] - inten.astype(float).mean()) <= 1e-9 * abs(inten.mean()) + 1e-12,
          f"{label}: mean")
    for p in LEVELS:
        got = info["intensity"]["percentiles"][f"p{p}"]
        check(got == nearest_rank(inten, p), f"{label}: p{p} {got} vs {nearest_rank(inten, p)}")


