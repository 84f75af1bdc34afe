#!/usr/bin/python3
"""The real Au(111) Bragg peak of ../shared/data (1,140,133 samples, APS 34-ID-C): rsv info
reads all of it with the right counts, bounds and statistics, and estimates the pixel and
rocking-step spacings; rsv slice draws its peak. Skipped (77) when the file is absent."""
import os
import sys

import h5py
import numpy as np

from rsvtest import SHARED, check, finish, info_json, run, tmpdir
from test_info_common import compare

# The real Au(111) measurement.
au = os.path.join(SHARED, "au111-34idc.h5")
if not os.path.exists(au):
    print(f"test_info: {au} missing", file=sys.stderr)
    sys.exit(77)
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
