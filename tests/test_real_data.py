#!/usr/bin/python3
"""The real Au(111) Bragg peak (APS 34-ID-C): rsv info reads all of it with the right counts,
bounds and statistics, and estimates the pixel and rocking-step spacings; rsv slice draws
its peak. On the full file of ../shared/data (1,140,133 samples) where it is; without it on
the repository's crop data/au111-crop.h5 (503,490 samples: every check holds on it), or,
with RSV_REQUIRE_DATA=1, a failure naming the missing file (rsvtest.real_data)."""
import os

import h5py
import numpy as np

from rsvtest import check, finish, info_json, real_data, run, tmpdir
from test_info_common import compare

# The real Au(111) measurement (or its crop).
au, full = real_data("au111-34idc.h5", crop_ok=True)
if au is None:
    finish("test_real_data")
count = 1140133 if full else 503490
info = info_json(au)
if info:
    check(info["samples"]["read"] == count and info["samples"]["kept"] == count,
          f"au111: counts {info['samples']['read']}, {info['samples']['kept']} (expected {count})")
    with h5py.File(au) as f:
        g = f["/entry/data"]
        q = np.stack([g[k][()].astype(float) for k in ("qx", "qy", "qz", "intensity")], axis=1)
    compare({**info, "samples": info["samples"]}, q, 0, "au111")
    sp = info["spacing"]
    # 55 um pixels at 500 mm and 9 keV: k p / D = 5.0e-4; rocking steps of 0.005 deg: ~2.3e-4.
    check(4.5e-4 < sp["in_layer"] < 5.5e-4, f"au111: in-layer {sp['in_layer']:g}")
    check(1.8e-4 < sp["between_layer"] < 2.8e-4, f"au111: between {sp['between_layer']:g}")
# A slice through the peak: written, and the peak is its brightest region.
d = tmpdir()
png, csv = os.path.join(d, "au.png"), os.path.join(d, "au.csv")
rc, out, err = run("slice", au, "--size", "120x120", "-o", png, "--csv", csv)
check(rc == 0, f"au111 slice: exit {rc}: {err}")
if rc == 0:
    grid = np.loadtxt(csv, delimiter=",", skiprows=1)
    top = grid[np.argmax(grid[:, 5])]
    with h5py.File(au) as f:
        g = f["/entry/data"]
        i = int(np.argmax(g["intensity"][()]))
        peak = np.array([g[k][i] for k in ("qx", "qy")])
    check(np.hypot(*(top[2:4] - peak)) < 0.005, f"au111 slice: brightest point {top[2:4]} vs peak {peak}")
finish("test_real_data")
