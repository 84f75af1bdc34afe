#!/usr/bin/python3
"""rsv simulate against an independent reading of its geometry (numpy, from the metadata the
file carries): Q of every pixel, every sample on its frame's rotated Ewald sphere
|Q + k r_i| = k to 1e-6 relative, frames as curved layers spaced wider than the pixels,
module gaps, determinism for a seed, and the physics each preset promises."""
import os

import h5py
import numpy as np

from rsvtest import check, finish, info_json, run, tmpdir

d = tmpdir()


def simulate(name, *args):
    path = os.path.join(d, name)
    run("simulate", *args, "-o", path, check_rc=0)
    return path


def attr(obj, name):
    v = obj.attrs[name]
    return v.decode() if isinstance(v, bytes) else str(v)


def read(path):
    with h5py.File(path, "r") as f:
        g = f["/entry/data"]
        check(attr(g, "NX_class") == "NXdata" and attr(g, "signal") == "intensity",
              f"{path}: NXdata attributes")
        check(attr(f["/entry"], "NX_class") == "NXentry", f"{path}: NXentry")
        check(attr(g["qx"], "units") == "1/angstrom", f"{path}: units")
        data = {k: g[k][()] for k in ("qx", "qy", "qz", "intensity", "frame")}
        det = f["/entry/instrument/detector"]
        meta = {k: float(det[k][()]) for k in det}
        meta["wavelength"] = float(f["/entry/instrument/source/wavelength"][()])
        s = f["/entry/sample"]
        meta.update({k: float(s[k][()]) for k in s if s[k].shape == ()})
    return data, meta


def in_gap(col, row):
    return (col % (487 + 7) >= 487) | (row % (195 + 17) >= 195)


def expected_q(meta):
    """Q of every active pixel of every frame, written from the documented geometry."""
    cols, rows = int(meta["columns"]), int(meta["rows"])
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    c, r = c.ravel(), r.ravel()
    if meta["module_gaps"]:
        keep = ~in_gap(c, r)
        c, r = c[keep], r[keep]
    tth = np.radians(meta["two_theta"])
    arm = np.array([np.cos(tth), 0, np.sin(tth)])
    e_col = np.array([-np.sin(tth), 0, np.cos(tth)])
    e_row = np.array([0, 1, 0])
    px = meta["x_pixel_size"]
    pos = (meta["distance"] * arm[None, :] + ((c - meta["beam_center_x"]) * px)[:, None] * e_col
           + ((r - meta["beam_center_y"]) * px)[:, None] * e_row)
    dhat = pos / np.linalg.norm(pos, axis=1)[:, None]
    k = 2 * np.pi / meta["wavelength"]
    q_lab = k * (dhat - np.array([1, 0, 0]))
    out = []
    for f in range(int(meta["frames"])):
        w = np.radians(meta["omega_start"] + f * meta["omega_step"])
        rot = np.array([[np.cos(w), 0, np.sin(w)], [0, 1, 0], [-np.sin(w), 0, np.cos(w)]])
        out.append(q_lab @ rot.T)
    return np.concatenate(out), k


def check_geometry(path, label):
    data, meta = read(path)
    q = np.stack([data["qx"], data["qy"], data["qz"]], axis=1).astype(float)
    want, k = expected_q(meta)
    check(q.shape == want.shape, f"{label}: {q.shape[0]} samples, expected {want.shape[0]}")
    if q.shape != want.shape:
        return data, meta
    err = np.abs(q - want).max()
    check(err < 1e-9 * k, f"{label}: Q differs from the geometry by {err:g}")
    per_frame = q.shape[0] // int(meta["frames"])
    frames = np.repeat(np.arange(int(meta["frames"])), per_frame)
    check(np.array_equal(data["frame"], frames), f"{label}: frame column")
    # Every sample on its frame's Ewald sphere: |Q + k r_i'| = k, r_i' = R(omega) x.
    w = np.radians(meta["omega_start"] + frames * meta["omega_step"])
    centre = k * np.stack([np.cos(w), np.zeros_like(w), -np.sin(w)], axis=1)
    rel = np.abs(np.linalg.norm(q + centre, axis=1) - k) / k
    check(rel.max() < 1e-6, f"{label}: off the Ewald sphere by {rel.max():g} (relative)")
    return data, meta


# 1. The geometry of each preset (few frames; the sparse detector at full size for its gaps).
for preset, frames in (("film", 2), ("film-small", 3), ("powder", 2), ("sparse", 1)):
    path = simulate(f"{preset}.h5", "--preset", preset, "--frames", frames)
    data, meta = check_geometry(path, preset)
    n = data["qx"].size // frames
    if preset == "sparse":
        check(n == 24 * 487 * 195, f"sparse: {n} samples a frame, expected 24 Pilatus modules")
        check(np.mean(data["intensity"] < 10) >= 0.999,
              f"sparse: only {np.mean(data['intensity'] < 10):.5f} of samples below 10")
    if preset in ("film", "film-small") and frames >= 2:
        # Layer spacing (same pixel, next frame) exceeds the in-layer spacing (next pixel).
        q = np.stack([data["qx"], data["qy"], data["qz"]], axis=1)
        cols = int(meta["columns"])
        mid = (int(meta["rows"]) // 2) * cols + cols // 2
        in_layer = np.linalg.norm(q[mid + 1] - q[mid])
        between = np.linalg.norm(q[mid + n] - q[mid])
        check(between > in_layer, f"{preset}: layer spacing {between:g} <= pixel {in_layer:g}")

# 2. The full film preset: ~5.7 M samples, reported by rsv info.
film = simulate("film-full.h5", "--preset", "film")
info = info_json(film, "--no-spacing")
if info:
    check(info["samples"]["read"] == 487 * 195 * 60, f"film: {info['samples']['read']} samples")
    check(info["frames_known"], "film: frames known")

# 3. Determinism: same seed -> same file content, any thread count; another seed differs.
a = simulate("a.h5", "--preset", "film-small", "--frames", "2", "--seed", "5")
b = simulate("b.h5", "--preset", "film-small", "--frames", "2", "--seed", "5", "--threads", "1")
c = simulate("c.h5", "--preset", "film-small", "--frames", "2", "--seed", "6")
da, db, dc = read(a)[0], read(b)[0], read(c)[0]
for key in da:
    check(np.array_equal(da[key], db[key]), f"seed 5 twice: {key} differs")
check(np.array_equal(da["qx"], dc["qx"]), "the seed must not move the geometry")
check(not np.array_equal(da["intensity"], dc["intensity"]), "seeds 5 and 6 give the same counts")

# 4. Physics. Thin film: along the rod the film (002) and substrate (002) peaks and thickness
# fringes of period 2 pi / (N c); the strongest sample near the rod.
path = simulate("film-nonoise.h5", "--preset", "film", "--no-noise", "--frames", "60")
data, meta = read(path)
qpar = np.hypot(data["qx"], data["qy"])
rod = qpar < 0.0015
qz, inten = data["qz"][rod], data["intensity"][rod]
order = np.argsort(qz)
qz, inten = qz[order], inten[order]
film_peak = 4 * np.pi / 4.15
sub_peak = 4 * np.pi / 3.905
near_film = np.abs(qz - film_peak) < 0.01
near_mid = np.abs(qz - 0.5 * (film_peak + sub_peak)) < 0.01
check(near_film.any() and near_mid.any(), "film: the scan covers the rod between the peaks")
if near_film.any() and near_mid.any():
    check(inten[near_film].max() > 3 * np.median(inten[near_mid]),
          "film: no film Bragg peak on the rod")
# fringes: local maxima of the rod profile between the peaks, spaced by ~2 pi / (27 c)
bins = np.arange(2.85, 3.19, 0.004)
prof = np.array([inten[(qz >= lo) & (qz < lo + 0.004)].mean() if np.any((qz >= lo) & (qz < lo + 0.004)) else np.nan
                 for lo in bins])
ok = np.isfinite(prof)
peaks = [bins[i] for i in range(1, len(prof) - 1)
         if ok[i - 1] and ok[i] and ok[i + 1] and prof[i] > prof[i - 1] and prof[i] > prof[i + 1]]
spacing = np.diff(peaks)
period = 2 * np.pi / (27 * 4.15)
check(len(peaks) >= 3, f"film: {len(peaks)} fringe maxima on the rod")
if len(spacing):
    check(abs(np.median(spacing) - period) < 0.25 * period,
          f"film: fringe period {np.median(spacing):.4f}, expected {period:.4f}")
top = np.argmax(data["intensity"][data["intensity"] < 1048575])
check(qpar[data["intensity"] < 1048575][top] < 0.01, "film: the strongest sample is off the rod")
hot = np.sum(data["intensity"] == 1048575)
check(hot >= 4 * 60, f"film: {hot} saturated samples, expected the 4 hot pixels in every frame")

# Powder: without noise the counts depend on |Q| only, peaking at the fcc ring radii.
path = simulate("powder-nonoise.h5", "--preset", "powder", "--no-noise", "--frames", "3")
data, meta = read(path)
qn = np.sqrt(data["qx"].astype(float) ** 2 + data["qy"] ** 2 + data["qz"] ** 2)
inten = data["intensity"]
cold = inten < 1048575
order = np.argsort(qn[cold])
jumps = np.abs(np.diff(inten[cold][order])) / (np.abs(inten[cold][order][1:]) + 1)
check(np.percentile(jumps, 99.9) < 0.05, "powder: counts are not a function of |Q| alone")
a = 4.078
for h, k, l in ((1, 1, 1), (2, 0, 0), (2, 2, 0)):
    g = 2 * np.pi * np.sqrt(h * h + k * k + l * l) / a
    on = cold & (np.abs(qn - g) < 0.005)
    off = cold & (np.abs(qn - g - 0.06) < 0.005)
    if on.any() and off.any():
        check(inten[on].mean() > 5 * inten[off].mean(), f"powder: no ring at {h}{k}{l}")
    else:
        check(False, f"powder: the detector misses the {h}{k}{l} ring at |Q| = {g:.3f}")

# 5. Options: float32 coordinates and compressed datasets load with the same counts.
for opts in (["--float32"], ["--compress"]):
    p = simulate("opt.h5", "--preset", "film-small", "--frames", "2", *opts)
    with h5py.File(p) as f:
        dt = f["/entry/data/qx"].dtype
        comp = f["/entry/data/qx"].compression
    check((dt == np.float32) == (opts == ["--float32"]), f"{opts}: qx dtype {dt}")
    check((comp == "gzip") == (opts == ["--compress"]), f"{opts}: compression {comp}")
    info = info_json(p, "--no-spacing")
    check(info and info["samples"]["kept"] == 244 * 98 * 2, f"{opts}: rsv info counts")

# 6. Writing over an existing file replaces it atomically and leaves no temporary behind.
p = os.path.join(d, "again.h5")
open(p, "w").write("old")
simulate("again.h5", "--preset", "film-small", "--frames", "1")
check(h5py.is_hdf5(p), "overwritten output is not the new HDF5 file")
check(not any(".rsv-tmp-" in n for n in os.listdir(d)), f"temporary files left: {os.listdir(d)}")
finish("test_simulate")
