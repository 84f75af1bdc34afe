#!/usr/bin/python3
"""rsv render against an independent double-precision reference renderer written from SPEC
§3-§6 alone (numpy + scipy cKDTree): the film-small preset at 64x64 with an explicit camera
and transfer function, for IDW1, IDW2, kriging and an anisotropic metric, in DVR and MIP (and sum for IDW1), MIP and sum showing the
background where no point of a ray has s > 0.
PSNR >= 40 dB each. Also checks that --skip exact and --skip none give the same image."""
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


def reference(estimate, mode):
    dirs = camera().reshape(-1, 3)
    img = np.zeros((W * H, 3))
    inv = np.where(dirs != 0, 1 / np.where(dirs != 0, dirs, 1), np.inf)
    ta, tb = (lo - eye) * inv, (hi - eye) * inv
    t0 = np.maximum(np.minimum(ta, tb).max(axis=1), 0)
    t1 = np.maximum(ta, tb).min(axis=1)
    for n in range(W * H):
        if not t0[n] <= t1[n]:
            continue  # background: black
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
        p = psnr(got, want)
        print(f"{name} {mode}: PSNR {p:.1f} dB, max difference {np.abs(got - want).max()}")
        check(p >= 40, f"{name} {mode}: PSNR {p:.1f} dB < 40")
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
                p3 = psnr(other, want)
                print(f"{name} {mode} RSV_LISTS={lists}: PSNR {p3:.1f} dB, "
                      f"max difference from the default {np.abs(other - got).max()}")
                check(p3 >= 40, f"{name} {mode} RSV_LISTS={lists}: PSNR {p3:.1f} dB < 40")
                check(np.abs(other - got).max() <= 1,
                      f"{name} {mode} RSV_LISTS={lists}: differs from the default by more than 1")
finish("test_render_reference")
