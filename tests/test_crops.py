#!/usr/bin/python3
"""The real example data shipped in data/ (data/README.md): each crop is there, is the file
data/README.md describes (its SHA-256 and sample count), has its license beside it, and
loads with `rsv info` (counts, bounds and intensity range as h5py reads them, frames for
Zr). Where the full files of ../shared/data are present, scripts/make-crops.py makes the
same content again from them. A missing crop fails: the tests of real data fall back to these
files when ../shared/data is absent. And the README's example commands, which use the crops,
run as a fresh clone has them (from a scratch directory holding only data/ and docs/), each
writing its output; the README's links name files that exist."""
import hashlib
import os
import re
import shlex
import subprocess

import h5py
import numpy as np

from rsvtest import CROPS, DATA, RSV, SHARED, check, fail, finish, info_json, tmpdir

ROOT = os.path.dirname(DATA)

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

# the crops are what scripts/make-crops.py makes from the full files: the same datasets,
# values and attributes (and here the same bytes; another HDF5 or zlib may lay them out
# differently, so bytes are only reported)
def content(path):
    items = {}
    with h5py.File(path) as f:
        def visit(name, obj):
            value = obj[()].tobytes() if isinstance(obj, h5py.Dataset) else None
            items[name] = (value, {k: np.asarray(v).tobytes() for k, v in obj.attrs.items()})
        visit("/", f)
        f.visititems(visit)
    return items


if all(os.path.exists(os.path.join(SHARED, name)) for name in CROPS):
    out = tmpdir()
    script = os.path.join(ROOT, "scripts", "make-crops.py")
    p = subprocess.run(["/usr/bin/python3", script, SHARED, out], capture_output=True, text=True,
                       timeout=300)
    check(p.returncode == 0, f"make-crops.py: exit {p.returncode}: {p.stderr.strip()}")
    for name, crop in CROPS.items():
        made, shipped = os.path.join(out, crop), os.path.join(DATA, crop)
        if p.returncode != 0 or not os.path.exists(shipped):
            continue
        check(os.path.exists(made) and content(made) == content(shipped),
              f"{crop}: scripts/make-crops.py makes other content from {SHARED}/{name}")
        print(f"{crop}: remade from {SHARED}/{name}: "
              f"{'the same bytes' if sha256(made) == sha256(shipped) else 'the same content, other bytes'}")
else:
    print(f"NOTE: {SHARED} lacks the full files: the crops are not remade", flush=True)

# the README's examples: every `build/rsv ...` line of its sh blocks but `serve` (which stays)
readme = open(os.path.join(ROOT, "README.md"), encoding="utf-8").read()
commands = [line.split("  #")[0].strip() for block in re.findall(r"```sh\n(.*?)```", readme, re.S)
            for line in block.splitlines() if line.startswith("build/rsv ")]
check(len(commands) >= 5, f"README: {len(commands)} example commands found")
scratch = tmpdir()
for name in ("data", "docs"):
    os.symlink(os.path.join(ROOT, name), os.path.join(scratch, name))
for command in commands:
    args = shlex.split(command)
    if args[1] == "serve":
        continue
    p = subprocess.run([RSV, *args[1:]], cwd=scratch, capture_output=True, text=True, timeout=600)
    check(p.returncode == 0, f"README: `{command}`: exit {p.returncode}: {p.stderr.strip()[-300:]}")
    out = args[args.index("-o") + 1] if "-o" in args else None
    if out and p.returncode == 0:
        path = os.path.join(scratch, out)
        check(os.path.exists(path) and os.path.getsize(path) > 0, f"README: `{command}` wrote no {out}")
# its links
for link in re.findall(r"\]\(([^)#]+)", readme):
    if "://" in link:
        continue
    check(os.path.exists(os.path.join(ROOT, link)), f"README links {link}, which does not exist")
finish("test_crops")
