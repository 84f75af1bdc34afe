"""rsv.Field, rsv.probe and rsv.slice: against a brute-force IDW in numpy and the CLI's probe."""
import numpy as np
import pytest

import rsv
from conftest import run_cli


def brute_idw(samples, points, r, power=1):
    qx, qy, qz, i = samples.arrays()
    q = np.stack([qx, qy, qz], 1)
    out = np.full(len(points), np.nan)
    for k, p in enumerate(points):
        d = np.sqrt(((q - p) ** 2).sum(1))
        near = d <= r
        if not near.any():
            continue
        if (d[near] == 0).any():
            out[k] = i[near][d[near] == 0].mean()
            continue
        w = 1 / d[near] ** power
        out[k] = (w * i[near]).sum() / w.sum()
    return out


def test_probe_against_brute_force(film):
    s = rsv.load(film)
    qx, qy, qz, _ = s.arrays()
    rng = np.random.default_rng(5)
    pick = rng.choice(len(s), 40, replace=False)
    pts = np.stack([qx[pick], qy[pick], qz[pick]], 1) + rng.normal(0, 0.004, (40, 3))
    pts = np.vstack([pts, [[9, 9, 9]]])  # far from every sample
    for power, interp in ((1, "idw1"), (2, "idw2")):
        v, n = rsv.probe(s, pts, radius=0.01, threshold=0, interp=interp, neighbours=True)
        ref = brute_idw(s, pts, 0.01, power)
        assert np.isnan(v[-1]) and n[-1] == 0
        np.testing.assert_allclose(v[:-1], ref[:-1], rtol=1e-5)
        assert (n[:-1] > 0).sum() > 30


def test_probe_equals_cli(tmp_path, film):
    s = rsv.load(film)
    lo, hi = np.array(s.bounds)
    pts = lo + (hi - lo) * np.random.default_rng(2).uniform(0.3, 0.7, (30, 3))
    f = tmp_path / "pts.csv"
    f.write_text("".join(f"{p[0]!r},{p[1]!r},{p[2]!r}\n" for p in pts))
    out = run_cli("probe", film, "--points", f)[1]
    rows = np.array([[float(x) for x in line.split(",")] for line in out.splitlines()
                     if line and not line.startswith(("x", "#"))])
    field = rsv.Field(s)  # threshold and radius chosen from the data, as rsv probe does
    assert set(field.chosen) == {"threshold", "radius"}
    v, n = field.probe(pts, empty=0, neighbours=True)
    np.testing.assert_allclose(v, rows[:, 3], rtol=1e-9)  # the CLI prints 10 digits
    np.testing.assert_array_equal(n, rows[:, 4])
    # shapes: one point, and a grid of points
    one = field.probe(pts[0])
    assert one.shape == () and (one == v[0] or (np.isnan(one) and n[0] == 0))
    grid = field.probe(pts[:30].reshape(5, 6, 3))
    assert grid.shape == (5, 6)


def test_slice_equals_probes(film):
    s = rsv.load(film)
    lo, hi = np.array(s.bounds)
    c = 0.5 * (lo + hi)
    origin, u, v = c - [0.1, 0.1, 0], np.array([0.2, 0, 0]), np.array([0, 0.2, 0])
    f = rsv.Field(s, radius=0.01, threshold=5)
    vals = f.slice(origin, u, v, size=(20, 10))
    assert vals.shape == (10, 20)
    jj, ii = np.mgrid[0:10, 0:20]
    pts = origin + ii[..., None] * u / 20 + jj[..., None] * v / 10
    np.testing.assert_array_equal(vals, f.probe(pts))
    assert np.isfinite(vals).any()
    same = rsv.slice(s, origin, u, v, size=(20, 10), radius=0.01, threshold=5)
    np.testing.assert_array_equal(vals, same)


def test_field_errors(film):
    s = rsv.load(film)
    f = rsv.Field(s, radius=0.01)
    with pytest.raises(rsv.ArgumentError, match=r"\(\.\.\., 3\)"):
        f.probe(np.zeros((4, 2)))
    with pytest.raises(ValueError):
        f.probe([["a", "b", "c"]])
    with pytest.raises(rsv.ArgumentError, match="parallel"):
        f.slice((0, 0, 0), (1, 0, 0), (2, 0, 0))
    with pytest.raises(rsv.ArgumentError, match="u"):
        f.slice((0, 0, 0), (1, 0), (0, 1, 0))
    with pytest.raises(rsv.ArgumentError, match="render setting"):
        rsv.Field(s, radius=0.01, mode="mip")
    with pytest.raises(rsv.ArgumentError, match="leaf"):
        rsv.Field(s, radius=0.01, leaf=True)  # the leaf mode needs the octree
    d = rsv.Field(s, radius=0.01, index="octree", leaf=True).describe()
    assert "octree" in d["description"] and d["samples"] > 0
