"""Helpers for the Python tests: run the rsv tool, collect failures, report."""
import json
import os
import shutil
import struct
import subprocess
import sys
import tempfile
import zlib

RSV = sys.argv[1]
FIXTURES = sys.argv[2]
SHARED = sys.argv[3]  # ../shared/data: the full real measurements, where this machine has them
DATA = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "data")
# the repository's crops of the full files (data/README.md, scripts/make-crops.py)
CROPS = {"au111-34idc.h5": "au111-crop.h5", "zr-dac-1idc.h5": "zr-crop.h5"}
failures = []


def run(*args, check_rc=None, env=None):
    """Runs rsv with args (and env added to the environment); returns (rc, stdout, stderr)."""
    p = subprocess.run([RSV, *map(str, args)], capture_output=True, text=True, timeout=600,
                       env={**os.environ, **env} if env else None)
    if check_rc is not None and p.returncode != check_rc:
        fail(f"rsv {' '.join(map(str, args))}: exit {p.returncode}, expected {check_rc}\n"
             f"stderr: {p.stderr.strip()}")
    return p.returncode, p.stdout, p.stderr


def info_json(*args):
    rc, out, err = run("info", "--json", *args)
    if rc != 0:
        fail(f"rsv info --json {' '.join(map(str, args))}: exit {rc}: {err.strip()}")
        return None
    return json.loads(out)


def real_data(name, crop_ok):
    """The real data set `name` of ../shared/data, for a test: returns (path, full).

    The full file when it exists (full = True). Without it: with RSV_REQUIRE_DATA=1 in the
    environment (CI, where ../shared/data is there) the test fails, naming the missing path,
    and (None, False) comes back; otherwise, when the caller's assertions also hold on the
    repository's crop (crop_ok), the crop in data/ (full = False: the caller checks what
    holds on it), and if they do not, (None, False) after a loud SKIP line naming the path.
    A crop missing from data/ is a failure (the checkout is broken)."""
    full = os.path.join(SHARED, name)
    if os.path.exists(full):
        return full, True
    if os.environ.get("RSV_REQUIRE_DATA") == "1":
        fail(f"{full} is missing, and RSV_REQUIRE_DATA=1 requires the full real data set "
             f"(../shared/data next to the checkout)")
        return None, False
    if not crop_ok:
        print(f"SKIP: {full} is missing: the checks of the full {name} are not run "
              f"(they do not hold on the crop data/{CROPS[name]})", file=sys.stderr)
        return None, False
    crop = os.path.join(DATA, CROPS[name])
    if not os.path.exists(crop):
        fail(f"{crop} is missing (the repository's crop of {name}; scripts/make-crops.py makes it)")
        return None, False
    print(f"NOTE: {full} is missing: running on the repository's crop {crop}", file=sys.stderr)
    return crop, False


def fail(msg):
    failures.append(msg)
    print("FAIL:", msg, file=sys.stderr)


def check(cond, msg):
    if not cond:
        fail(msg)


made = []


def tmpdir():
    """A fresh directory, removed by finish() when the test passes (kept to look at if not)."""
    d = tempfile.mkdtemp(prefix="rsv-test-")
    made.append(d)
    return d


def finish(name):
    if failures:
        print(f"{name}: {len(failures)} failures (files kept in {' '.join(made)})", file=sys.stderr)
        sys.exit(1)
    for d in made:
        shutil.rmtree(d, ignore_errors=True)
    print(f"{name}: ok")
    sys.exit(0)


def read_png(path):
    """A minimal PNG reader (8-bit RGB/RGBA, filters 0-4), independent of RSV's writer:
    the pixels (H x W x channels, int32) and the text chunks (tEXt, iTXt uncompressed)."""
    import numpy as np
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG"
    pos, idat, text, w = 8, b"", {}, 0
    while pos < len(data):
        n, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + n]
        if kind == b"IHDR":
            w, h, depth, ctype = struct.unpack(">IIBB", body[:10])
            ch = 4 if ctype == 6 else 3
        elif kind == b"IDAT":
            idat += body
        elif kind == b"tEXt":
            key, value = body.split(b"\0", 1)
            text[key.decode("latin-1")] = value.decode("latin-1")
        elif kind == b"iTXt":
            key, rest = body.split(b"\0", 1)
            if rest[0] == 0:  # uncompressed
                _lang, rest = rest[2:].split(b"\0", 1)
                _translated, value = rest.split(b"\0", 1)
                text[key.decode("latin-1")] = value.decode("utf-8")
        pos += 12 + n
    raw = zlib.decompress(idat)
    stride = w * ch
    out = np.zeros((h, stride), dtype=np.int32)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw[y * (stride + 1) + 1:(y + 1) * (stride + 1)], dtype=np.uint8).astype(np.int32)
        if f == 0:
            cur = line
        elif f == 1:  # Sub: a running sum along each channel
            cur = np.cumsum(line.reshape(w, ch), axis=0).reshape(-1) & 255
        elif f == 2:
            cur = (line + prev) & 255
        else:
            cur = np.zeros(stride, dtype=np.int32)
            for x in range(stride):
                a = cur[x - ch] if x >= ch else 0
                b = prev[x]
                c = prev[x - ch] if x >= ch else 0
                if f == 3:
                    p = (a + b) // 2
                else:
                    pa, pb, pc = abs(b - c), abs(a - c), abs(a + b - 2 * c)
                    p = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[x] = (line[x] + p) & 255
        out[y] = cur
        prev = cur
    return out.reshape(h, w, ch), text
