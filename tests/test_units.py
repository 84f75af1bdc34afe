#!/usr/bin/python3
"""Inputs as they come (issue #21): columns of any shape (raveled; 3-D columns give the frame
from their first axis), (4, N) as well as (N, 4) matrices; and units of Q: a NeXus `units` attribute of 1/nm is converted to 1/angstrom (and
`info` says so), 1/angstrom in its spellings is taken as it is, units RSV does not know are an
error naming the file, the dataset and the units, and `--units` overrides the file (also for
text files, which say nothing)."""
import json
import os

import h5py
import numpy as np

from rsvtest import check, finish, run, tmpdir

d = tmpdir()
rng = np.random.default_rng(3)
q = rng.uniform(-5, 5, (2000, 3))
inten = rng.uniform(1, 100, 2000)


def columns(name, units, matrix=False):
    path = os.path.join(d, name)
    with h5py.File(path, "w") as f:
        g = f.create_group("entry/data")
        g.attrs["signal"] = "intensity"
        if matrix:
            m = g.create_dataset("m", data=np.column_stack([q, inten]))
            if units is not None:
                m.attrs["units"] = units
        else:
            for k, col in zip(("qx", "qy", "qz"), q.T):
                ds = g.create_dataset(k, data=col)
                if units is not None:
                    ds.attrs["units"] = units
            g.create_dataset("intensity", data=inten)
    return path


def info(path, *args):
    rc, out, err = run("info", path, "--json", "--no-spacing", *args)
    return rc, (json.loads(out) if rc == 0 else None), err


lo, hi = q.min(axis=0), q.max(axis=0)
for units, scale in (("1/nm", 0.1), ("nm^-1", 0.1), ("1/angstrom", 1), ("angstrom^-1", 1), ("Å⁻¹", 1),
                     ("1/A", 1), (None, 1)):
    path = columns("cols.h5", units)
    rc, j, err = info(path)
    ok = rc == 0 and np.allclose(j["bounds"]["lo"], lo * scale, atol=1e-5) and np.allclose(j["bounds"]["hi"], hi * scale, atol=1e-5)
    check(ok, f"units {units!r}: bounds scaled by {scale}: {rc} {err[-200:]} {j and j['bounds']}")
    if rc == 0:
        said = "converted to 1/angstrom" in j["source"]
        check(said == (scale != 1), f"units {units!r}: the source says the conversion: {j['source']}")
        check(j["units"] == "1/angstrom", f"units {units!r}: the data is in 1/angstrom: {j['units']}")

# an (N, 4) dataset's units too
path = columns("matrix.h5", "1/nm", matrix=True)
rc, j, err = info(path)
check(rc == 0 and np.allclose(j["bounds"]["hi"], hi * 0.1, atol=1e-5), f"(N, 4) in 1/nm: {rc} {err[-200:]}")

# units RSV does not know: an error naming the file, the dataset and the units; --units decides
path = columns("meters.h5", "m^-1")
rc, j, err = info(path)
check(rc == 1 and "meters.h5:/entry/data/qx" in err and "'m^-1'" in err and "--units" in err,
      f"unknown units: {rc} {err!r}")
rc, j, err = info(path, "--units", "1/angstrom")
check(rc == 0 and np.allclose(j["bounds"]["hi"], hi, atol=1e-5) and "taken as 1/angstrom" in j["source"],
      f"--units 1/angstrom over 'm^-1': {rc} {err[-200:]}")
rc, j, err = info(columns("cols.h5", "1/angstrom"), "--units", "1/nm")
check(rc == 0 and np.allclose(j["bounds"]["hi"], hi * 0.1, atol=1e-5), f"--units 1/nm wins over the file: {rc}")
rc, _, err = run("render", path, "-o", os.path.join(d, "x.png"), "--quiet", "--size", "8")
check(rc == 1 and "'m^-1'" in err, f"render of unknown units: {rc} {err!r}")
rc, _, err = run("info", path, "--units", "furlongs")
check(rc == 2 and "--units: 'furlongs' is not 1/angstrom or 1/nm" in err, f"--units furlongs: {rc} {err!r}")

# text files say nothing: --units 1/nm converts them
text = os.path.join(d, "q.csv")
np.savetxt(text, np.column_stack([q, inten]), delimiter=",")
rc, j, err = info(text, "--units", "1/nm")
check(rc == 0 and np.allclose(j["bounds"]["lo"], lo * 0.1, atol=1e-5) and "converted" in j["source"],
      f"text with --units 1/nm: {rc} {err[-200:]}")
rc, j, err = info(text)
check(rc == 0 and np.allclose(j["bounds"]["lo"], lo, atol=1e-5), "text without --units: 1/angstrom")

# ---- shapes: xrayutilities and rsMap3D write one array per detector frame stack ----
F, R, C = 6, 10, 12  # frames x rows x cols
grid = rng.uniform(-3, 3, (F, R, C, 3))
vals = rng.uniform(1, 50, (F, R, C))
flat = grid.reshape(-1, 3)


def stack(name, shape):
    path = os.path.join(d, name)
    with h5py.File(path, "w") as f:
        g = f.create_group("entry/data")
        for k, col in zip(("qx", "qy", "qz"), flat.T):
            g.create_dataset(k, data=col.reshape(shape), chunks=True if len(shape) > 1 else None)
        g.create_dataset("intensity", data=vals.reshape(shape))
    return path


ref = None
for name, shape, frames in (("flat.h5", (F * R * C,), False), ("stack3.h5", (F, R, C), True),
                            ("stack2.h5", (F * R, C), False)):
    for batch in ("10000000", "7", "130"):  # reads take whole slices whatever the batch
        rc, j, err = info(stack(name, shape), "--batch-size", batch)
        ok = rc == 0 and j["samples"]["kept"] == F * R * C and j["frames_known"] == frames
        if ok and ref is None:
            ref = j["bounds"]
        ok = ok and np.allclose(j["bounds"]["lo"], ref["lo"]) and np.allclose(j["bounds"]["hi"], ref["hi"])
        check(ok, f"{name} {shape}, batch {batch}: {F * R * C} samples, frames {frames}: {rc} {err[-200:]}")
# the frames of a 3-D stack are its first axis: probing a point gives the same as the flat file
pts = os.path.join(d, "pts.csv")
np.savetxt(pts, flat[::37], delimiter=",")
a = run("probe", stack("flat.h5", (F * R * C,)), "--points", pts, "--radius", "0.5", "--threshold", "0")
b = run("probe", stack("stack3.h5", (F, R, C)), "--points", pts, "--radius", "0.5", "--threshold", "0")
check(a[0] == 0 and a[1] == b[1], "a 3-D stack probes as its raveled columns")
rc, out, err = run("info", stack("stack3.h5", (F, R, C)))
check(rc == 0 and "frames from the first axis" in out, f"info says where the frames come from: {out[:300]}")
# columns of the same size but another shape are raveled alike; of another size, an error
path = os.path.join(d, "mixed.h5")
with h5py.File(path, "w") as f:
    g = f.create_group("entry/data")
    for k, col in zip(("qx", "qy"), flat.T[:2]):
        g.create_dataset(k, data=col.reshape(F, R * C))
    g.create_dataset("qz", data=flat.T[2])
    g.create_dataset("intensity", data=vals.reshape(F * R, C))
rc, j, err = info(path)
check(rc == 0 and j["samples"]["kept"] == F * R * C, f"columns of equal size, other shapes: {rc} {err[-200:]}")

# (4, N) as well as (N, 4)
for name, data in (("n4.h5", np.column_stack([q, inten])), ("4n.h5", np.column_stack([q, inten]).T.copy())):
    path = os.path.join(d, name)
    with h5py.File(path, "w") as f:
        f.create_dataset("m", data=data)
    rc, j, err = info(path, "--batch-size", "333")
    check(rc == 0 and j["samples"]["kept"] == len(q) and np.allclose(j["bounds"]["lo"], lo, atol=1e-5)
          and np.allclose(j["bounds"]["hi"], hi, atol=1e-5), f"{name}: {rc} {err[-200:]}")

finish("test_units")
