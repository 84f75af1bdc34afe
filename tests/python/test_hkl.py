"""Reciprocal-lattice units: --cell's UB against xrayutilities (a cubic and a monoclinic cell),
rsv grid in h, k, l (its axes, and its voxels equal probes at Q = 2 pi UB h), rsv profile in
h, k, l (its Q against xrayutilities' GetQ), and the errors of --ub, --cell, --orientation."""
import h5py
import numpy as np
import pytest
import xrayutilities as xu

import rsv
from conftest import run_cli

CELLS = {"cubic Au": (4.0782, 4.0782, 4.0782, 90, 90, 90),
         "monoclinic": (5.0, 6.0, 7.0, 90, 100.5, 90)}


def xu_crystal(cell):
    return xu.materials.Crystal("x", xu.materials.SGLattice(1, *cell))


@pytest.mark.parametrize("name", CELLS)
def test_grid_in_hkl(tmp_path, film, name):
    cell = CELLS[name]
    out = tmp_path / "hkl.h5"
    # a box in h, k, l around the film's brightest sample
    qx, qy, qz, i = rsv.load(film).arrays()
    q0 = np.array([qx[i.argmax()], qy[i.argmax()], qz[i.argmax()]])
    c = xu_crystal(cell)
    h0 = np.linalg.solve(c.B, q0)
    lo, hi = h0 - 0.02, h0 + 0.02
    run_cli("grid", film, "--cell", ",".join(map(str, cell)), "--shape", "10,12,14", "--bounds",
            ",".join(map(repr, [*lo, *hi])), "--threshold", "0", "--radius", "0.01", "-o", out,
            "--quiet")
    with h5py.File(out) as f:
        d = f["entry/data"]
        assert [a.decode() for a in d.attrs["axes"]] == ["h", "k", "l"]
        ub = d.attrs["ub_matrix"]
        np.testing.assert_allclose(2 * np.pi * ub, c.B, rtol=1e-12, atol=1e-14)
        axes = [d[n][...] for n in ("h", "k", "l")]
        assert d["h"].attrs["units"] == b"r.l.u."
        for a in range(3):
            np.testing.assert_allclose(axes[a][[0, -1]], [lo[a] + (hi[a] - lo[a]) / (2 * (10 + 2 * a)),
                                                           hi[a] - (hi[a] - lo[a]) / (2 * (10 + 2 * a))],
                                       rtol=1e-12)
        v = d["intensity"][...]
    # each voxel equals a probe at its Q = 2 pi UB h (computed as the library does)
    H = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    Q = 2 * np.pi * (ub[:, 0] * H[..., :1] + ub[:, 1] * H[..., 1:2] + ub[:, 2] * H[..., 2:3])
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    np.testing.assert_array_equal(v, np.float32(f.probe(Q)))
    assert np.isfinite(v).sum() > 50


@pytest.mark.parametrize("name", CELLS)
def test_profile_in_hkl(tmp_path, film, name):
    cell = CELLS[name]
    c = xu_crystal(cell)
    a, b = (0.0, 0.1, 1.9), (0.02, -0.05, 2.1)
    run_cli("profile", film, "--cell", ",".join(map(str, cell)), "--from", ",".join(map(str, a)),
            "--to", ",".join(map(str, b)), "--n", "11", "--threshold", "0", "--radius", "0.01",
            "-o", tmp_path / "p.csv")
    rows = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    header = (tmp_path / "p.csv").read_text().splitlines()[0]
    assert header == "s,h,k,l,qx,qy,qz,value,neighbours"
    hkl = np.array(a) + np.outer(np.arange(11) / 10, np.subtract(b, a))
    np.testing.assert_allclose(rows[:, 1:4], hkl, rtol=1e-12, atol=1e-12)
    q = np.array([c.Q(*h) for h in hkl])  # xrayutilities' Q of each (h, k, l)
    np.testing.assert_allclose(rows[:, 4:7], q, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(rows[-1, 0], np.linalg.norm(q[-1] - q[0]), rtol=1e-12)


def test_orientation_rotates_q(tmp_path, film):
    cell = CELLS["cubic Au"]
    t = np.radians(30)
    U = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    run_cli("profile", film, "--cell", ",".join(map(str, cell)), "--orientation",
            ",".join(map(repr, U.ravel())), "--from", "1,0,0", "--to", "1,0,2", "--n", "3",
            "--threshold", "0", "--radius", "0.01", "-o", tmp_path / "p.csv")
    rows = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    q = U @ xu_crystal(cell).Q(1, 0, 0)
    np.testing.assert_allclose(rows[0, 4:7], q, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("flags, message", [
    (["--ub", "1,0,0,2,0,0,0,0,1"], "singular"),
    (["--ub", "1,0,0,0,1,0,0,0"], "9 numbers"),
    (["--cell", "4,4,4,90,90"], "6 numbers"),
    (["--cell", "4,4,-4,90,90,90"], "> 0"),
    (["--cell", "4,4,4,90,90,180"], "(0, 180)"),
    (["--cell", "4,4,4,10,10,170"], "volume is 0"),
    (["--cell", "4,4,4,90,90,90", "--ub", "1,0,0,0,1,0,0,0,1"], "give one"),
    (["--orientation", "1,0,0,0,1,0,0,0,1"], "goes with --cell"),
    (["--cell", "4,4,4,90,90,90", "--orientation", "1,0,0,0,2,0,0,0,1"], "rotation"),
    (["--cell", "4,4,4,90,90,90", "--orientation", "1,0,0,0,1,0,0,0,-1"], "rotation"),
])
def test_lattice_errors(tmp_path, film, flags, message):
    rc, _, err = run_cli("profile", film, "--from", "0,0,1", "--to", "0,0,2", "-o",
                         tmp_path / "x.csv", "--radius", "0.01", *flags, check=False)
    assert rc == 2 and message in err, err
    assert not (tmp_path / "x.csv").exists()


def test_python_grid_in_hkl(tmp_path, film):
    cell = CELLS["monoclinic"]
    ub = rsv.ub_from_cell(cell)
    np.testing.assert_allclose(2 * np.pi * ub, xu_crystal(cell).B, rtol=1e-12, atol=1e-14)
    qx, qy, qz, i = rsv.load(film).arrays()
    h0 = np.linalg.solve(2 * np.pi * ub, [qx[i.argmax()], qy[i.argmax()], qz[i.argmax()]])
    box = (*(h0 - 0.02), *(h0 + 0.02))
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    v, axes = f.grid(shape=(8, 9, 10), bounds=box, ub=ub)
    run_cli("grid", film, "--cell", ",".join(map(str, cell)), "--shape", "8,9,10", "--bounds",
            ",".join(map(repr, box)), "--threshold", "0", "--radius", "0.01", "-o",
            tmp_path / "c.npy", "--quiet")
    np.testing.assert_array_equal(np.load(tmp_path / "c.npy"), v)
    with pytest.raises(rsv.ArgumentError, match="singular"):
        f.grid(shape=4, ub=np.zeros((3, 3)))
    with pytest.raises(rsv.ArgumentError, match="angles"):
        rsv.ub_from_cell((4, 4, 4, 90, 90, 200))


@pytest.mark.parametrize("name", CELLS)
def test_slice_in_hkl(tmp_path, film, name):
    """rsv slice --cell: the plane given in h, k, l; the CSV's h, k, l are the plane's points,
    its Q xrayutilities' Q of them, its values rsv.Field's probes there; Field.slice(ub=)
    gives the same values; the figure's axes say r.l.u."""
    cell = CELLS[name]
    c = xu_crystal(cell)
    qx, qy, qz, i = rsv.load(film).arrays()
    h0 = np.linalg.solve(c.B, [qx[i.argmax()], qy[i.argmax()], qz[i.argmax()]])
    origin, u, v = h0 - [0.01, 0.01, 0], np.array([0.02, 0, 0]), np.array([0, 0.02, 0.005])
    vec = lambda x: ",".join(map(repr, x))
    run_cli("slice", film, "--cell", vec(cell), "--origin", vec(origin), "--u", vec(u), "--v", vec(v),
            "--size", "7x5", "--threshold", "0", "--radius", "0.01", "-o", tmp_path / "s.png",
            "--csv", tmp_path / "s.csv")
    header = (tmp_path / "s.csv").read_text().splitlines()[0]
    assert header == "i,j,h,k,l,x,y,z,value,neighbours"
    rows = np.loadtxt(tmp_path / "s.csv", delimiter=",", skiprows=1)
    assert len(rows) == 35
    hkl = origin + rows[:, :1] * u / 7 + rows[:, 1:2] * v / 5
    np.testing.assert_allclose(rows[:, 2:5], hkl, rtol=1e-8, atol=1e-9)  # (%.9g)
    q = np.array([c.Q(*h) for h in hkl])
    np.testing.assert_allclose(rows[:, 5:8], q, rtol=1e-8, atol=1e-9)
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    ub = rsv.ub_from_cell(cell)
    probes, counts = f.probe(2 * np.pi * hkl @ ub.T, empty=0, neighbours=True)
    np.testing.assert_allclose(rows[:, 8], probes, rtol=1e-8)
    np.testing.assert_array_equal(rows[:, 9], counts)
    assert (counts > 0).sum() > 5
    grid = f.slice(origin, u, v, size=(7, 5), ub=ub, empty=0)
    np.testing.assert_allclose(grid.ravel(), probes, rtol=1e-9)  # (Q here rounds apart from C's)


def test_slice_in_hkl_default_plane(tmp_path, film):
    """Without --origin/--u/--v a slice in h, k, l spans the smallest box in h, k, l around the
    samples (their own h, k, l): u along h, v along k, at the middle in l."""
    cell = CELLS["monoclinic"]
    run_cli("slice", film, "--cell", ",".join(map(str, cell)), "--size", "9x6", "--threshold", "0",
            "--radius", "0.01", "-o", tmp_path / "s.png", "--csv", tmp_path / "s.csv")
    rows = np.loadtxt(tmp_path / "s.csv", delimiter=",", skiprows=1)
    m = 2 * np.pi * rsv.ub_from_cell(cell)
    h = np.stack(rsv.load(film, threshold=0).arrays()[:3], -1).astype(float) @ np.linalg.inv(m).T
    hlo, hhi = h.min(0), h.max(0)
    np.testing.assert_allclose(rows[0, 2:5], [hlo[0], hlo[1], 0.5 * (hlo[2] + hhi[2])], rtol=1e-7, atol=1e-7)
    np.testing.assert_allclose(rows[-1, 2:4], [hlo[0] + 8 / 9 * (hhi[0] - hlo[0]),
                                               hlo[1] + 5 / 6 * (hhi[1] - hlo[1])], rtol=1e-7, atol=1e-7)
    rc, _, err = run_cli("slice", film, "--ub", "1,0,0,1,0,0,0,0,1", "-o", tmp_path / "x.png",
                         "--radius", "0.01", check=False)
    assert rc == 2 and "singular" in err and not (tmp_path / "x.png").exists()
    # a plane far from the data: the warning gives the samples' box in h, k, l too
    rc, _, err = run_cli("slice", film, "--cell", ",".join(map(str, cell)), "--origin", "50,50,50",
                         "--threshold", "0", "--radius", "0.01", "-o", tmp_path / "far.png")
    assert "does the plane miss" in err and "h, k, l within [%.4g, %.4g]" % (hlo[0], hhi[0]) in err, err


def test_orientation_to_4_decimals(tmp_path, film):
    """A U printed to 4 decimals (a diffractometer's output) is taken as the rotation nearest to
    it: accepted by --orientation and rsv.ub_from_cell, its UB within 1e-4 of the exact U's and
    exactly orthonormal; a U off by more than 1e-3 is still refused, naming --orientation."""
    cell = CELLS["cubic Au"]
    t = np.radians(37)
    U = np.array([[np.cos(t), -np.sin(t), 0], [np.sin(t), np.cos(t), 0], [0, 0, 1]])
    U4 = np.round(U, 4)
    assert np.abs(U4 @ U4.T - np.eye(3)).max() > 1e-6  # (the old check refused it)
    ub = rsv.ub_from_cell(cell, U4)
    exact = rsv.ub_from_cell(cell, U)
    np.testing.assert_allclose(ub, exact, atol=1e-4 * np.abs(exact).max())
    R = ub @ np.linalg.inv(rsv.ub_from_cell(cell))  # the rotation used
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    run_cli("profile", film, "--cell", ",".join(map(str, cell)), "--orientation",
            ",".join(map(str, U4.ravel())), "--from", "1,0,0", "--to", "1,0,2", "--n", "3",
            "--threshold", "0", "--radius", "0.01", "-o", tmp_path / "p.csv")
    rows = np.loadtxt(tmp_path / "p.csv", delimiter=",", skiprows=1)
    np.testing.assert_allclose(rows[0, 4:7], 2 * np.pi * ub @ [1, 0, 0], rtol=1e-12, atol=1e-12)
    bad = U4.copy()
    bad[0, 0] += 0.01
    rc, _, err = run_cli("profile", film, "--cell", ",".join(map(str, cell)), "--orientation",
                         ",".join(map(str, bad.ravel())), "--from", "0,0,1", "--to", "0,0,2",
                         "-o", tmp_path / "x.csv", "--radius", "0.01", check=False)
    assert rc == 2 and "--orientation:" in err and "off the identity" in err, err
