"""rsv.render, rsv.Renderer and rsv.Image: the CLI's PNG byte for byte, the camera, the
errors, the GIL released, Ctrl-C, progress, and no leak over 1,000 renders."""
import os
import resource
import signal
import struct
import threading
import time
import zlib

import numpy as np
import pytest

import rsv
from conftest import real, run_cli


def cli_png(tmp_path, data, *args, name="cli.png"):
    out = tmp_path / name
    run_cli("render", data, "-o", out, "--quiet", *args)
    return out.read_bytes()


def png_rgba(data):
    """The pixels of an 8-bit RGB/RGBA PNG without filters beyond libpng's (decoded here)."""
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, w = 8, b"", None
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
        elif kind == b"IDAT":
            idat += body
        pos += 12 + n
    ch = 4 if ctype == 6 else 3
    raw = zlib.decompress(idat)
    out = np.zeros((h, w * ch), np.int32)
    stride = w * ch + 1
    for y in range(h):
        f, row = raw[y * stride], np.frombuffer(raw[y * stride + 1:(y + 1) * stride], np.uint8)
        row = row.astype(np.int32)
        prev = out[y - 1] if y else np.zeros(w * ch, np.int32)
        if f == 0:
            cur = row
        elif f == 2:
            cur = (row + prev) & 255
        else:  # Sub, Average, Paeth need the running left neighbour
            cur = np.zeros(w * ch, np.int32)
            for x in range(w * ch):
                left = cur[x - ch] if x >= ch else 0
                up, ul = prev[x], (prev[x - ch] if x >= ch else 0)
                if f == 1:
                    pred = left
                elif f == 3:
                    pred = (left + up) // 2
                else:
                    p = left + up - ul
                    pa, pb, pc = abs(p - left), abs(p - up), abs(p - ul)
                    pred = left if pa <= pb and pa <= pc else up if pb <= pc else ul
                cur[x] = (row[x] + pred) & 255
        out[y] = cur
    return out.reshape(h, w, ch).astype(np.uint8)


CASES = [
    ("default", {}, []),
    ("mip magma", dict(mode="mip", colormap="magma"), ["--mode", "mip", "--colormap", "magma"]),
    ("idw2, radius", dict(interp="idw2", radius=0.02), ["--interp", "idw2", "--radius", "0.02"]),
    ("camera and tf-range", dict(eye=(0.6, -0.5, 0.4), look_at=(0, 0, 0.05), fov=25,
                                 tf_range=(10, 3000, 4)),
     ["--eye", "0.6,-0.5,0.4", "--look-at", "0,0,0.05", "--fov", "25",
      "--tf-range", "10,3000,4"]),
    ("transparent sum", dict(mode="sum", transparent=True), ["--mode", "sum", "--transparent"]),
    ("kriging", dict(interp="kriging", kriging_max=16), ["--interp", "kriging",
                                                         "--kriging-max", "16"]),
]


@pytest.mark.parametrize("name, kw, flags", CASES, ids=[c[0] for c in CASES])
def test_png_equals_cli(tmp_path, film, name, kw, flags):
    s = rsv.load(film)
    img = rsv.render(s, size=(96, 80), **kw)
    want = cli_png(tmp_path, film, "--size", "96x80", *flags)
    img.save(tmp_path / "py.png")
    got = (tmp_path / "py.png").read_bytes()
    assert got == want, name
    rgba = np.asarray(img)
    assert rgba.shape == (80, 96, 4) and rgba.dtype == np.uint8
    dec = png_rgba(want)
    np.testing.assert_array_equal(rgba[..., :dec.shape[2]], dec)
    assert img.view["width"] == 96 and img.view["input"].startswith(film)
    assert img._repr_png_() == want


def test_threshold_equals_cli(tmp_path, film):
    """--threshold T reads only I >= T: rsv.load(path, threshold=T) is the same samples, and
    the same PNG; a threshold at render time on samples loaded without one drops the same
    samples, kept as float32 relative to the full set's origin (not the filtered one's): the
    analysis moves in the last float bits, the image by at most a level or two."""
    want = cli_png(tmp_path, film, "--size", "96x80", "--threshold", "12", "--radius", "0.02")
    s12 = rsv.load(film, threshold=12)
    assert rsv.render(s12, size=(96, 80), radius=0.02).png() == want
    later = rsv.render(rsv.load(film), size=(96, 80), radius=0.02, threshold=12)
    assert later.view["threshold"] == 12
    diff = np.abs(np.asarray(later)[..., :3].astype(int) - png_rgba(want))
    assert diff.max() <= 2 and diff.mean() < 0.05, (diff.max(), diff.mean())


def test_tf_file_and_points_equal_cli(tmp_path, film):
    tf = tmp_path / "tf.txt"
    rows = [(0, 0, 0, 0, 0), (0.3, 0, 0, 255, 0), (0.6, 255, 128, 0, 40), (1, 255, 255, 255, 200)]
    tf.write_text("".join(" ".join(map(str, r)) + "\n" for r in rows))
    s = rsv.load(film)
    want = cli_png(tmp_path, film, "--size", "64x64", "--tf", tf)
    assert rsv.render(s, size=(64, 64), tf=tf).png() == want
    assert rsv.render(s, size=(64, 64), tf=str(tf)).png() == want
    assert rsv.render(s, size=(64, 64), tf=rows).png() == want


def test_real_data_equals_cli(tmp_path):
    for name, crop in (("zr-dac-1idc.h5", "zr-crop.h5"), ("au111-34idc.h5", "au111-crop.h5")):
        path = real(name, crop)
        img = rsv.render(rsv.load(path), size=(128, 128))
        assert img.png() == cli_png(tmp_path, path, "--size", "128x128"), name
        assert np.asarray(img)[..., :3].max() > 0, f"{name}: an empty image"


def test_renderer_views_equal_one_shot_renders(tmp_path, film):
    s = rsv.load(film)
    r = rsv.Renderer(s, size=(64, 48))
    chosen = r.chosen
    assert set(chosen) >= {"threshold", "radius", "tf_range", "eye", "look_at"}
    first = r.render()
    assert first.png() == rsv.render(s, size=(64, 48)).png()
    eye = (0.5, 0.5, 0.5)
    moved = r.render(eye=eye)
    assert moved.png() == cli_png(tmp_path, film, "--size", "64x48", "--eye", "0.5,0.5,0.5")
    assert r.camera["eye"] == eye
    # back to the first camera: the first image again, with nothing rebuilt
    again = r.render(eye=first.view["eye"], forward=first.view["forward"])
    np.testing.assert_array_equal(np.asarray(again), np.asarray(first))
    narrow = r.render(fov=10)
    assert r.camera["fov"] == 10 and r.camera["eye"] == tuple(again.view["eye"])
    assert narrow.view["fov"] == 10
    assert r.device["device"] in ("cpu", "cuda")


@pytest.mark.parametrize("kw, error, message", [
    (dict(size=(0, 10)), rsv.ArgumentError, "size"),
    (dict(size=(10,)), rsv.ArgumentError, "size"),
    (dict(mode="xray"), rsv.ArgumentError, "'dvr', 'mip', 'sum'"),
    (dict(radius=-1), rsv.ArgumentError, "radius"),
    (dict(radius="wide"), rsv.ArgumentError, "radius"),
    (dict(interp="cubic"), rsv.ArgumentError, "interp"),
    (dict(colormap="jet"), rsv.ArgumentError, "viridis"),
    (dict(colormap="magma", tf=[(0, 0, 0, 0, 0), (1, 1, 1, 1, 1)]), rsv.ArgumentError, "give one"),
    (dict(forward=(1, 0, 0), look_at=(0, 0, 0)), rsv.ArgumentError, "give one"),
    (dict(eye=(1, 2)), rsv.ArgumentError, "eye"),
    (dict(eye=(0, 0, 0), look_at=(0, 0, 0)), rsv.ArgumentError, "eye itself"),
    (dict(fov=200), rsv.ArgumentError, "fov"),
    (dict(aniso=np.diag([1, -1, 1])), rsv.ArgumentError, "positive definite"),
    (dict(aniso=[1, 2]), rsv.ArgumentError, "3x3"),
    (dict(tf="/nonexistent/tf.txt"), rsv.FileError, "/nonexistent/tf.txt"),
    (dict(tf=[(0, 0, 0)]), rsv.ArgumentError, "rows"),
    (dict(tf_range=(5000, 10)), rsv.ArgumentError, "low < high"),
    (dict(tf_range=(float("nan"), 10)), rsv.ArgumentError, "low < high"),
    (dict(tf_range=(-5, 1e5)), rsv.ArgumentError, "0 <= low"),
    (dict(tf_range=(1, float("inf"))), rsv.ArgumentError, "finite"),
    (dict(tf_range=(0.5, 1)), rsv.ArgumentError, "empty"),
    (dict(fov=0), rsv.ArgumentError, r"fov=0: needs a number in \(0, 180\) degrees"),
    (dict(radius=0), rsv.ArgumentError, "radius=0: needs a number > 0"),
    (dict(threshold=float("nan")), rsv.ArgumentError, "not NaN"),
    (dict(step=-1), rsv.ArgumentError, "step=-1: needs a number > 0"),
    (dict(size=(True, True)), rsv.ArgumentError, "whole numbers"),
    (dict(size=(64.5, 64)), rsv.ArgumentError, "whole numbers"),
    (dict(sise=(8, 8)), rsv.ArgumentError, "did you mean 'size'"),
    (dict(threshold=1e30), rsv.EmptyError, ""),
    (dict(background=(2, 0, 0)), rsv.ArgumentError, "background"),
    (dict(transparent="yes"), rsv.ArgumentError, "True or False"),
    (dict(brightness=2), rsv.ArgumentError, "unknown setting 'brightness'"),
])
def test_render_errors(film, kw, error, message):
    s = rsv.load(film)
    with pytest.raises(error, match=message):
        rsv.render(s, **kw)


def test_paths_and_wrong_objects(tmp_path, film):
    a = rsv.render(film, size=(32, 32))  # a path is loaded
    assert a.png() == rsv.render(rsv.load(film), size=(32, 32)).png()
    for bad in (None, 5, np.zeros((10, 4))):
        with pytest.raises(TypeError, match="rsv.Samples"):
            rsv.render(bad)
    with pytest.raises(TypeError, match="rsv.Samples"):
        rsv.Field([1, 2, 3])
    assert rsv.suggest(film)["tf_range"][2] >= 1  # low, high, steps


def test_device_error_without_gpu(film):
    if rsv._rsv.cuda_available()[0]:
        pytest.skip("this machine has a GPU")
    with pytest.raises(rsv.DeviceError, match="GPU") as e:
        rsv.render(rsv.load(film), size=(16, 16), device="cuda")
    assert isinstance(e.value, RuntimeError)


def test_errors_are_value_and_os_errors(film):
    s = rsv.load(film)
    with pytest.raises(ValueError):
        rsv.render(s, mode="xray")
    with pytest.raises(rsv.Error):
        rsv.render(s, mode="xray")
    r = rsv.Renderer(s, size=(16, 16))
    with pytest.raises(rsv.ArgumentError, match="finite"):
        r.render(eye=(np.nan, 0, 0))
    with pytest.raises(TypeError, match="progress"):
        r.render(progress=5)
    with pytest.raises(OSError, match="cannot"):
        r.render().save("/nonexistent-dir/x.png")


def slow_renderer(film_big):
    """A render of a few seconds on 2 cores: kriging over many neighbours at 512 x 512."""
    return rsv.Renderer(rsv.load(film_big), size=(512, 512), interp="kriging", kriging_max=64,
                        threshold=0, skip="none", opacity_threshold=1, threads=1)


def test_gil_released_and_ctrl_c(film_big):
    r = slow_renderer(film_big)
    ticks = []
    stop = threading.Event()

    def count():
        while not stop.is_set():
            ticks.append(time.perf_counter())
            time.sleep(0.001)

    t = threading.Thread(target=count)
    sent = {}

    def interrupt():
        time.sleep(0.8)
        sent["at"] = time.perf_counter()
        os.kill(os.getpid(), signal.SIGINT)

    k = threading.Thread(target=interrupt)
    t.start()
    k.start()
    start = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        r.render()
    raised = time.perf_counter()
    stop.set()
    t.join()
    k.join()
    # the other thread ran all along (the GIL was released)
    during = [x for x in ticks if start < x < sent["at"]]
    assert len(during) > 100, f"only {len(during)} ticks of the other thread in {sent['at'] - start:.2f} s"
    latency = raised - sent["at"]
    print(f"Ctrl-C to KeyboardInterrupt: {latency * 1e3:.0f} ms")
    assert latency < 0.5, f"the render took {latency:.2f} s to stop"
    # the renderer still works: a small view renders to completion
    r2 = rsv.Renderer(rsv.load(film_big), size=(32, 32))
    a = r2.render()
    assert np.asarray(a)[..., :3].max() > 0


def test_progress(film):
    r = rsv.Renderer(rsv.load(film), size=(256, 256), threads=1)
    seen = []
    img = r.render(progress=seen.append)
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)
    assert np.array_equal(np.asarray(img), np.asarray(r.render()))
    assert np.asarray(r.render(progress=True)).shape == (256, 256, 4)  # tqdm, or a line

    class Stop(Exception):
        pass

    def stop(f):
        raise Stop()

    big = rsv.Renderer(rsv.load(film), size=(1024, 1024), threads=1, skip="none",
                       opacity_threshold=1)
    with pytest.raises(Stop):
        big.render(progress=stop)


def rss_mb():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def test_no_leak_over_1000_renders():
    rng = np.random.default_rng(1)
    q = rng.uniform(-1, 1, (3, 2000)).astype(np.float32)
    i = (1 + 100 * np.exp(-(q.astype(np.float64) ** 2).sum(0) / 0.1)).astype(np.float32)
    s = rsv.Samples(q[0], q[1], q[2], i)
    refs = [sys_refcount(a) for a in (q, i)]

    def one():
        img = rsv.render(s, size=(64, 64), radius=0.2)
        np.asarray(img).sum()
        img.png()
        return rsv.probe(s, q.T[:10].astype(np.float64), radius=0.2)

    for _ in range(100):  # warm up: allocator pools, OpenMP threads
        one()
    before = rss_mb()
    for _ in range(1000):
        one()
    grown = rss_mb() - before
    print(f"RSS grew {grown:.2f} MB over 1,000 renders")
    # a leaked 64 x 64 image alone would be 16 MB; a leaked field, far more. (ASan keeps
    # freed blocks in quarantine: RSS grows there whatever happens, so it is not measured.)
    if os.environ.get("RSV_SANITIZED") != "1":
        assert grown < 4, f"RSS grew {grown:.1f} MB over 1,000 renders"
    assert [sys_refcount(a) for a in (q, i)] == refs
    del s


def sys_refcount(o):
    import sys
    return sys.getrefcount(o)
