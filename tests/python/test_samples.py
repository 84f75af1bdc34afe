"""rsv.Samples and rsv.load: every layout and array form, the info, the analysis, the errors."""
import json
import pathlib

import numpy as np
import pytest

import rsv
from conftest import run_cli


def cli_info(path, *args):
    return json.loads(run_cli("info", "--json", path, *args)[1])


TIMINGS = {("load", "seconds"), ("load", "mb_per_s"), ("chosen", "seconds")}


def strip_timings(d, where=()):
    """d without the wall-clock members (they differ from run to run)."""
    return {k: strip_timings(v, where + (k,)) if isinstance(v, dict) else v
            for k, v in d.items() if (where[-1:] + (k,)) not in TIMINGS}


def test_load_info_equals_cli(film):
    s = rsv.load(film)
    info = s.info()
    assert strip_timings(info) == strip_timings(cli_info(film))
    assert len(s) == info["samples"]["kept"] > 1000
    lo, hi = s.bounds
    # (JSON's numbers: 15 significant digits)
    assert lo == pytest.approx(info["bounds"]["lo"], rel=1e-14)
    assert hi == pytest.approx(info["bounds"]["hi"], rel=1e-14)
    assert s.units == "1/angstrom" and s.source.startswith(film)
    assert s.frames() is not None and set(np.unique(s.frames())) == {0, 1, 2, 3}
    assert s.intensity_range[1] == pytest.approx(info["intensity"]["max"], rel=1e-14)
    # without the analysis: no spacing, no chosen settings
    quick = s.info(spacing=False)
    assert "spacing" not in quick and "chosen" not in quick


def test_load_forms_and_threshold(film):
    a = rsv.load(pathlib.Path(film))
    b = rsv.load(film + ":/entry/data")
    assert len(a) == len(b)
    t = rsv.load(film, threshold=20)
    ref = cli_info(film, "--threshold", "20")
    assert len(t) == ref["samples"]["kept"] < len(a)
    assert t.threshold == 20
    # thresholding a loaded set: the same samples as thresholding while reading
    c = a.threshold_at(20)
    assert len(c) == len(t) and len(a) == len(b)  # the original is unchanged
    np.testing.assert_array_equal(c.arrays()[3], t.arrays()[3])


def test_suggest_equals_info(film):
    s = rsv.load(film)
    g = rsv.suggest(s)
    chosen = cli_info(film)["chosen"]
    near = lambda v: pytest.approx(v, rel=1e-14)  # noqa: E731 (JSON: 15 digits)
    assert g["threshold"] == near(chosen["threshold"]) and g["radius"] == near(chosen["radius"])
    assert g["tf_range"] == near((chosen["tf_low"], chosen["tf_high"], chosen["feature_steps"]))
    assert g["signal_bounds"][0] == near(chosen["signal_bounds"]["lo"])
    assert g["signal_bounds"][1] == near(chosen["signal_bounds"]["hi"])
    assert g["spacing"]["in_layer"] == near(chosen["in_layer"])


def scan(n=3000, seed=3):
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1, 1, (3, n))
    i = 1 + 1000 * np.exp(-(q ** 2).sum(0) / 0.05)
    return q[0], q[1], q[2], i


def test_arrays_zero_copy_float32():
    qx, qy, qz, i = (a.astype(np.float32) for a in scan())
    s = rsv.Samples(qx, qy, qz, i)
    assert s.shared and s.memory == 0 and len(s) == qx.size
    back = s.arrays()
    for a, b in zip((qx, qy, qz, i), back):
        np.testing.assert_array_equal(a.astype(np.float64), b)


def test_arrays_copied_float64_2d_noncontiguous():
    qx, qy, qz, i = scan(4000)
    # float64: copied (float32 relative to an origin), values within float32 rounding
    s = rsv.Samples(qx, qy, qz, i)
    assert not s.shared and s.memory > 0 and len(s) == 4000
    for a, b in zip((qx, qy, qz, i), s.arrays()):
        np.testing.assert_allclose(b, a, rtol=1e-6, atol=1e-6)
    # 2-D (as xrayutilities' QConversion.area returns) and non-contiguous views: raveled
    two = [a.reshape(40, 100) for a in (qx, qy, qz, i)]
    s2 = rsv.Samples(*two)
    np.testing.assert_array_equal(s2.arrays()[0], s.arrays()[0])
    strided = [np.asarray(a, dtype=np.float32).reshape(40, 100)[:, ::2] for a in (qx, qy, qz, i)]
    s3 = rsv.Samples(*strided)
    assert len(s3) == 2000 and not s3.shared
    np.testing.assert_allclose(s3.arrays()[0], strided[0].ravel(), rtol=1e-6)
    # integer intensities (detector counts) are fine
    s4 = rsv.Samples(qx, qy, qz, np.round(i).astype(np.uint16))
    assert len(s4) == 4000


def test_arrays_nan_dropped_and_counted():
    qx, qy, qz, i = (a.astype(np.float32) for a in scan(1000))
    qx[5] = np.nan
    i[7] = np.inf
    s = rsv.Samples(qx, qy, qz, i)
    assert not s.shared and len(s) == 998
    assert s.info(spacing=False)["samples"]["dropped"]["nonfinite"] == 2


def test_arrays_frames_and_threshold():
    qx, qy, qz, i = scan(1000)
    frame = np.repeat(np.arange(10), 100)
    s = rsv.Samples(qx, qy, qz, i, frame=frame, threshold=2)
    kept = i >= 2
    assert len(s) == kept.sum() and s.threshold == 2
    np.testing.assert_array_equal(s.frames(), frame[kept])


@pytest.mark.parametrize("bad, message", [
    (lambda q: (q[0][:10], q[1], q[2], q[3]), "values where"),
    (lambda q: (q[0].astype(complex), q[1], q[2], q[3]), "real numbers"),
    (lambda q: (q[0], q[1], q[2], np.array(["a"] * q[0].size)), "real numbers"),
    (lambda q: (q[0], q[1], q[2], q[3] > 0), "real numbers"),
])
def test_arrays_bad(bad, message):
    with pytest.raises(rsv.ArgumentError, match=message):
        rsv.Samples(*bad(scan(100)))


def test_arrays_bad_frame():
    q = scan(100)
    with pytest.raises(rsv.ArgumentError, match="frame: needs integers"):
        rsv.Samples(*q, frame=np.zeros(100))
    with pytest.raises(rsv.ArgumentError, match="frame"):
        rsv.Samples(*q, frame=np.zeros(99, dtype=int))
    with pytest.raises(rsv.ArgumentError, match="32-bit"):
        rsv.Samples(*q, frame=np.full(100, 2**40))


def test_load_errors(tmp_path):
    with pytest.raises(rsv.FileError, match="nothing-here.h5") as e:
        rsv.load(tmp_path / "nothing-here.h5")
    assert isinstance(e.value, OSError) and isinstance(e.value, rsv.Error)
    bad = tmp_path / "bad.csv"
    bad.write_text("1 2 3 4\n1 2 x 4\n")
    with pytest.raises(rsv.FormatError, match="line 2"):
        rsv.load(bad)
    with pytest.raises(rsv.ArgumentError, match="units"):
        rsv.load(bad, units="furlongs")
    with pytest.raises(rsv.ArgumentError, match="batch_size"):
        rsv.load(bad, batch_size=-1)
    notes = tmp_path / "dropped.csv"
    notes.write_text("# qx qy qz I\n0 0 0 1\n")
    with pytest.raises(rsv.EmptyError):
        rsv.render(rsv.load(notes, threshold=5))


def test_shared_arrays_kept_alive_and_module_facts():
    qx, qy, qz, i = (a.astype(np.float32) for a in scan(2000))
    s = rsv.Samples(qx, qy, qz, i)
    want = s.arrays()
    del qx, qy, qz, i  # the samples hold the arrays: nothing dangles
    for a, b in zip(want, s.arrays()):
        np.testing.assert_array_equal(a, b)
    img = rsv.render(s, size=(32, 32), radius=0.2)
    assert np.asarray(img)[..., :3].max() > 0
    assert rsv.colormaps()[0] == "viridis" and "magma" in rsv.colormaps()
    assert rsv.version() == rsv.__version__ and rsv.version().count(".") == 2
    assert "Samples" in repr(s) and str(len(s)) in repr(s)


def test_masked_arrays_leave_masked_samples_out():
    qx, qy, qz, i = scan(1000)
    mask = np.zeros(1000, bool)
    mask[::4] = True
    s = rsv.Samples(qx, qy, qz, np.ma.masked_array(i, mask=mask))
    assert len(s) == 750
    np.testing.assert_allclose(s.arrays()[0], qx[~mask], rtol=1e-6, atol=1e-7)
    both = rsv.Samples(np.ma.masked_array(qx, mask=np.roll(mask, 1)), qy, qz,
                       np.ma.masked_array(i, mask=mask), frame=np.arange(1000) // 100)
    assert len(both) == 500
    np.testing.assert_array_equal(both.frames(), (np.arange(1000) // 100)[~(mask | np.roll(mask, 1))])


def test_empty_input_says_why(tmp_path):
    with pytest.raises(rsv.EmptyError, match="no sample left after filtering \\(read 0"):
        rsv.Samples([], [], [], [])
    with pytest.raises(rsv.EmptyError, match="read 3: 0 below threshold 0, 3 NaN/Inf"):
        rsv.Samples([np.nan] * 3, [1, 2, 3], [1, 2, 3], [1, 2, 3])
    with pytest.raises(rsv.EmptyError, match="read 4: 4 below threshold 100, 0 NaN/Inf"):
        rsv.Samples([1, 2, 3, 4], [1, 2, 3, 4], [1, 2, 3, 4], [1, 2, 3, 4], threshold=100)
    f = tmp_path / "low.csv"
    f.write_text("0 0 0 1\n1 1 1 2\n")
    with pytest.raises(rsv.EmptyError, match="low.csv: no sample left after filtering"):
        rsv.load(f, threshold=5)


def test_bad_argument_types(film):
    with pytest.raises(rsv.ArgumentError, match="threshold='x': needs a number"):
        rsv.load(film, threshold="x")
    with pytest.raises(rsv.ArgumentError, match="threshold"):
        rsv.Samples(*scan(10), threshold="a")
    with pytest.raises(rsv.ArgumentError, match="batch_size"):
        rsv.load(film, batch_size=2.5)
    s = rsv.load(film)
    with pytest.raises(rsv.ArgumentError, match="threshold"):
        s.threshold_at("x")
    assert len(rsv.load(film, columns=["qx", "qy", "qz", "intensity"])) == len(s)
    f = rsv.Field(s, radius=0.01)
    with pytest.raises(rsv.ArgumentError, match="empty"):
        f.probe([[0, 0, 0]], empty="x")
    with pytest.raises(rsv.ArgumentError, match="neighbours"):
        f.probe([[0, 0, 0]], neighbours="x")
    with pytest.raises(rsv.ArgumentError, match="real numbers"):
        f.probe(np.zeros((2, 3), complex))
    with pytest.raises(rsv.ArgumentError, match="size"):
        f.slice((0, 0, 0), (1, 0, 0), (0, 1, 0), size=-5)
    with pytest.raises(rsv.ArgumentError, match="whole numbers"):
        f.slice((0, 0, 0), (1, 0, 0), (0, 1, 0), size=(4.5, 4))


def test_pickle(film):
    import pickle
    s = rsv.load(film)
    t = pickle.loads(pickle.dumps(s))
    assert len(t) == len(s)
    np.testing.assert_array_equal(t.frames(), s.frames())
    np.testing.assert_allclose(t.arrays()[0], s.arrays()[0], rtol=0, atol=1e-7)
    qx, qy, qz, i = (a.astype(np.float32) for a in scan(500))
    shared = rsv.Samples(qx, qy, qz, i)
    again = pickle.loads(pickle.dumps(shared))  # the very floats: the same image
    assert rsv.render(again, size=(24, 24), radius=0.2).png() == \
        rsv.render(shared, size=(24, 24), radius=0.2).png()
