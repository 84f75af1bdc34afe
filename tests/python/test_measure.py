"""rsv profile and rsv roi: the profile against probes at its points, the region's samples
against numpy, the field's integral against the grid's sum, and their errors."""
import json

import numpy as np
import pytest

import rsv
from conftest import run_cli

FROM, TO = (-0.1, -0.05, 2.9), (0.04, 0.1, 3.3)


def test_profile_equals_probes(tmp_path, film):
    rc, out, err = run_cli("profile", film, "--from", ",".join(map(str, FROM)), "--to",
                           ",".join(map(str, TO)), "--n", "101", "--threshold", "0",
                           "--radius", "0.01", "-o", tmp_path / "p.csv", "--png",
                           tmp_path / "p.png")
    rows = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    assert rows.shape == (101, 6)
    t = np.linspace(0, 1, 101)
    pts = np.array(FROM) + np.outer(np.arange(101) / 100, np.subtract(TO, FROM))
    np.testing.assert_allclose(rows[:, 1:4], pts, rtol=0, atol=1e-15)
    length = np.linalg.norm(np.subtract(TO, FROM))
    np.testing.assert_allclose(rows[:, 0], t * length, rtol=1e-15, atol=1e-17)
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    v, n = f.probe(rows[:, 1:4], empty=0, neighbours=True)
    np.testing.assert_array_equal(rows[:, 4], v)  # 17 digits: the very doubles
    np.testing.assert_array_equal(rows[:, 5], n)
    assert (n > 0).sum() > 20 and "101 points" in out
    png = (tmp_path / "p.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and png[16:24] == (900).to_bytes(4, "big") + \
        (480).to_bytes(4, "big")
    rc, out, _ = run_cli("profile", film, "--from", ",".join(map(str, FROM)), "--to",
                         ",".join(map(str, TO)), "--n", "101", "--threshold", "0", "--radius",
                         "0.01", "--json")
    j = json.loads(out)
    assert len(j["s"]) == 101 and j["neighbours"] == list(map(int, n))
    # (JSON's numbers: 15 significant digits)
    assert [x for x in j["value"] if x is not None] == pytest.approx(list(v[n > 0]), rel=1e-14)


@pytest.mark.parametrize("flags, message", [
    (["--from", "0,0,3", "--to", "0,0,3", "-o", "x.csv"], "no length"),
    (["--from", "0,0,3", "--to", "0,0,3.1", "--n", "1", "-o", "x.csv"], "--n"),
    (["--from", "0,0,3", "--to", "0,0,3.1", "--n", "2000000", "-o", "x.csv"], "--n"),
    (["--from", "0,0,3", "-o", "x.csv"], "--to"),
    (["--from", "0,0,3", "--to", "0,0,nan", "-o", "x.csv"], "--to"),
    (["--from", "0,0,3", "--to", "0,0,3.1"], "nothing to write"),
])
def test_profile_errors(tmp_path, film, flags, message):
    flags = [str(tmp_path / f) if f.endswith(".csv") else f for f in flags]
    rc, _, err = run_cli("profile", film, "--radius", "0.01", *flags, check=False)
    assert rc == 2 and message in err, err


def roi(film, *flags):
    return json.loads(run_cli("roi", film, "--threshold", "0", "--radius", "0.01", "--json",
                              *flags)[1])


def test_roi_box_and_sphere_against_numpy(film):
    s = rsv.load(film)
    qx, qy, qz, i = s.arrays()
    box = (-0.08, -0.06, 2.95, 0.02, 0.06, 3.25)
    inside = ((qx >= box[0]) & (qx <= box[3]) & (qy >= box[1]) & (qy <= box[4]) &
              (qz >= box[2]) & (qz <= box[5]))
    got = roi(film, "--box", ",".join(map(str, box)))
    assert got["samples"]["count"] == inside.sum() > 100
    assert got["samples"]["sum"] == pytest.approx(i[inside].sum(), rel=1e-12)
    assert got["samples"]["mean"] == pytest.approx(i[inside].mean(), rel=1e-12)
    assert got["samples"]["max"] == i[inside].max()
    c, r = (-0.03, 0.0, 3.1), 0.05
    ball = (qx - c[0]) ** 2 + (qy - c[1]) ** 2 + (qz - c[2]) ** 2 <= r * r
    got = roi(film, "--sphere", ",".join(map(str, (*c, r))))
    assert got["samples"]["count"] == ball.sum() > 100
    assert got["samples"]["sum"] == pytest.approx(i[ball].sum(), rel=1e-12)


def test_roi_integral_is_the_grid_sum(film):
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    box = (-0.08, -0.06, 2.95, 0.02, 0.06, 3.25)
    got = roi(film, "--box", ",".join(map(str, box)), "--shape", "40,30,20")
    v, _ = f.grid(shape=(40, 30, 20), bounds=box)
    volume = np.prod([(box[a + 3] - box[a]) / n for a, n in enumerate((40, 30, 20))])
    assert got["field"]["voxels"] == v.size and got["field"]["empty_voxels"] == np.isnan(v).sum()
    assert got["field"]["integral"] == pytest.approx(np.nansum(v.astype(np.float64)) * volume,
                                                     rel=1e-12)
    c, r = (-0.03, 0.0, 3.1), 0.05
    got = roi(film, "--sphere", ",".join(map(str, (*c, r))), "--shape", "24")
    lo, hi = np.subtract(c, r), np.add(c, r)
    v, axes = f.grid(shape=24, bounds=(*lo, *hi))
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    inside = (X - c[0]) ** 2 + (Y - c[1]) ** 2 + (Z - c[2]) ** 2 <= r * r
    assert got["field"]["voxels"] == inside.sum()
    want = np.nansum(np.where(inside, v, np.nan).astype(np.float64)) * np.prod((hi - lo) / 24)
    assert got["field"]["integral"] == pytest.approx(want, rel=1e-12)
    assert got["field"]["integral"] > 0


@pytest.mark.parametrize("flags, message", [
    ([], "one of them"),
    (["--box", "0,0,0,1,1,1", "--sphere", "0,0,0,1"], "one of them"),
    (["--box", "0,0,0,0,1,1"], "low < high"),
    (["--box", "0,0,0,1,1"], "6 numbers"),
    (["--sphere", "0,0,3,0"], "radius"),
    (["--sphere", "0,0,3,-1"], "radius"),
    (["--sphere", "0,0,3,0.1", "--shape", "0"], "--shape"),
])
def test_roi_errors(film, flags, message):
    rc, _, err = run_cli("roi", film, "--radius", "0.01", *flags, check=False)
    assert rc == 2 and message in err, err
