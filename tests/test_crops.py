#!/usr/bin/python3
"""The real example data shipped in data/ (data/README.md): each crop is there, is the file
data/README.md describes (its SHA-256 and sample count), has its license beside it, and
loads with `rsv info` (counts, bounds and intensity range as h5py reads them, frames for
Zr). Where the full files of ../shared/data are present, scripts/make-crops.py makes the
same bytes again from them. A missing crop fails: the tests of real data fall back to these
files when ../shared/data is absent."""
import hashlib
import os
import re
import subprocess

import h5py
import numpy as np

from rsvtest import CROPS, DATA, SHARED, check, fail, finish, info_json, tmpdir

EXPECTED = {  # samples of each crop, as data/README.md states them
    "au111-crop.h5": (503490, "au111-34idc.LICENSE", False),
    "zr-crop.h5": (155948, "zr-dac-1idc.LICENSE", True),
}


def sha256(path):
    with open(path, "rb") as f:
        return hashlib.sha256(f.read()).hexdigest()


readme = os.path.join(DATA, "README.md")
text = open(readme, encoding="utf-8").read() if os.path.exists(readme) else ""
check(text, f"{readme} is missing")
for crop, (count, license_name, frames) in EXPECTED.items():
    path = os.path.join(DATA, crop)
    if not os.path.exists(path):
        fail(f"{path} is missing (scripts/make-crops.py makes it from ../shared/data)")
        continue
    check(os.path.getsize(path) < 4 << 20, f"{crop}: {os.path.getsize(path)} bytes, meant to be small")
    check(os.path.exists(os.path.join(DATA, license_name)), f"{crop}: its license {license_name} is missing")
    # data/README.md names the crop's digest in its section
    section = text[text.find("## " + crop):]
    m = re.search(r"SHA-256 of the crop: `([0-9a-f]{64})`", section)
    check(m and m.group(1) == sha256(path),
          f"{crop}: SHA-256 {sha256(path)} is not the one data/README.md gives ({m and m.group(1)})")
    info = info_json(path, "--no-spacing")
    if not info:
        continue
    check(info["samples"]["read"] == count and info["samples"]["kept"] == count,
          f"{crop}: rsv info read {info['samples']['read']}, kept {info['samples']['kept']} (expected {count})")
    check(info["frames_known"] == frames, f"{crop}: frames_known {info['frames_known']}")
    with h5py.File(path) as f:
        g = f["/entry/data"]
        check(g.attrs.get("signal") == "intensity", f"{crop}: NXdata signal attribute")
        q = np.stack([g[k][()].astype(float) for k in ("qx", "qy", "qz")], axis=1)
        inten = g["intensity"][()].astype(float)
        check(all(g[k].compression == "gzip" and g[k].shuffle for k in ("qx", "qy", "qz", "intensity")),
              f"{crop}: datasets are gzip + shuffle")
    check(len(inten) == count, f"{crop}: h5py reads {len(inten)} samples")
    check(np.allclose(info["bounds"]["lo"], q.min(axis=0), rtol=0, atol=1e-6)
          and np.allclose(info["bounds"]["hi"], q.max(axis=0), rtol=0, atol=1e-6),
          f"{crop}: bounds {info['bounds']} vs h5py {q.min(axis=0)} {q.max(axis=0)}")
    check(info["intensity"]["min"] == inten.min() and info["intensity"]["max"] == inten.max(),
          f"{crop}: intensity range {info['intensity']['min']}..{info['intensity']['max']}")

# the crops are what scripts/make-crops.py makes from the full files, byte for byte
if all(os.path.exists(os.path.join(SHARED, name)) for name in CROPS):
    out = tmpdir()
    script = os.path.join(os.path.dirname(DATA), "scripts", "make-crops.py")
    p = subprocess.run(["/usr/bin/python3", script, SHARED, out], capture_output=True, text=True,
                       timeout=300)
    check(p.returncode == 0, f"make-crops.py: exit {p.returncode}: {p.stderr.strip()}")
    for name, crop in CROPS.items():
        made = os.path.join(out, crop)
        check(p.returncode != 0 or (os.path.exists(made) and os.path.exists(os.path.join(DATA, crop))
                                    and sha256(made) == sha256(os.path.join(DATA, crop))),
              f"{crop}: scripts/make-crops.py makes other bytes from {SHARED}/{name}")
else:
    print(f"NOTE: {SHARED} lacks the full files: the crops are not remade", flush=True)
finish("test_crops")
