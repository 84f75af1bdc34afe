#!/usr/bin/python3
"""Makes the small real examples in data/ from the full measurements in ../shared/data.

Usage: scripts/make-crops.py [SOURCE_DIR [OUT_DIR]]
       (defaults: ../shared/data next to the checkout, and data/ in it)

The crops (data/README.md has the provenance):

* data/au111-crop.h5 from au111-34idc.h5 (the Au(111) Bragg peak, APS 34-ID-C): every
  sample inside the closed axis-aligned cube of half-width AU_HALF_WIDTH = 0.02 1/A centred
  on the brightest sample (|Qx - Qx_peak| <= 0.02 and the same for Qy and Qz). That keeps
  the peak's core, the inner half of its facet streaks and their thickness fringes.
* data/zr-crop.h5 from zr-dac-1idc.h5 (alpha-Zr and diamond anvils, APS 1-ID-C): every
  sample of the first wedge, frames 0-49 (omega -115 to -65 deg); the frame column and its
  per-frame omega attributes are kept for those frames.

Samples keep their order, values and types (float32 Q and intensity, int32 frame); the
NeXus layout (/entry/data/{qx,qy,qz,intensity[,frame]}, signal="intensity", units) and the
attributes of the source are copied, and the entry gains `crop` (the rule above) and
`crop_source_sha256`. Datasets are chunked (65536) with shuffle + gzip level 9 and no
timestamps, so the same source gives the same bytes (with the same h5py, HDF5 and zlib).
The source files' SHA-256 is checked against the one recorded below: another version of a
source is an error.
"""
import hashlib
import os
import sys

import h5py
import numpy as np

AU_HALF_WIDTH = 0.02  # 1/A
ZR_FRAMES = (0, 50)   # [first, last + 1)
CHUNK = 65536

SOURCES = {
    "au111-34idc.h5": "fcbfe30417313e92e74eef4b0eebc9fce11482bdf956470f3adaf4f190529582",
    "zr-dac-1idc.h5": "5e8bfda7ed1a1f57f10f9fb312db0f518f274f3c9000df42f298293b311c94a1",
}


def sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def copy_attrs(src, dst, skip=()):
    for k, v in src.attrs.items():
        if k not in skip:
            dst.attrs[k] = v


def untimed_file(path):
    """A new HDF5 file whose root group records no modification times."""
    fcpl = h5py.h5p.create(h5py.h5p.FILE_CREATE)
    fcpl.set_obj_track_times(False)
    return h5py.File(h5py.h5f.create(path.encode(), h5py.h5f.ACC_TRUNC, fcpl=fcpl))


def untimed_group(parent, name):
    gcpl = h5py.h5p.create(h5py.h5p.GROUP_CREATE)
    gcpl.set_obj_track_times(False)
    h5py.h5g.create(parent.id, name.encode(), gcpl=gcpl)
    return parent[name]


def write_crop(src_path, out_path, keep, rule, digest, frame_slice=None):
    """Writes the samples `keep` (a boolean mask) of src_path's /entry/data to out_path."""
    tmp = out_path + ".tmp"
    with h5py.File(src_path, "r") as src, untimed_file(tmp) as out:
        copy_attrs(src, out)
        entry = untimed_group(out, "entry")
        copy_attrs(src["entry"], entry)
        entry.attrs["title"] = src["entry"].attrs["title"] + " [crop: " + rule + "]"
        entry.attrs["crop"] = rule
        entry.attrs["crop_source_sha256"] = digest
        sdata = src["entry/data"]
        data = untimed_group(entry, "data")
        copy_attrs(sdata, data)
        n = int(keep.sum())
        for name in ("qx", "qy", "qz", "intensity", "frame"):
            if name not in sdata:
                continue
            values = sdata[name][()][keep]
            ds = data.create_dataset(name, data=values, dtype=sdata[name].dtype,
                                     chunks=(min(n, CHUNK),), compression="gzip",
                                     compression_opts=9, shuffle=True, track_times=False)
            for k, v in sdata[name].attrs.items():
                if frame_slice is not None and name == "frame" and isinstance(v, np.ndarray):
                    v = v[frame_slice[0]:frame_slice[1]]
                ds.attrs[k] = v
    os.replace(tmp, out_path)
    return n


def main():
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    src_dir = sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", "shared", "data")
    out_dir = sys.argv[2] if len(sys.argv) > 2 else os.path.join(here, "data")
    os.makedirs(out_dir, exist_ok=True)
    digests = {}
    for name, want in SOURCES.items():
        path = os.path.join(src_dir, name)
        if not os.path.exists(path):
            sys.exit(f"make-crops: {path} is missing (the full measurements live in ../shared/data)")
        digests[name] = sha256(path)
        if digests[name] != want:
            sys.exit(f"make-crops: {path}: SHA-256 {digests[name]}, expected {want} "
                     "(another version of the source: update data/README.md and SOURCES)")

    # Au(111): the cube around the brightest sample
    src = os.path.join(src_dir, "au111-34idc.h5")
    with h5py.File(src, "r") as f:
        g = f["entry/data"]
        q = np.stack([g[k][()] for k in ("qx", "qy", "qz")], axis=1).astype(np.float64)
        inten = g["intensity"][()]
    peak = q[int(np.argmax(inten))]
    keep = np.all(np.abs(q - peak) <= AU_HALF_WIDTH, axis=1)
    rule = (f"samples with |Q - Q_peak| <= {AU_HALF_WIDTH} 1/angstrom on each axis, Q_peak = "
            f"({peak[0]:.6f}, {peak[1]:.6f}, {peak[2]:.6f}) the brightest sample "
            f"(I = {inten.max():g}); {int(keep.sum())} of {len(keep)} samples")
    n = write_crop(src, os.path.join(out_dir, "au111-crop.h5"), keep, rule,
                   digests["au111-34idc.h5"])
    print(f"au111-crop.h5: {rule}")

    # Zr: the first wedge
    src = os.path.join(src_dir, "zr-dac-1idc.h5")
    with h5py.File(src, "r") as f:
        frame = f["entry/data/frame"][()]
        om0 = f["entry/data/frame"].attrs["omega_start_deg"]
        om1 = f["entry/data/frame"].attrs["omega_stop_deg"]
    a, b = ZR_FRAMES
    keep = (frame >= a) & (frame < b)
    rule = (f"frames {a}-{b - 1} (the first wedge, omega {om0[a]:g} to {om1[b - 1]:g} deg); "
            f"{int(keep.sum())} of {len(keep)} samples")
    n = write_crop(src, os.path.join(out_dir, "zr-crop.h5"), keep, rule,
                   digests["zr-dac-1idc.h5"], frame_slice=ZR_FRAMES)
    print(f"zr-crop.h5: {rule}")


if __name__ == "__main__":
    main()
