#!/usr/bin/python3
"""rsv render against an independent double-precision reference renderer written from the
conventions alone (docs/conventions.md §3-§6; numpy + scipy cKDTree): the film-small preset
at 64x64 with an explicit camera and transfer function, for IDW1, IDW2, kriging and an anisotropic metric, in DVR and MIP (and sum for IDW1), MIP and sum showing the
background where no point of a ray has s > 0.
Also legacy skipping's grown steps with their opacity correction (issue #28), a TF with a faint
plateau of opacity (below 0.01), and the normalisation s = log I / log I_max at three I_max.
Each case is gated by what the build achieves: at most 1/255 in any channel (the reference
rounds the same doubles, so only a value on a rounding boundary, computed in another order,
may differ by one) and PSNR >= 50 dB beside it. Also checks that --skip exact and --skip none
give the same image."""
import os
import struct
import zlib

import h5py
import numpy as np
from scipy.spatial import cKDTree

from rsvtest import check, finish, run, tmpdir
from rsvtest import read_png as rsvtest_read_png

d = tmpdir()
film = os.path.join(d, "film.h5")
run("simulate", "--preset", "film-small", "--frames", "8", "-o", film, check_rc=0)
THRESHOLD, R, STEP, W, H, FOV = 10, 0.0072, 0.0036, 64, 64, 30.0
with h5py.File(film) as f:
    g = f["/entry/data"]
    q = np.stack([g[k][()] for k in ("qx", "qy", "qz")], axis=1)
    inten = g["intensity"][()].astype(float)
keep = inten >= THRESHOLD
q, inten = q[keep], inten[keep]
origin = 0.5 * (q.min(axis=0) + q.max(axis=0))  # RSV's float32 storage (one read block)
q = origin + (q - origin).astype(np.float32).astype(np.float64)
lo, hi = q.min(axis=0), q.max(axis=0)
imax = inten.max()
tree = cKDTree(q)

tf_rows = np.array([[0.0, 0, 0, 0, 0], [0.2, 30, 0, 80, 0], [0.45, 200, 40, 40, 40],
                    [0.7, 255, 200, 0, 120], [1.0, 255, 255, 255, 255]])
tf_file = os.path.join(d, "color.txt")
np.savetxt(tf_file, tf_rows, fmt="%.6g")
eye = np.array([0.9, -0.7, 3.5])
look = 0.5 * (lo + hi)
fwd = (look - eye) / np.linalg.norm(look - eye)


def tf(s):
    x = tf_rows[:, 0]
    return np.stack([np.interp(s, x, tf_rows[:, c] / 255) for c in range(1, 5)], axis=-1)


def camera():
    z = np.array([0, 0, 1.0])
    u = z - z.dot(fwd) * fwd
    u /= np.linalg.norm(u)
    r = np.cross(fwd, u)
    i, j = np.meshgrid(np.arange(W), np.arange(H))
    a = W / H
    t = np.tan(np.radians(FOV) / 2)
    dirs = fwd + t * (((2 * (i + 0.5) / W - 1) * a)[..., None] * r + (1 - 2 * (j + 0.5) / H)[..., None] * u)
    return dirs / np.linalg.norm(dirs, axis=-1, keepdims=True)


def idw(p, power, A):
    out = np.zeros(len(p))
    lists = tree.query_ball_point(p, R)
    for n, idx in enumerate(lists):
        if not idx:
            continue
        off = q[idx] - p[n]
        d2 = np.einsum("ij,ij->i", off, off)
        if np.any(d2 == 0):
            out[n] = inten[idx][d2 == 0].mean()
            continue
        w = np.einsum("ij,jk,ik->i", off, A, off) ** (-power / 2)
        out[n] = np.sum(w * inten[idx]) / np.sum(w)
    return out


def kriging(p, A, vr=R, kmax=16):
    out = np.zeros(len(p))
    lists = tree.query_ball_point(p, R)
    for n, idx in enumerate(lists):
        if not idx:
            continue
        idx = np.array(idx)
        off = q[idx] - p[n]
        idx = idx[np.argsort(np.einsum("ij,ij->i", off, off), kind="stable")][:kmax]
        if len(idx) == 1:
            out[n] = inten[idx[0]]
            continue
        pts = q[idx]
        diff = pts[:, None] - pts[None]
        m = len(idx)
        M = np.ones((m + 1, m + 1))
        M[:m, :m] = 1 - np.exp(-np.sqrt(np.einsum("ijk,kl,ijl->ij", diff, A, diff)) / vr)
        M[m, m] = 0
        o = pts - p[n]
        b = np.ones(m + 1)
        b[:m] = 1 - np.exp(-np.sqrt(np.einsum("ij,jk,ik->i", o, A, o)) / vr)
        try:
            lam = np.linalg.solve(M, b)
            out[n] = lam[:m] @ inten[idx]
        except np.linalg.LinAlgError:  # duplicates: IDW (as RSV falls back)
            out[n] = idw(p[n:n + 1], 1, A)[0]
    return out


def reference(estimate, mode, legacy=None, tf=tf, lo=lo, hi=hi, imax_=None):
    """legacy: (factor, limit): docs/conventions.md §6's legacy skipping, grown steps while a
    point has no neighbour, a grown step's opacity 1 - (1 - a)^(stride) (a step of stride x STEP)."""
    imax = imax_ if imax_ is not None else globals()["imax"]
    dirs = camera().reshape(-1, 3)
    img = np.zeros((W * H, 3))
    inv = np.where(dirs != 0, 1 / np.where(dirs != 0, dirs, 1), np.inf)
    ta, tb = (lo - eye) * inv, (hi - eye) * inv
    t0 = np.maximum(np.minimum(ta, tb).max(axis=1), 0)
    t1 = np.maximum(ta, tb).min(axis=1)
    for n in range(W * H):
        if not t0[n] <= t1[n]:
            continue  # background: black
        if legacy:
            C, A, k, stride = np.zeros(3), 0.0, 0.0, 1.0
            while t0[n] + k * STEP <= t1[n]:
                p = eye + (t0[n] + k * STEP) * dirs[n]
                v, nb = estimate(p[None])[0], len(tree.query_ball_point(p, R))
                sv = np.log(v) / np.log(imax) if v > 1 else 0
                c = tf(np.clip(sv, 0, 1))
                a = 1 - (1 - c[3]) ** stride if stride != 1 else c[3]
                C += (1 - A) * a * c[:3]
                A += (1 - A) * a
                if A >= 0.99:
                    break
                stride = min(stride * legacy[0], legacy[1]) if nb == 0 else 1
                k += stride
            img[n] = C
            continue
        ks = np.arange(int(np.floor((t1[n] - t0[n]) / STEP)) + 2)
        ts = t0[n] + ks * STEP
        ts = ts[ts <= t1[n]]
        v = estimate(eye + ts[:, None] * dirs[n])
        s = np.where(v > 1, np.log(np.maximum(v, 1)) / np.log(imax), 0).clip(0, 1)
        if mode == "mip":  # the background where no point has s > 0 or the TF hides the top
            c = tf(s.max())
            img[n] = c[:3] if s.max() > 0 and c[3] > 0 else 0
            continue
        if mode == "sum":  # the mean of s over the ray's points; the background if all are 0
            img[n] = tf(s.mean())[:3] if s.sum() > 0 else 0
            continue
        C, A = np.zeros(3), 0.0
        for c in tf(s):
            C += (1 - A) * c[3] * c[:3]
            A += (1 - A) * c[3]
            if A >= 0.99:
                break
        img[n] = C
    return np.floor(255 * img.clip(0, 1) + 0.5).reshape(H, W, 3)


def read_png(path):
    return rsvtest_read_png(path)[0][..., :3]


def psnr(a, b):
    mse = np.mean((a.astype(float) - b.astype(float)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255 ** 2 / mse)


def gate(what, got, want, max_diff=1):
    """What this build achieves (bench: 0 everywhere on x86-64), with room for one rounding
    step: a channel on the 0.5 boundary of round(255 v) computed in another order."""
    p, m = psnr(got, want), int(np.abs(got - want).max())
    print(f"{what}: PSNR {p:.1f} dB, max difference {m}")
    check(m <= max_diff and p >= 50, f"{what}: max difference {m} (> {max_diff}?), PSNR {p:.1f} dB (< 50?)")


SPD = np.array([[2.0, 0.5, -0.3], [0.5, 1.0, 0.2], [-0.3, 0.2, 0.7]])
cases = [
    ("idw1", ["--interp", "idw1"], lambda p: idw(p, 1, np.eye(3))),
    ("idw2", ["--interp", "idw2"], lambda p: idw(p, 2, np.eye(3))),
    ("kriging", ["--interp", "kriging", "--kriging-max", "16"], lambda p: kriging(p, np.eye(3))),
    ("aniso", ["--aniso", ",".join(map(str, SPD.ravel()))], lambda p: idw(p, 1, SPD)),
]
common = ["--threshold", THRESHOLD, "--radius", R, "--step", STEP, "--size", f"{W}x{H}",
          "--eye", ",".join(map(repr, eye)), "--look-at", ",".join(map(repr, look)), "--fov", FOV,
          "--tf", tf_file, "--quiet"]
for name, args, est in cases:
    for mode in ("dvr", "mip", "sum") if name == "idw1" else ("dvr", "mip"):
        png = os.path.join(d, f"{name}-{mode}.png")
        rc, out, err = run("render", film, "-o", png, "--mode", mode, *common, *args)
        check(rc == 0, f"{name} {mode}: exit {rc}: {err}")
        if rc != 0:
            continue
        got = read_png(png)
        want = reference(est, mode)
        gate(f"{name} {mode}", got, want)
        check(want.max() > (20 if mode == "sum" else 50), f"{name} {mode}: the reference image is nearly black")
        if name == "idw1":
            png2 = os.path.join(d, f"{name}-{mode}-none.png")
            run("render", film, "-o", png2, "--mode", mode, "--skip", "none", *common, *args, check_rc=0)
            check(np.array_equal(read_png(png2), got), f"{mode}: --skip none differs from exact")
        if name in ("idw1", "idw2"):
            # the image-order lists (which a 64x64 image does not take by default) and the
            # march: both against the reference, and within 1 of each other
            for lists in ("0", "1"):
                png3 = os.path.join(d, f"{name}-{mode}-lists{lists}.png")
                run("render", film, "-o", png3, "--mode", mode, *common, *args, check_rc=0,
                    env={"RSV_LISTS": lists})
                other = read_png(png3)
                gate(f"{name} {mode} RSV_LISTS={lists}", other, want)
                check(np.abs(other - got).max() <= 1,
                      f"{name} {mode} RSV_LISTS={lists}: differs from the default by more than 1")
# an eye inside the box: the rays start at the eye (t0 = max(entry, 0)), not behind it
inside_eye = lo + np.array([0.3, 0.5, 0.6]) * (hi - lo)
saved_eye, saved_fwd = eye, fwd
eye, fwd = inside_eye, np.array([0.2, 0.3, 1.0]) / np.linalg.norm([0.2, 0.3, 1.0])
in_common = list(common)
in_common[in_common.index("--eye") + 1] = ",".join(map(repr, eye))
in_common[in_common.index("--look-at") + 1] = ",".join(map(repr, eye + fwd))
png = os.path.join(d, "inside.png")
run("render", film, "-o", png, *in_common, check_rc=0)
gate("eye inside the box", read_png(png), reference(lambda p: idw(p, 1, np.eye(3)), "dvr"))
eye, fwd = saved_eye, saved_fwd

# legacy skipping (docs/conventions.md §6): the step grows x2 (to 8 steps) while a point has
# no neighbour, a grown step's opacity corrected to 1 - (1 - a)^(D/d)
for factor, limit in ((2, 8), (1.5, 4)):
    png = os.path.join(d, f"legacy-{factor}.png")
    run("render", film, "-o", png, "--skip", "legacy", "--step-factor", factor, "--step-limit", limit,
        *common, check_rc=0)
    want = reference(lambda p: idw(p, 1, np.eye(3)), "dvr", legacy=(factor, limit))
    gate(f"legacy {factor},{limit}", read_png(png), want)
    plain = reference(lambda p: idw(p, 1, np.eye(3)), "dvr")
    check(np.abs(want - plain).max() >= 2, f"legacy {factor},{limit}: its grown steps change the image")

# a faint plateau: opacity 0.004 over s in [0.1, 0.5], white; skipping must not take it for 0
faint_rows = np.array([[0.0, 0, 0, 0, 0], [0.1, 255, 255, 255, 1.02], [0.5, 255, 255, 255, 1.02],
                       [0.55, 255, 0, 0, 0], [1.0, 255, 0, 0, 0]])
faint_file = os.path.join(d, "faint.txt")
np.savetxt(faint_file, faint_rows, fmt="%.6g")
faint_tf = lambda s: np.stack([np.interp(s, faint_rows[:, 0], faint_rows[:, c] / 255) for c in range(1, 5)], axis=-1)
faint_common = [a if a != tf_file else faint_file for a in common]
for skip in ("exact", "none"):
    png = os.path.join(d, f"faint-{skip}.png")
    run("render", film, "-o", png, "--skip", skip, *faint_common, check_rc=0)
    want = reference(lambda p: idw(p, 1, np.eye(3)), "dvr", tf=faint_tf)
    check(want.max() >= 10, f"faint plateau: the reference shows it ({want.max()})")
    gate(f"faint plateau, --skip {skip}", read_png(png), want)

# the normalisation at three I_max: the same samples with intensities x 1/40 (many at or
# below 1: s = 0) and x 300
for scale in (1 / 40, 300):
    scaled = os.path.join(d, f"scaled-{scale:g}.h5")
    with h5py.File(film) as f, h5py.File(scaled, "w") as g:
        for k in ("qx", "qy", "qz"):
            g["/entry/data/" + k] = f["/entry/data/" + k][()]
        g["/entry/data/intensity"] = f["/entry/data/intensity"][()].astype(np.float64) * scale
    # the same kept samples: the threshold scales too
    sc_common = [a if a != THRESHOLD else THRESHOLD * scale for a in common]
    inten_saved = inten.copy()
    inten[:] = inten_saved * scale
    for mode in ("dvr", "mip"):
        png = os.path.join(d, f"scaled-{scale:g}-{mode}.png")
        run("render", scaled, "-o", png, "--mode", mode, *sc_common, check_rc=0)
        want = reference(lambda p: idw(p, 1, np.eye(3)), mode, imax_=imax * scale)
        gate(f"I_max {imax * scale:g} {mode}", read_png(png), want)
    inten[:] = inten_saved
finish("test_render_reference")
