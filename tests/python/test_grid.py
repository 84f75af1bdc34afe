"""rsv grid and rsv.grid: every format read back by its own reader (h5py, numpy, VTK), the
values against probes at the voxel centres (exactly, as float32), slabs that split planes,
the memory of a large grid, and every bad box, shape and voxel."""
import os
import subprocess

import h5py
import numpy as np
import pytest

import rsv
from conftest import RSV_BIN, run_cli


def centres(lo, hi, n):
    return (np.arange(n) + 0.5) * (hi - lo) / n + lo


def expected(field, lo, hi, shape):
    axes = [centres(lo[a], hi[a], shape[a]) for a in range(3)]
    pts = np.stack(np.meshgrid(*axes, indexing="ij"), -1)
    return np.float32(field.probe(pts)), axes


BOX = (-0.15, -0.15, 2.8, 0.05, 0.15, 3.4)  # inside film-small's samples


def test_nexus_npy_vti_equal_probes(tmp_path, film):
    shape = (24, 20, 16)
    args = ["--shape", ",".join(map(str, shape)), "--bounds", ",".join(map(str, BOX)),
            "--threshold", "0", "--radius", "0.01", "--quiet"]
    for ext in ("h5", "npy", "vti"):
        run_cli("grid", film, "-o", tmp_path / f"g.{ext}", *args)
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    want, axes = expected(f, BOX[:3], BOX[3:], shape)
    assert np.isnan(want).any() and np.isfinite(want).sum() > 100
    with h5py.File(tmp_path / "g.h5") as h:
        assert h["entry"].attrs["NX_class"] == b"NXentry" and h["entry"].attrs["default"] == b"data"
        d = h["entry/data"]
        assert d.attrs["NX_class"] == b"NXdata" and d.attrs["signal"] == b"intensity"
        assert [a.decode() for a in d.attrs["axes"]] == ["qx", "qy", "qz"]
        v = d["intensity"]
        assert v.shape == shape and v.dtype == np.float32 and v.compression == "gzip"
        assert v.chunks is not None and b"NaN" in v.attrs["empty"]
        assert v.attrs["radius"] == 0.01 and v.attrs["interpolation"] == b"idw1"
        np.testing.assert_array_equal(v[...], want)  # NaN where no sample: equal too
        for a, name in enumerate(("qx", "qy", "qz")):
            np.testing.assert_array_equal(d[name][...], axes[a])
            assert d[name].attrs["units"] == b"1/angstrom"
    np.testing.assert_array_equal(np.load(tmp_path / "g.npy"), want)
    import vtk
    from vtk.util.numpy_support import vtk_to_numpy
    r = vtk.vtkXMLImageDataReader()
    r.SetFileName(str(tmp_path / "g.vti"))
    r.Update()
    img = r.GetOutput()
    assert img.GetDimensions() == shape
    np.testing.assert_allclose(img.GetOrigin(), [ax[0] for ax in axes], rtol=1e-15)
    vals = vtk_to_numpy(img.GetPointData().GetArray("intensity"))
    np.testing.assert_array_equal(vals.reshape(shape[::-1]).transpose(2, 1, 0), want)
    # rsv.grid in memory and written: the same values
    mem, pyaxes = f.grid(shape=shape, bounds=BOX)
    np.testing.assert_array_equal(mem, want)
    for a in range(3):
        np.testing.assert_array_equal(pyaxes[a], axes[a])
    f.grid(shape=shape, bounds=BOX, path=tmp_path / "py.h5")
    with h5py.File(tmp_path / "py.h5") as h:
        np.testing.assert_array_equal(h["entry/data/intensity"][...], want)


def test_slabs_that_split_planes(tmp_path, film):
    """Planes of 1.1 M voxels (more than a slab's 2^20) and many slabs: the file equals the
    grid made in memory, voxel for voxel."""
    f = rsv.Field(rsv.load(film), threshold=0, radius=0.01)
    for shape in ((3, 1100, 1000), (70, 130, 120)):
        mem, _ = f.grid(shape=shape, bounds=BOX)
        f.grid(shape=shape, bounds=BOX, path=tmp_path / "s.h5")
        f.grid(shape=shape, bounds=BOX, path=tmp_path / "s.npy")
        with h5py.File(tmp_path / "s.h5") as h:
            np.testing.assert_array_equal(h["entry/data/intensity"][...], mem)
        np.testing.assert_array_equal(np.load(tmp_path / "s.npy"), mem)
        assert np.isfinite(mem).sum() > 1000


def test_voxel_and_default_box(tmp_path, film):
    s = rsv.load(film, threshold=5)
    v, axes = rsv.grid(s, voxel=0.01, radius=0.01)
    lo, hi = s.bounds
    for a in range(3):
        assert axes[a][0] == pytest.approx(lo[a] + 0.005, abs=1e-12)
        assert np.allclose(np.diff(axes[a]), 0.01) and axes[a][-1] + 0.005 >= hi[a] - 1e-12
    assert v.shape == tuple(len(ax) for ax in axes)
    run_cli("grid", film, "--threshold", "5", "--radius", "0.01", "--voxel", "0.01", "-o",
            tmp_path / "v.npy", "--quiet")
    np.testing.assert_array_equal(np.load(tmp_path / "v.npy"), v)


def peak_rss_mb(args):
    """The peak RSS of `rsv args` (a child of its own), in MB."""
    p = subprocess.run(["/usr/bin/python3", "-c",
                        "import resource, subprocess, sys; subprocess.run(sys.argv[1:], check=True,"
                        " stdout=subprocess.DEVNULL); print(resource.getrusage("
                        "resource.RUSAGE_CHILDREN).ru_maxrss)", RSV_BIN, *map(str, args)],
                       capture_output=True, text=True, check=True)
    return int(p.stdout) / 1024


def test_a_large_grid_in_little_memory(tmp_path, film):
    """512^3 (537 MB as float32) streamed: peak RSS within 2 slabs (~84 MB) of an 8^3 grid's."""
    if os.environ.get("RSV_SANITIZED") == "1":
        pytest.skip("ASan's shadow memory and quarantine make RSS meaningless")
    common = [film, "--threshold", "0", "--radius", "0.004", "--quiet", "--bounds",
              ",".join(map(str, BOX))]
    small = peak_rss_mb(["grid", *common, "--shape", "8", "-o", tmp_path / "small.npy"])
    large = peak_rss_mb(["grid", *common, "--shape", "512", "-o", tmp_path / "large.npy"])
    print(f"peak RSS: 8^3 {small:.0f} MB, 512^3 {large:.0f} MB")
    assert os.path.getsize(tmp_path / "large.npy") == 128 + 4 * 512 ** 3
    assert large - small < 2 * 42, (small, large)


@pytest.mark.parametrize("flags, message", [
    (["--shape", "0,4,4"], "1 to 2^31"),
    (["--shape", "-3"], "1 to 2^31"),
    (["--shape", "nan,4,4"], ""),
    (["--shape", "4.5,4,4"], "whole numbers"),
    (["--voxel", "0"], "finite and > 0"),
    (["--voxel", "-0.1"], "finite and > 0"),
    (["--voxel", "nan"], "--voxel"),
    (["--shape", "4", "--bounds", "0,0,0,0,1,1"], "low < high"),
    (["--shape", "4", "--bounds", "0,0,0,nan,1,1"], "--bounds"),
    (["--shape", "4", "--bounds", "1,2,3"], "6 numbers"),
    (["--shape", "2048,2048,1024"], "over 2^31"),
    (["--shape", "4", "--voxel", "0.1"], "one of them"),
    ([], "one of them"),
    (["--shape", "4", "--format", "tiff"], "nexus"),
])
def test_bad_grids(tmp_path, film, flags, message):
    rc, out, err = run_cli("grid", film, "-o", tmp_path / "bad.h5", "--radius", "0.01",
                           "--threshold", "5", *flags, check=False)
    assert rc == 2 and message in err, (rc, err)
    assert not (tmp_path / "bad.h5").exists()


def test_bad_outputs(tmp_path, film):
    rc, _, err = run_cli("grid", film, "--shape", "4", "-o", tmp_path / "nowhere" / "g.h5",
                         check=False)
    assert rc != 0 and "nowhere" in err
    (tmp_path / "keep.npy").write_bytes(b"old")
    rc, _, err = run_cli("grid", film, "--shape", "4", "--bounds", "1,1,1,2,2,2x", "-o",
                         tmp_path / "keep.npy", check=False)
    assert rc == 2 and (tmp_path / "keep.npy").read_bytes() == b"old"  # not clobbered


def test_python_grid_errors(film):
    f = rsv.Field(rsv.load(film), threshold=5, radius=0.01)
    with pytest.raises(rsv.ArgumentError, match="one of them"):
        f.grid()
    with pytest.raises(rsv.ArgumentError, match="shape"):
        f.grid(shape=(0, 4, 4))
    with pytest.raises(rsv.ArgumentError, match="over 2\\^31"):
        f.grid(shape=(2048, 2048, 1024))
    with pytest.raises(rsv.ArgumentError, match="low < high"):
        f.grid(shape=4, bounds=(0, 0, 0, 0, 1, 1))
    with pytest.raises(rsv.ArgumentError, match="voxel"):
        f.grid(voxel=-1)
    with pytest.raises(rsv.ArgumentError, match="format"):
        f.grid(shape=4, path="x.h5", format="tiff")


def test_grid_read_back_as_samples(tmp_path, film):
    """rsv info, rsv render and rsv.load read rsv grid's NeXus: a sample at each voxel centre
    with a value (the empty voxels' NaN dropped and counted)."""
    out = tmp_path / "g.h5"
    run_cli("grid", film, "--shape", "12,10,8", "--bounds", ",".join(map(str, BOX)),
            "--threshold", "0", "--radius", "0.01", "-o", out, "--quiet")
    with h5py.File(out) as h:
        v = h["entry/data/intensity"][...]
        axes = [h["entry/data"][n][...] for n in ("qx", "qy", "qz")]
    s = rsv.load(out)
    finite = np.isfinite(v)
    assert len(s) == finite.sum() > 10
    X, Y, Z = np.meshgrid(*axes, indexing="ij")
    qx, qy, qz, i = s.arrays()
    np.testing.assert_allclose(qx, X[finite], rtol=0, atol=1e-7)
    np.testing.assert_allclose(qz, Z[finite], rtol=0, atol=1e-7)
    np.testing.assert_array_equal(i, v[finite].astype(np.float64))
    info = s.info(spacing=False)
    assert info["samples"]["read"] == v.size and info["samples"]["dropped"]["nonfinite"] == (~finite).sum()
    assert "a grid" in s.source
    rc, out_text, _ = run_cli("render", out, "--size", "32", "-o", tmp_path / "back.png")
    assert (tmp_path / "back.png").exists()
