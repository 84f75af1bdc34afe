#!/usr/bin/python3
"""The first image on any data (issue #20): `rsv render FILE -o out.png` with nothing else.

For the `crystal` preset (a sparse lattice of spots over isolated 1-2 count noise pixels,
where the simulator's UB matrix says where every spot is), the other presets and the two real
data sets (../shared/data, else the repository's crops in data/): the default image shows
the strongest features, each projected through the camera recorded in the PNG's rsv:view
chunk (docs/conventions.md §5), and its lit fraction stays small (no empty and no opaque
frame). Spots must stand out of the ring around them; extended
features (a rod, a shell, one large peak) must be lit where they are. Also: the settings line,
the analysis's stability under changes of the threshold, and MIP's background."""
import json
import os
import sys

import h5py
import numpy as np
from scipy.spatial import cKDTree

from rsvtest import check, finish, read_png, real_data, run, tmpdir

FLAVOUR = sys.argv[4] if len(sys.argv) > 4 else "plain"
d = tmpdir()


def project(view, pts):
    """Pixel (i, j) of points through docs/conventions.md §5's camera; nan behind the eye."""
    e, f = np.array(view["eye"]), np.array(view["forward"], dtype=float)
    f /= np.linalg.norm(f)
    z = np.array([0.0, 0, 1])
    if abs(abs(f @ z) - 1) < 1e-12:
        z = np.array([0.0, 1, 0])
    u = z - (z @ f) * f
    u /= np.linalg.norm(u)
    r = np.cross(f, u)
    W, H = view["width"], view["height"]
    t = np.tan(np.radians(view["fov"]) / 2)
    rel = pts - e
    depth = rel @ f
    x = (rel @ r) / (depth * t) / (W / H)
    y = (rel @ u) / (depth * t)
    i = (x + 1) * W / 2 - 0.5
    j = (1 - y) * H / 2 - 0.5
    bad = depth <= 0
    i[bad] = np.nan
    j[bad] = np.nan
    return i, j


def luminance(rgb):
    return 0.2126 * rgb[..., 0] + 0.7152 * rgb[..., 1] + 0.0722 * rgb[..., 2]


def stands_out(lum, i, j):
    """A spot shows where its brightest pixel within 1.5 px of its centre outshines the ring
    4-8 px around it: by 12/255 and by half the ring's median."""
    H, W = lum.shape
    yy, xx = np.mgrid[0:H, 0:W]
    rr = np.hypot(xx - i, yy - j)
    core, ring = lum[rr <= 1.5], lum[(rr >= 4) & (rr <= 8)]
    if core.size == 0 or ring.size == 0:
        return False
    m = np.median(ring)
    return core.max() >= m + 12 and core.max() >= 1.5 * m


def lit_at(lum, i, j):
    """An extended feature shows where the pixels within 1.5 px of it are lit (>= 12/255)."""
    H, W = lum.shape
    yy, xx = np.mgrid[0:H, 0:W]
    core = lum[np.hypot(xx - i, yy - j) <= 1.5]
    return core.size > 0 and core.max() >= 12


def load(path):
    with h5py.File(path) as f:
        g = f["/entry/data"]
        q = np.stack([g[k][()].astype(float) for k in ("qx", "qy", "qz")], axis=1)
        inten = g["intensity"][()].astype(float)
        ub = f["/entry/sample/ub_matrix"][()] if "/entry/sample/ub_matrix" in f else None
    return q, inten, ub


def strongest_reflections(q, inten, ub, n):
    """The simulator's spots G = UB (h, k, l) that were measured, strongest first: each's
    strength is the largest intensity within 0.06 1/A of G."""
    keep = inten >= 3
    tree = cKDTree(q[keep])
    gmax = np.abs(q).max() + 1
    hmax = int(np.ceil(gmax / np.linalg.norm(ub, axis=0).min()))
    hkl = np.array(np.meshgrid(*[np.arange(-hmax, hmax + 1)] * 3)).reshape(3, -1).T
    G = hkl @ ub.T
    G = G[np.all((G >= q.min(axis=0)) & (G <= q.max(axis=0)), axis=1)]
    strength = np.zeros(len(G))
    for k, near in enumerate(tree.query_ball_point(G, 0.06)):
        strength[k] = inten[keep][near].max() if near else 0
    order = np.argsort(-strength)
    order = order[strength[order] > 0][:n]
    return G[order], strength[order]


def strongest_maxima(q, inten, n, sep):
    """The n strongest local maxima of the samples, at least `sep` apart (greedy)."""
    order = np.argsort(-inten)[:200000]
    kept = []
    for k in order:
        p = q[k]
        if all(np.linalg.norm(p - c) >= sep for c in kept):
            kept.append(p)
            if len(kept) == n:
                break
    return np.array(kept)


def default_render(name, data, size=None):
    out = os.path.join(d, name + ".png")
    args = ["render", data, "-o", out, "--quiet"] + (["--size", size] if size else [])
    rc, _, err = run(*args)
    check(rc == 0, f"{name}: the default render works: {err[-400:]}")
    check("rsv render: chose --threshold" in err and "--radius" in err and "--tf-range" in err
          and "--eye" in err, f"{name}: the chosen settings are printed as flags: {err[-400:]}")
    if rc != 0:
        return None, None
    px, text = read_png(out)
    rgb = px[..., :3]
    check("rsv:view" in text, f"{name}: the PNG carries its rsv:view chunk")
    return luminance(rgb), json.loads(text.get("rsv:view", "{}"))


def judge(name, lum, view, pts, spots, lit_max, need=0.9):
    i, j = project(view, pts)
    H, W = lum.shape
    inside = np.isfinite(i) & (i >= 0) & (i < W) & (j >= 0) & (j < H)
    test = stands_out if spots else lit_at
    shown = sum(test(lum, i[k], j[k]) for k in range(len(pts)) if inside[k])
    lit = float((lum >= 12).mean())
    print(f"{name}: {shown} of {len(pts)} features shown ({inside.sum()} in the frame), "
          f"{100 * lit:.2f} % of pixels lit")
    check(shown >= need * len(pts), f"{name}: {shown} of {len(pts)} strongest features shown (need {need:.0%})")
    check(1e-4 < lit < lit_max, f"{name}: lit fraction {lit:.4f} not in (1e-4, {lit_max})")


# ---- the crystal preset: the simulator knows every spot ----
frames = "120" if FLAVOUR == "plain" else "48"  # (sanitized builds are ~10x slower)
crystal = os.path.join(d, "crystal.h5")
run("simulate", "--preset", "crystal", "--frames", frames, "-o", crystal, check_rc=0)
q, inten, ub = load(crystal)
check(ub is not None, "crystal: the file holds /entry/sample/ub_matrix")
check(inten.min() >= 1, "crystal: only pixels with counts >= 1 are written")
lum, view = default_render("crystal", crystal)
if lum is not None:
    G, strength = strongest_reflections(q, inten, ub, 100000)
    check(len(G) >= (100 if FLAVOUR == "plain" else 40), f"crystal: {len(G)} measured reflections")
    judge("crystal", lum, view, G[:100], True, 0.10)
    # and the weak ones too (down to a few counts above the threshold): the old defaults (the
    # radius from every sample, no threshold, the ramp from s = 0.15) showed 83 % of them
    weak = strength >= 3 * view.get("threshold", 1)
    judge("crystal (all measured)", lum, view, G[weak], True, 0.10)
    check(view.get("threshold", 0) > np.median(inten), "crystal: the threshold is above the background")

# the analysis is stable under the threshold (docs/suggest.md states the bound: 15 % for
# thresholds below the bright level the spacing is probed at)
radii = []
for t in (0, 2, 3, 5):
    rc, _, err = run("info", crystal, "--threshold", t, "--json")
    if rc == 0:
        radii.append(json.loads(_)["chosen"]["radius"])
check(len(radii) == 4 and max(radii) <= 1.15 * min(radii),
      f"crystal: the chosen radius moves by at most 15 % over thresholds 0-5: {radii}")

# MIP: the background where no sample is within r (no box painted in the lowest colour)
out = os.path.join(d, "crystal-mip.png")
rc, _, err = run("render", crystal, "-o", out, "--mode", "mip", "--quiet")
if rc == 0:
    lum_mip = luminance(read_png(out)[0][..., :3])
    check((lum_mip >= 12).mean() < 0.10 and (lum_mip == 0).mean() > 0.5,
          f"crystal: MIP shows the background where nothing is: lit {(lum_mip >= 12).mean():.3f}, "
          f"black {(lum_mip == 0).mean():.3f}")

# ---- the other presets: extended features (a rod with fringes, shells) ----
for preset, extra, lit_max in (("film-small", [], 0.4), ("powder", ["--frames", "6"], 0.6)):
    path = os.path.join(d, preset + ".h5")
    run("simulate", "--preset", preset, *extra, "-o", path, check_rc=0)
    q, inten, _ub = load(path)
    lum, view = default_render(preset, path)
    if lum is not None:
        keep = inten < 1e6  # hot pixels (saturated in every frame) are not a feature
        diag = np.linalg.norm(q.max(axis=0) - q.min(axis=0))
        judge(preset, lum, view, strongest_maxima(q[keep], inten[keep], 20, 0.05 * diag), False, lit_max)

# ---- the real data sets (the full files of ../shared/data, else the repository's crops,
# on which the same checks hold: rsvtest.real_data) ----
au, _full = real_data("au111-34idc.h5", crop_ok=True)
zr, _full = real_data("zr-dac-1idc.h5", crop_ok=True)
if au:
    q, inten, _ = load(au)
    lum, view = default_render("au111", au)
    if lum is not None:
        diag = np.linalg.norm(q.max(axis=0) - q.min(axis=0))
        judge("au111", lum, view, strongest_maxima(q, inten, 10, 0.05 * diag), False, 0.4)
if zr:
    q, inten, _ = load(zr)
    lum, view = default_render("zr", zr, "1024x1024")
    if lum is not None:
        # the Bragg spots: the strongest local maxima, 0.3 1/A apart (the spots are ~0.1 wide)
        judge("zr", lum, view, strongest_maxima(q, inten, 100, 0.3), True, 0.10)

finish("test_first_image")
