#!/usr/bin/python3
"""A sample exactly at distance r is not a neighbour (docs/conventions.md §3: within r,
d < r), on every path that estimates (issue #28): `rsv probe` (IDW1, IDW2, kriging; grid and octree), the ray march
(the trace of a ray along a lattice line) and the image-order lists (a 1x1 sum image whose
transfer function is steep around the right answer). Samples lie on a lattice of 0.25 (exact in
float32 about the origin 0), so distances of exactly r = 0.375 (0.375 along an axis, and
sqrt(0.125^2 + 0.25^2 + 0.25^2)) occur; the reference decides d^2 < r^2 in exact rationals."""
import itertools
import math
import os
from fractions import Fraction as F

import numpy as np

from rsvtest import check, finish, run, tmpdir

d = tmpdir()
rng = np.random.default_rng(28)
lattice = [F(k, 4) for k in range(-2, 3)]
samples = [((x, y, z), int(rng.integers(10, 1000))) for x, y, z in itertools.product(lattice, lattice, lattice)]
data = os.path.join(d, "lattice.txt")
with open(data, "w") as f:
    f.write("qx qy qz intensity\n")
    for (x, y, z), i in samples:
        f.write(f"{float(x)!r} {float(y)!r} {float(z)!r} {i}\n")
R = F(3, 8)
imax = max(i for _, i in samples)


def neighbours(p):
    out = []
    for s, i in samples:
        d2 = sum((a - b) ** 2 for a, b in zip(s, p))
        if d2 < R * R:
            out.append((s, i, d2))
    return out


def idw(p, power):
    nb = neighbours(p)
    if not nb:
        return 0.0, 0
    zero = [i for _, i, d2 in nb if d2 == 0]
    if zero:
        return sum(zero) / len(zero), len(nb)
    w = [float(d2) ** (-power / 2) for _, _, d2 in nb]
    return sum(wk * i for wk, (_, i, _) in zip(w, nb)) / sum(w), len(nb)


def kriging(p, kmax=64):
    nb = sorted(neighbours(p), key=lambda t: t[2])[:kmax]
    if not nb:
        return 0.0, 0
    if len(nb) == 1:
        return float(nb[0][1]), 1
    pts = np.array([[float(c) for c in s] for s, _, _ in nb])
    m = len(nb)
    g = lambda h: 1 - np.exp(-h / float(R))
    M = np.ones((m + 1, m + 1))
    M[:m, :m] = g(np.linalg.norm(pts[:, None] - pts[None], axis=-1))
    M[m, m] = 0
    b = np.ones(m + 1)
    b[:m] = g(np.linalg.norm(pts - np.array([float(c) for c in p]), axis=-1))
    try:
        lam = np.linalg.solve(M, b)
    except np.linalg.LinAlgError:
        return idw(p, 1)
    return float(lam[:m] @ np.array([i for _, i, _ in nb])), m


# points with samples at exactly r (and at 0 and at other distances)
probes = [(F(1, 8), F(0), F(0)), (F(-3, 8), F(1, 4), F(0)), (F(1, 8), F(-1, 4), F(1, 4)),
          (F(0), F(0), F(1, 8)), (F(1, 4), F(1, 4), F(1, 4))]
at_r = sum(1 for p in probes for s, _ in samples if sum((a - b) ** 2 for a, b in zip(s, p)) == R * R)
check(at_r >= 20, f"the probes have {at_r} samples at exactly r")
pts = os.path.join(d, "points.csv")
with open(pts, "w") as f:
    for p in probes:
        f.write(",".join(repr(float(c)) for c in p) + "\n")
for interp, ref in (("idw1", lambda p: idw(p, 1)), ("idw2", lambda p: idw(p, 2)), ("kriging", kriging)):
    for index in ("grid", "octree"):
        rc, out, err = run("probe", data, "--points", pts, "--radius", float(R), "--threshold", "0",
                           "--interp", interp, "--index", index)
        rows = [list(map(float, line.split(","))) for line in out.strip().splitlines() if line[:1] not in "#xX"]
        check(rc == 0 and len(rows) == len(probes), f"probe {interp} {index}: {rc} {err[-200:]} {out[:200]}")
        for p, row in zip(probes, rows):
            want, n = ref(p)
            check(row[4] == n and math.isclose(row[3], want, rel_tol=1e-9, abs_tol=1e-9),
                  f"probe {interp} {index} at {tuple(map(float, p))}: {row[3]} from {row[4]:.0f} neighbours, "
                  f"expected {want} from {n} (d < r, samples at exactly r excluded)")

# the ray march: the centre ray of a 1x1 image from (-3, 0, 0) along +x meets the box at
# x = -0.5 and steps 0.125: its points lie on the lattice line y = z = 0, every other one
# between two samples, with samples at exactly r (the eye 2.5 away: the image-order lists
# take samples at least 4 r in front of it, so that they, not the march, serve RSV_LISTS=1)
STEP = F(1, 8)
ray = [(F(-1, 2) + k * STEP, F(0), F(0)) for k in range(9)]
common = ["--radius", float(R), "--step", float(STEP), "--threshold", "0", "--size", "1x1", "--eye", "-3,0,0",
          "--forward", "1,0,0", "--fov", "30", "--skip", "none", "--quiet"]
for index in ("grid", "octree"):
    png = os.path.join(d, f"ray-{index}.png")
    trace = png + ".csv"
    rc, _, err = run("render", data, "-o", png, *common, "--index", index, "--trace-ray", "0,0", "--trace-file", trace)
    check(rc == 0, f"render --trace-ray {index}: {rc} {err[-300:]}")
    if rc:
        continue
    rows = [list(map(float, line.split(","))) for line in open(trace) if line[:1].isdigit() or line[:1] == "-"]
    check(len(rows) == len(ray), f"trace {index}: {len(rows)} points, expected {len(ray)}")
    for p, row in zip(ray, rows):
        want, _ = idw(p, 1)
        check(abs(row[1] - float(p[0])) < 1e-12 and math.isclose(row[4], want, rel_tol=1e-9),
              f"march {index} at x={float(p[0])}: {row[4]}, expected {want} (d < r)")

# the image-order lists and the march, in a sum image: a transfer function whose colour
# climbs steeply around the right mean of s tells a wrong value at a few points
def s_of(v):
    return min(max(math.log(v) / math.log(imax), 0), 1) if v > 1 else 0.0


def mean_s(rule):
    vals = []
    for p in ray:
        nb = [(s, i, sum((a - b) ** 2 for a, b in zip(s, p))) for s, i in samples]
        nb = [t for t in nb if rule(t[2])]
        zero = [i for _, i, d2 in nb if d2 == 0]
        if zero:
            v = sum(zero) / len(zero)
        elif nb:
            w = [float(d2) ** -0.5 for _, _, d2 in nb]
            v = sum(wk * i for wk, (_, i, _) in zip(w, nb)) / sum(w)
        else:
            v = 0
        vals.append(s_of(v))
    return sum(vals) / len(vals)


right, wrong = mean_s(lambda d2: d2 < R * R), mean_s(lambda d2: d2 <= R * R)
half = max(abs(right - wrong), 1e-4)
lo_s, hi_s = max(right - 2 * half, 0.0), min(right + 2 * half, 1.0)
tf = os.path.join(d, "steep.txt")
with open(tf, "w") as f:
    f.write(f"0 0 0 0 255\n{lo_s!r} 0 0 0 255\n{hi_s!r} 255 255 255 255\n1 255 255 255 255\n")


def grey(m):
    u = 0 if m <= lo_s else 1 if m >= hi_s else (m - lo_s) / (hi_s - lo_s)
    return math.floor(255 * u + 0.5)


check(abs(grey(right) - grey(wrong)) >= 60, f"the steep TF tells <= from <: {grey(right)} vs {grey(wrong)}")
from rsvtest import read_png
for index in ("grid", "octree"):
    for lists in ("0", "1"):
        png = os.path.join(d, f"sum-{index}-{lists}.png")
        rc, _, err = run("render", data, "-o", png, *common, "--index", index, "--mode", "sum", "--tf", tf,
                         env={"RSV_LISTS": lists})
        check(rc == 0, f"sum render {index} RSV_LISTS={lists}: {rc} {err[-300:]}")
        if rc == 0:
            got = int(read_png(png)[0][0, 0, 0])
            check(abs(got - grey(right)) <= 1, f"sum {index} RSV_LISTS={lists}: grey {got}, expected {grey(right)} "
                                               f"(with samples at exactly r: {grey(wrong)})")

# the median filter's neighbourhood (MEDIAN_RADIUS 0.25, the lattice's spacing) is within r
# too: each sample's holds only itself, so none is dropped, not even the outlier at the centre
# (with its six neighbours at exactly 0.25 it would be: median 100, |10000 - 100| > 15 x 10)
med = os.path.join(d, "median.txt")
with open(med, "w") as f:
    f.write("qx qy qz intensity\n")
    for (x, y, z), _ in samples:
        f.write(f"{float(x)!r} {float(y)!r} {float(z)!r} {10000 if x == y == z == 0 else 100}\n")
centre = os.path.join(d, "centre.csv")
open(centre, "w").write("0,0,0\n")
rc, out, err = run("probe", med, "--points", centre, "--radius", "0.1", "--threshold", "0", "--median",
                   "--median-radius", "0.25", "--median-sigma", "15")
row = [float(x) for x in out.strip().splitlines()[-1].split(",")] if rc == 0 else []
check(rc == 0 and row[3] == 10000, f"median at exactly MEDIAN_RADIUS: the centre kept: {rc} {out.strip()[-120:]} {err[-200:]}")

# the median filter's decision (docs/conventions.md §2): drop when
# |I - median| > sigma sqrt(median): with MEDIAN_RADIUS 0.3 the centre's neighbourhood is itself and its six neighbours (100 each),
# median 100, so with sigma 15 a centre of 600 is dropped (500 > 150) and one of 200 kept
# (100 < 150); sigma x median (1500) would keep both
for centre_i, dropped in ((600, True), (200, False)):
    with open(med, "w") as f:
        f.write("qx qy qz intensity\n")
        for (x, y, z), _ in samples:
            f.write(f"{float(x)!r} {float(y)!r} {float(z)!r} {centre_i if x == y == z == 0 else 100}\n")
    rc, out, err = run("probe", med, "--points", centre, "--radius", "0.1", "--threshold", "0", "--median",
                       "--median-radius", "0.3", "--median-sigma", "15")
    row = [float(x) for x in out.strip().splitlines()[-1].split(",")] if rc == 0 else []
    want = (0, 0) if dropped else (centre_i, 1)
    check(rc == 0 and (row[3], row[4]) == want,
          f"median decision, a centre of {centre_i} among 100s: {'dropped' if dropped else 'kept'}: {rc} {out.strip()[-80:]}")

# FILTERING_THRESHOLD drops I < T: a sample at exactly T is kept
t_sample = samples[62]  # the centre
rc, out, err = run("probe", data, "--points", centre, "--radius", "0.1", "--threshold", str(t_sample[1]))
row = [float(x) for x in out.strip().splitlines()[-1].split(",")] if rc == 0 else []
check(rc == 0 and row[3] == t_sample[1] and row[4] == 1,
      f"a sample at exactly the threshold {t_sample[1]} is kept: {rc} {out.strip()[-120:]} {err[-200:]}")

finish("test_exact_radius")
