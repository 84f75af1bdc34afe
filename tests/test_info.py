#!/usr/bin/python3
"""rsv info --json against numpy on the same files: counts, bounds, intensity statistics
(nearest-rank percentiles), and spacing estimates on simulated and real data."""
import os
import sys

import h5py
import numpy as np

from rsvtest import FIXTURES, SHARED, check, finish, info_json, run, tmpdir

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
    check(info["samples"]["dropped"]["nonfinite"] == (~finite).sum(), f"{label}: nonfinite")
    check(info["samples"]["dropped"]["threshold"] == (finite & ~keep).sum(), f"{label}: threshold")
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


for name, ref in (("cols_f32.h5", "cols_f32"), ("matrix_f64.h5", "matrix_f64"), ("good.csv", "good")):
    q = np.fromfile(os.path.join(FIXTURES, ref + ".ref.bin"), "<f8").reshape(-1, 4)
    for t in (0, 1000):
        info = info_json(os.path.join(FIXTURES, name), "--threshold", t, "--no-spacing")
        if info:
            compare(info, q, t, f"{name} threshold {t}")

# Simulated film: the spacing estimate matches the geometry, with frames and without them.
d = tmpdir()
path = os.path.join(d, "fs.h5")
run("simulate", "--preset", "film-small", "-o", path, check_rc=0)
info = info_json(path)
pixel = 2 * np.pi * 0.344 / 600  # k * pixel / distance
if info:
    sp = info["spacing"]
    check(sp["method"] == "frames", "film-small: frames method")
    check(abs(sp["in_layer"] / pixel - 1) < 0.05, f"film-small: in-layer {sp['in_layer']:g} vs {pixel:g}")
    check(sp["between_layer"] > 2 * sp["in_layer"], f"film-small: between {sp['between_layer']:g}")
    check(sp["suggested_radius"] >= 2 * sp["in_layer"], "film-small: radius")
    nofr = os.path.join(d, "noframes.h5")
    with h5py.File(path) as f, h5py.File(nofr, "w") as g:
        for k in ("qx", "qy", "qz", "intensity"):
            g[f"data/{k}"] = f[f"/entry/data/{k}"][()]
    info2 = info_json(nofr)
    if info2:
        sp2 = info2["spacing"]
        check(sp2["method"] == "knn", "no frames: k-NN method")
        for key in ("in_layer", "between_layer"):
            check(abs(sp2[key] / sp[key] - 1) < 0.1, f"k-NN {key} {sp2[key]:g} vs frames {sp[key]:g}")

# The real Au(111) measurement.
au = os.path.join(SHARED, "au111-34idc.h5")
if not os.path.exists(au):
    print(f"test_info: {au} missing", file=sys.stderr)
    sys.exit(77 if not sys.argv[1:] else 77)
info = info_json(au)
if info:
    check(info["samples"]["read"] == 1140133 and info["samples"]["kept"] == 1140133, "au111: counts")
    with h5py.File(au) as f:
        g = f["/entry/data"]
        q = np.stack([g[k][()].astype(float) for k in ("qx", "qy", "qz", "intensity")], axis=1)
    compare({**info, "samples": info["samples"]}, q, 0, "au111")
    sp = info["spacing"]
    # 55 um pixels at 500 mm and 9 keV: k p / D = 5.0e-4; rocking steps of 0.005 deg: ~2.3e-4.
    check(4.5e-4 < sp["in_layer"] < 5.5e-4, f"au111: in-layer {sp['in_layer']:g}")
    check(1.8e-4 < sp["between_layer"] < 2.8e-4, f"au111: between {sp['between_layer']:g}")
finish("test_info")
