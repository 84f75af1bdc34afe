#!/usr/bin/python3
"""rsv info --json against numpy on the same files: counts, bounds, intensity statistics
(nearest-rank percentiles), and spacing estimates on simulated and real data."""
import os
import h5py
import numpy as np

from rsvtest import FIXTURES, check, finish, info_json, run, tmpdir

from test_info_common import compare

for name, ref in (("cols_f32.h5", "cols_f32"), ("matrix_f64.h5", "matrix_f64"), ("good.csv", "good")):
    q = np.fromfile(os.path.join(FIXTURES, ref + ".ref.bin"), "<f8").reshape(-1, 4)
    for t in (0, 1000):
        info = info_json(os.path.join(FIXTURES, name), "--threshold", t, "--no-spacing")
        if info:
            compare(info, q, t, f"{name} threshold {t}")

d = tmpdir()

# Columns over many read blocks (2^16 rows), most of them keeping nothing: their coordinates
# are not read, and the counts, bounds and statistics are those numpy gives. NaN coordinates
# below the threshold count as below it, NaN or Inf intensities and NaN coordinates of
# samples above it as NaN/Inf; one kept sample sits alone in a late block.
rng = np.random.default_rng(5)
rows = 5 * 65536 + 123
q = np.empty((rows, 4))
q[:, :3] = rng.normal(size=(rows, 3))
q[:, 3] = rng.uniform(0, 9, rows)
q[70000:70010, 3] = rng.uniform(50, 500, 10)   # kept, second block
q[300001, 3] = 77                              # kept, alone in the fifth block
q[5, 0] = np.nan                               # below the threshold: dropped by it
q[200000, 3] = np.inf                          # non-finite intensity
q[70003, 1] = np.nan                           # above the threshold, NaN coordinate
q[rows - 1, 3] = np.nan
blocks = os.path.join(d, "blocks.h5")
with h5py.File(blocks, "w") as f:
    for k, name in enumerate(("qx", "qy", "qz", "intensity")):
        f[f"data/{name}"] = q[:, k].astype(np.float32)
q32 = q.astype(np.float32).astype(np.float64)
info = info_json(blocks, "--threshold", 10, "--no-spacing")
if info:
    compare(info, q32, 10, "blocks.h5 threshold 10")
    check(info["samples"]["kept"] == 10, f"blocks.h5: kept {info['samples']['kept']}")
    check(info["samples"]["dropped"]["nonfinite"] == 3, f"blocks.h5: nonfinite {info['samples']['dropped']}")
    check(info["load"]["bytes_read"] < 0.6 * 16 * rows,
          f"blocks.h5: {info['load']['bytes_read']} bytes read: the dropped blocks' coordinates too?")

# Simulated film: the spacing estimate matches the geometry, with frames and without them.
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

finish("test_info")
