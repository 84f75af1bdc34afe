#!/usr/bin/python3
"""Units of Q (issue #21): a NeXus `units` attribute of 1/nm is converted to 1/angstrom (and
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

finish("test_units")
