#!/usr/bin/python3
"""Annotated figures tell the truth (issue #21). The figure records what it draws in its
rsv:view chunk ("annotation": the box, the tick labels, the axis names, a scale bar), and the
record is checked against the camera (docs/conventions.md §5) computed here: each tick
lies where its value on an edge of the box projects; every label lies inside the figure and no two labels overlap,
at any size (160 px up); each axis name lies beside the visible part of its edge; a close-up
(a camera inside the box) gets ticks on the edges it sees; and a view that sees no edge gets a
scale bar whose length in pixels is its length in 1/angstrom at the look-at point's depth."""
import json
import math
import os

import h5py
import numpy as np

from rsvtest import check, finish, read_png, run, tmpdir

d = tmpdir()
rng = np.random.default_rng(5)
n = 30000
q = rng.uniform(-10, 10, (n, 3))
data = os.path.join(d, "cube.h5")
with h5py.File(data, "w") as f:
    for k, col in zip(("qx", "qy", "qz"), q.T):
        f["entry/data/" + k] = col
    f["entry/data/intensity"] = rng.uniform(1, 1000, n)


def figure(name, *args):
    out = os.path.join(d, name)
    rc, _, err = run("render", data, "--threshold", "0", "--radius", "0.5", "--annotate", "-o", out, "--quiet", *args)
    check(rc == 0, f"render {name}: exit {rc}: {err[-300:]}")
    if rc:
        return None
    return json.loads(read_png(out)[1]["rsv:view"])


def camera(v):
    """docs/conventions.md §5: f, u = normalize(z - (z.f) f) (+y when f is along z), r = f x u."""
    f = np.array(v["forward"], float)
    f /= np.linalg.norm(f)
    up = np.array([0.0, 0, 1])
    u = up - up.dot(f) * f
    if np.linalg.norm(u) < 1e-9:
        up = np.array([0.0, 1, 0])
        u = up - up.dot(f) * f
    u /= np.linalg.norm(u)
    return f, u, np.cross(f, u)


def project(v, p):
    """Figure pixels of absolute point p (None behind the eye)."""
    f, u, r = camera(v)
    e = np.array(v["eye"], float)
    w, h = v["width"], v["height"]
    t = math.tan(math.radians(v["fov"]) / 2)
    x = p - e
    z = x.dot(f)
    if z <= 0:
        return None
    return np.array([v["offset"][0] + (x.dot(r) / (z * t * w / h) + 1) * w / 2,
                     v["offset"][1] + (1 - x.dot(u) / (z * t)) * h / 2])


def seg_dist(p, s):
    a, b = np.array(s[:2]), np.array(s[2:])
    t = np.clip((p - a).dot(b - a) / max((b - a).dot(b - a), 1e-12), 0, 1)
    return np.linalg.norm(p - (a + t * (b - a)))


def box_dist(box, s):
    """How far a label's box lies from a segment (0 if they touch)."""
    x0, y0, x1, y1 = box
    pts = [np.array(p) for p in ((x0, y0), (x1, y0), (x0, y1), (x1, y1), ((x0 + x1) / 2, (y0 + y1) / 2))]
    return min(seg_dist(p, s) for p in pts)


def check_figure(what, v, want_ticks=0, want_names=0, m=None):
    """m: the frame's matrix (h, k, l to Q: 2 pi UB) of a figure in h, k, l; None: Q."""
    a = v.get("annotation", {})
    letters = "xyz" if m is None else "hkl"
    M = np.eye(3) if m is None else m
    check(a.get("box", {}).get("axes") == ("q" if m is None else "hkl"), f"{what}: the box's axes: {a.get('box')}")
    ticks, names = a.get("ticks", []), a.get("names", [])
    fw, fh = v["figure"]
    ox, oy = v["offset"]
    labels = [t["box"] for t in ticks] + [nm["box"] for nm in names]
    if "scale_bar" in a:
        labels.append(a["scale_bar"]["box"])
    inside = all(0 <= b[0] and 0 <= b[1] and b[2] <= fw and b[3] <= fh for b in labels)
    check(inside, f"{what}: every label inside the {fw}x{fh} figure: {labels}")
    overlaps = [(i, j) for i in range(len(labels)) for j in range(i) if
                labels[i][0] < labels[j][2] and labels[j][0] < labels[i][2] and
                labels[i][1] < labels[j][3] and labels[j][1] < labels[i][3]]
    check(not overlaps, f"{what}: no two labels overlap: {[(labels[i], labels[j]) for i, j in overlaps]}")
    # tick labels keep off the box's edges as drawn (clipped to the image)
    def meets(seg, b):
        (x0, y0, x1, y1), (bx0, by0, bx1, by1) = seg, b
        for t in np.linspace(0, 1, 400):
            x, y = x0 + t * (x1 - x0), y0 + t * (y1 - y0)
            if bx0 < x < bx1 and by0 < y < by1:
                return True
        return False
    crossed = [(t["axis"], t["text"]) for t in ticks for seg in a.get("edges", []) if meets(seg, t["box"])]
    check(not crossed, f"{what}: tick labels crossed by an edge: {crossed}")
    # labels of two axes keep 7 px apart, so that two numbers never read as one
    tagged = [(t["axis"], t["box"]) for t in ticks] + [(nm["axis"], nm["box"]) for nm in names]
    close = [(x, y) for i, (x, b) in enumerate(tagged) for j, (y, c) in enumerate(tagged) if j < i and x != y and
             b[0] < c[2] + 6.9 and c[0] < b[2] + 6.9 and b[1] < c[3] + 6.9 and c[1] < b[3] + 6.9]
    check(not close, f"{what}: labels of two axes within 7 px: {close}")
    lo, hi = np.array(a["box"]["lo"]), np.array(a["box"]["hi"])
    for t in ticks:
        ax = letters.index(t["axis"])
        at = np.array(t["at"])
        check(ox <= at[0] <= ox + v["width"] and oy <= at[1] <= oy + v["height"],
              f"{what}: tick {t['axis']}={t['text']} lies on the image: {at}")
        check(lo[ax] - 1e-9 <= t["value"] <= hi[ax] + 1e-9 and float(t["text"]) == t["value"],
              f"{what}: tick {t['axis']}={t['text']} within the box: {t['value']} in [{lo[ax]}, {hi[ax]}]")
        best = math.inf  # the edge of that axis where the value projects to the tick
        others = [k for k in range(3) if k != ax]
        for c0 in (lo, hi):
            for c1 in (lo, hi):
                p = np.zeros(3)
                p[ax] = t["value"]
                p[others[0]], p[others[1]] = c0[others[0]], c1[others[1]]
                s = project(v, M @ p)
                if s is not None:
                    best = min(best, np.linalg.norm(s - at))
        check(best < 0.01, f"{what}: tick {t['axis']}={t['text']} at {at} is where its value projects ({best:.3g} px off)")
        nm = [x for x in names if x["axis"] == t["axis"]]
        check(nm and seg_dist(at, nm[0]["edge"]) < 0.01, f"{what}: tick {t['axis']}={t['text']} on its named edge")
    for nm in names:
        e = nm["edge"]
        on_image = all(ox - 0.01 <= e[k] <= ox + v["width"] + 0.01 for k in (0, 2)) and \
            all(oy - 0.01 <= e[k] <= oy + v["height"] + 0.01 for k in (1, 3))
        check(on_image, f"{what}: {nm['text']}'s edge is in view: {e}")
        check(box_dist(nm["box"], e) < 90, f"{what}: {nm['text']} beside its edge: {box_dist(nm['box'], e):.0f} px")
    per_axis = {x: sum(t["axis"] == x for t in ticks) for x in letters}
    check(sum(c > 0 for c in per_axis.values()) >= want_ticks, f"{what}: ticks on {want_ticks}+ axes: {per_axis}")
    check(len(names) >= want_names, f"{what}: {want_names}+ axis names: {[x['text'] for x in names]}")
    return a


# the default view, from small to large: everything labelled, nothing overlapping
for size, axes in (("160x160", 2), ("200x200", 3), ("200x120", 2), ("512x512", 3), ("900x600", 3)):
    v = figure(f"default-{size}.png", "--size", size)
    if v:
        a = check_figure(f"default {size}", v, want_ticks=axes, want_names=3)
        check("scale_bar" not in a, f"default {size}: no scale bar when the edges are in view")

# a given grid spacing: ticks at its multiples from GRID_BASE, thinned where dense
cfg = os.path.join(d, "grid.txt")
with open(cfg, "w") as f:
    f.write("GRID_SPACING=0.5\n")
v = figure("grid.png", "--size", "400x400", "--config", cfg)
if v:
    a = check_figure("--grid-spacing 0.5", v, want_ticks=3, want_names=3)
    vals = [t["value"] for t in a["ticks"]]
    check(all(abs(x / 0.5 - round(x / 0.5)) < 1e-9 for x in vals), f"ticks at multiples of 0.5: {vals}")

# close-ups: a camera inside the box near a corner sees the three edges that meet there
for size in ("600x600", "200x200"):
    v = figure(f"corner-{size}.png", "--size", size, "--eye", "7,7,7", "--look-at", "9.5,9,9.5")
    if v:
        a = check_figure(f"close-up {size}", v, want_ticks=2, want_names=2)
        check("scale_bar" not in a, f"close-up {size}: ticks, no scale bar")

# in h, k, l (--ub, a skewed lattice): the smallest box in h, k, l around the samples, a
# parallelepiped in Q; ticks in r.l.u. where their h, k, l project; the axes named h, k, l
ub = np.array([[0.2, 0.03, 0.0], [0.0, 0.17, 0.02], [0.01, 0.0, 0.15]])
M = 2 * np.pi * ub
hk = q @ np.linalg.inv(M).T  # every sample's h, k, l
for size in ("512x512", "300x200"):
    v = figure(f"hkl-{size}.png", "--size", size, "--ub", ",".join(map(str, ub.ravel())), "--eye", "-40,-55,30",
               "--look-at", "0,0,0")
    if v:
        a = check_figure(f"hkl {size}", v, want_ticks=3 if size == "512x512" else 2, want_names=3, m=M)
        lo, hi = np.array(a["box"]["lo"]), np.array(a["box"]["hi"])
        check(np.allclose(lo, hk.min(0), atol=1e-5) and np.allclose(hi, hk.max(0), atol=1e-5),
              f"hkl {size}: the box is the samples' in h, k, l: {lo} {hi} vs {hk.min(0)} {hk.max(0)}")
        check(sorted(x["text"] for x in a["names"]) == ["h (r.l.u.)", "k (r.l.u.)", "l (r.l.u.)"],
              f"hkl {size}: the names: {[x['text'] for x in a['names']]}")
rc, _, err = run("render", data, "--ub", ",".join(map(str, ub.ravel())), "-o", os.path.join(d, "x.png"), "--quiet")
check(rc == 2 and "--annotate" in err, f"--ub without --annotate: a usage error: {rc} {err[-200:]}")
rc, _, err = run("render", data, "--ub", "1,0,0,0,1,0,0,0,0", "--annotate", "-o", os.path.join(d, "x.png"), "--quiet")
check(rc == 2 and "singular" in err, f"a singular --ub: {rc} {err[-200:]}")

# inside, looking at a face's middle: no edge in view, a scale bar instead
v = figure("inside.png", "--size", "300x240", "--eye", "0,0,0", "--look-at", "2,0,0", "--fov", "30")
if v:
    a = check_figure("inside", v)
    check(not a.get("ticks") and not a.get("names"), f"inside: no ticks or names without an edge: {a}")
    bar = a.get("scale_bar")
    check(bar is not None, "inside: a scale bar")
    if bar:
        x0, _, x1, _ = bar["edge"]
        depth = 0.5 * (0 + a["box"]["hi"][0])  # the box's middle on the central ray, from the eye at 0
        want = bar["length"] * 300 / (2 * depth * math.tan(math.radians(15)) * 300 / 240)
        check(abs(bar["depth"] - depth) < 1e-6 and abs((x1 - x0) - want) < 0.01,
              f"inside: the bar is {x1 - x0:.2f} px for {bar['length']} at depth {bar['depth']}: expected {want:.2f} at {depth}")
        # the same view with a longer forward vector: the same bar (it depends on the box, not |forward|)
        v2 = figure("inside-long.png", "--size", "300x240", "--eye", "0,0,0", "--forward", "7,0,0", "--fov", "30")
        b2 = v2 and v2.get("annotation", {}).get("scale_bar")
        check(b2 is not None and b2["edge"] == bar["edge"] and b2["length"] == bar["length"],
              f"inside: --forward's length does not change the bar: {b2} vs {bar}")
        check(0.1 * 300 <= x1 - x0 <= 0.5 * 300, f"inside: the bar is a fraction of the image: {x1 - x0:.0f} px")

finish("test_figure")
