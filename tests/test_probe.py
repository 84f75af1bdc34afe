#!/usr/bin/python3
"""rsv probe and rsv slice against an independent double-precision reference (scipy cKDTree
+ numpy, following docs/conventions.md §3 literally) on a simulated film: IDW with powers
1, 2, 3, an anisotropic metric, kriging with numpy.linalg.solve; slices agree with probes; bad
values give clear errors and exit codes."""
import os

import h5py
import numpy as np
from scipy.spatial import cKDTree

from rsvtest import check, finish, run, tmpdir

d = tmpdir()
film = os.path.join(d, "film.h5")
run("simulate", "--preset", "film-small", "--frames", "6", "-o", film, check_rc=0)
with h5py.File(film) as f:
    g = f["/entry/data"]
    q = np.stack([g[k][()] for k in ("qx", "qy", "qz")], axis=1)
    inten = g["intensity"][()].astype(float)
keep = inten >= 10
q, inten = q[keep], inten[keep]
# RSV stores float32 offsets from an origin (the centre of the first read block's kept
# samples; this file is one block): the reference uses the same stored positions.
origin = 0.5 * (q.min(axis=0) + q.max(axis=0))
q = origin + (q - origin).astype(np.float32).astype(np.float64)
tree = cKDTree(q)

rng = np.random.default_rng(3)
picks = rng.choice(len(q), 300)
pts = q[picks] + rng.normal(scale=0.002, size=(300, 3))
pts[:20] = q[picks[:20]]  # some points exactly on samples (distance 0)
pts_file = os.path.join(d, "pts.csv")
np.savetxt(pts_file, pts, delimiter=",", header="x,y,z", fmt="%.17g")

R = 0.007
SPD = np.array([[2.0, 0.5, -0.3], [0.5, 1.0, 0.2], [-0.3, 0.2, 0.7]])


def probe(*args):
    rc, out, err = run("probe", film, "--points", pts_file, "--threshold", 10, "--radius", R, *args)
    check(rc == 0, f"probe {args}: exit {rc}: {err}")
    rows = np.array([[float(v) for v in line.split(",")] for line in out.strip().splitlines()])
    return rows


def idw_ref(p, power, A):
    idx = tree.query_ball_point(p, R)
    if not idx:
        return 0.0, 0
    off = q[idx] - p
    d2 = np.einsum("ij,ij->i", off, off)
    if np.any(d2 == 0):
        return inten[idx][d2 == 0].mean(), len(idx)
    h2 = np.einsum("ij,jk,ik->i", off, A, off)
    w = h2 ** (-power / 2)
    return float(np.sum(w * inten[idx]) / np.sum(w)), len(idx)


def kriging_ref(p, vr, kmax, A):
    idx = np.array(tree.query_ball_point(p, R), dtype=int)
    if len(idx) == 0:
        return 0.0
    off = q[idx] - p
    d2 = np.einsum("ij,ij->i", off, off)
    idx = idx[np.argsort(d2, kind="stable")][:kmax]
    if len(idx) == 1:
        return inten[idx[0]]
    pts_n = q[idx]
    diff = pts_n[:, None, :] - pts_n[None, :, :]
    h = np.sqrt(np.einsum("ijk,kl,ijl->ij", diff, A, diff))
    m = len(idx)
    M = np.ones((m + 1, m + 1))
    M[:m, :m] = 1 - np.exp(-h / vr)
    M[m, m] = 0
    off = pts_n - p
    b = np.ones(m + 1)
    b[:m] = 1 - np.exp(-np.sqrt(np.einsum("ij,jk,ik->i", off, A, off)) / vr)
    lam = np.linalg.solve(M, b)
    return float(lam[:m] @ inten[idx])


for args, power, A in ((["--interp", "idw1"], 1, np.eye(3)), (["--interp", "idw2"], 2, np.eye(3)),
                       (["--interp", "idw:3"], 3, np.eye(3)),
                       (["--aniso", ",".join(map(str, SPD.ravel()))], 1, SPD),
                       (["--index", "octree"], 1, np.eye(3))):
    rows = probe(*args)
    if rows.shape != (300, 5):
        check(False, f"probe {args}: {rows.shape} output")
        continue
    ref = np.array([idw_ref(p, power, A) for p in pts])
    rel = np.abs(rows[:, 3] - ref[:, 0]) / np.maximum(np.abs(ref[:, 0]), 1e-30)
    check(rel.max() < 1e-5, f"probe {args}: IDW relative error {rel.max():g}")
    check(np.array_equal(rows[:, 4], ref[:, 1]), f"probe {args}: neighbour counts differ")

for args, A in (([], np.eye(3)), (["--aniso", ",".join(map(str, SPD.ravel()))], SPD)):
    rows = probe("--interp", "kriging", "--variogram-radius", 0.01, "--kriging-max", 24, *args)
    ref = np.array([kriging_ref(p, 0.01, 24, A) for p in pts])
    rel = np.abs(rows[:, 3] - ref) / np.maximum(np.abs(ref), 1.0)
    # 1e-6 where the system is well conditioned; the worst cases are reported
    check(np.median(rel) < 1e-7 and np.percentile(rel, 95) < 1e-6,
          f"kriging {args}: relative error median {np.median(rel):g}, 95% {np.percentile(rel, 95):g}")

# A slice's CSV equals probes at the same points, and the PNG is written.
png, csv = os.path.join(d, "s.png"), os.path.join(d, "s.csv")
rc, out, err = run("slice", film, "--threshold", 10, "--radius", R, "--origin", "-0.05,0,2.9",
                   "--u", "0.1,0,0", "--v", "0,0,0.4", "--size", "40x30", "-o", png, "--csv", csv)
check(rc == 0 and os.path.getsize(png) > 1000, f"slice: exit {rc}: {err}")
grid = np.loadtxt(csv, delimiter=",", skiprows=1)
check(grid.shape == (1200, 7), f"slice csv shape {grid.shape}")
i, j = grid[:, 0], grid[:, 1]
want = np.stack([-0.05 + i * 0.1 / 40, 0 * i, 2.9 + j * 0.4 / 30], axis=1)
check(np.abs(grid[:, 2:5] - want).max() < 1e-8, "slice: point positions")
ref = np.array([idw_ref(p, 1, np.eye(3))[0] for p in grid[:, 2:5]])
check(np.max(np.abs(grid[:, 5] - ref) / np.maximum(ref, 1e-30)) < 1e-5, "slice values vs reference")
with open(png, "rb") as f:
    head = f.read(24)
check(head[:8] == b"\x89PNG\r\n\x1a\n", "slice: not a PNG")
w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
check(w > 400 and h > 300, f"slice figure {w}x{h}")

# Bad values: a clear message and exit 2 (usage) or 1 (data), nothing written.
bad = [
    (["probe", film, "--points", pts_file, "--radius", "0"], 2, "--radius"),
    (["probe", film, "--points", pts_file, "--radius", "nan"], 2, "not a number"),
    (["probe", film, "--points", pts_file, "--radius", "-1"], 2, "--radius: -1 must be greater than 0"),
    (["probe", film, "--points", pts_file, "--radius", "0.01", "--aniso", "1,2,0,2,1,0,0,0,1"], 2,
     "not positive definite"),
    (["probe", film, "--points", pts_file, "--radius", "0.01", "--aniso", "1,0.5,0,0,1,0,0,0,1"], 2,
     "not symmetric"),
    (["probe", film, "--points", pts_file, "--aniso", "1,2,3"], 2, "9 numbers"),
    (["probe", film, "--points", pts_file, "--interp", "spline"], 2, "idw1, idw2, idw:U or kriging"),
    (["probe", film, "--points", pts_file, "--interp", "idw:-2"], 2, "idw:U"),
    (["probe", film, "--points", pts_file, "--index", "kdtree"], 2, "grid or octree"),
    (["probe", film, "--points", pts_file, "--neighbours", "leaf", "--radius", "0.01"], 2, "octree"),
    (["probe", film, "--points", os.path.join(d, "none.csv")], 1, "none.csv: cannot open"),
    (["probe", film], 2, "--points"),
    (["slice", film, "--radius", "0.01", "--u", "1,0,0", "--v", "2,0,0", "-o", png], 2, "parallel"),
    # checked before the load: a missing input is never opened (u along y meets the default v)
    (["slice", os.path.join(d, "missing.h5"), "--u", "0,1,0", "-o", png], 2,
     "u and v are parallel; they must span a plane (v not given: it runs along y"),
    (["slice", os.path.join(d, "missing.h5"), "--colormap", "jet", "-o", png], 2, "unknown colormap"),
    (["slice", film, "--radius", "0.01", "--size", "0x10", "-o", png], 2, "--size"),
    (["slice", film, "--radius", "0.01", "--size", "20000x10", "-o", png], 2, "--size"),
    (["slice", film, "--radius", "0.01", "--colormap", "jet", "-o", png], 2, "unknown colormap 'jet'"),
    (["slice", film, "--radius", "0.01", "--origin", "1,2", "-o", png], 2, "--origin"),
    (["slice", film, "--radius", "0.01"], 2, "-o slice.png"),
    (["slice", film, "--radius", "0.01", "-o", os.path.join(d, "no", "dir", "x.png")], 1, "no/dir"),
]
# The wide-radius warning: a radius holding every sample (143 k, all kept) is said to be
# slow, naming the count; the test's own radius is not.
one = os.path.join(d, "one.csv")
np.savetxt(one, pts[:1], delimiter=",", fmt="%.17g")
rc, out, err = run("probe", film, "--points", one, "--threshold", "0", "--radius", "10")
check(rc == 0 and "warning: the radius 10 holds ~" in err and "which is slow" in err,
      f"no wide-radius warning: rc {rc}, {err[-300:]}")
n_all = 6 * 23912
m = float(err.split("holds ~")[1].split()[0]) if "holds ~" in err else 0
check(abs(m - n_all) <= 0.05 * n_all, f"the warning's count {m} is not ~{n_all}")
rc, out, err = run("probe", film, "--points", one, "--threshold", "0", "--radius", str(R))
check(rc == 0 and "warning" not in err, f"a warning at radius {R}: {err[-300:]}")

for name, text, part in (("two.csv", "1,2,3\n4,5\n", "line 2: expected 3 numbers"),
                         ("word.csv", "1,2,3\n4,5,zz\n", "line 2: not a number"),
                         ("four.csv", "1,2,3,4\n", "line 1: expected 3 numbers (x y z), found more"),
                         ("empty.csv", "# nothing\n", "no points")):
    open(os.path.join(d, name), "w").write(text)
    bad.append((["probe", film, "--points", os.path.join(d, name)], 1, part))
before = os.path.getmtime(png)
for args, want_rc, part in bad:
    rc, out, err = run(*args)
    check(rc == want_rc, f"rsv {' '.join(map(str, args))}: exit {rc}, expected {want_rc}: {err.strip()}")
    check(part in err, f"rsv {' '.join(map(str, args))}: message lacks {part!r}: {err.strip()!r}")
check(os.path.getmtime(png) == before, "a failed slice touched the existing PNG")
check(not any(".rsv-tmp-" in n for n in os.listdir(d)), "temporary files left behind")
finish("test_probe")
