#!/usr/bin/python3
"""Resource limits: sizes are validated before allocation, and what is allowed either works or
fails with a clear message (never a crash, a hang or silently exhausted memory).

Usage: test_resource_limits.py RSV FIXTURES SHARED [plain|sanitized]

The address-space limit cases (ulimit -v) and the full 16384 x 16384 image run in the plain
build only: the sanitizers reserve terabytes of shadow memory and run several times slower.
"""
import os
import random
import resource
import shutil
import struct
import subprocess
import sys
import tempfile
import time

from rsvtest import RSV, check, finish, tmpdir

PLAIN = len(sys.argv) < 5 or sys.argv[4] == "plain"
WORK = tmpdir()


def run(args, limit_as=None, timeout=240):
    """Runs rsv; returns (exit status, stderr, its peak RSS in MiB)."""
    def pre():
        if limit_as:
            resource.setrlimit(resource.RLIMIT_AS, (limit_as, limit_as))
    with tempfile.TemporaryFile() as err:
        p = subprocess.Popen([RSV] + args, stdout=subprocess.DEVNULL, stderr=err, preexec_fn=pre)
        t0 = time.monotonic()
        while True:
            pid, status, usage = os.wait4(p.pid, os.WNOHANG)
            if pid:
                break
            if time.monotonic() - t0 > timeout:
                p.kill()
                os.wait4(p.pid, 0)
                return "timeout", "", 0
            time.sleep(0.01)
        p.returncode = os.waitstatus_to_exitcode(status)
        err.seek(0)
        return p.returncode, err.read().decode(errors="replace"), usage.ru_maxrss / 1024


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(24)
    return struct.unpack(">II", head[16:24]) if head[:8] == b"\x89PNG\r\n\x1a\n" else None


def make_data(path, n_side):
    rng = random.Random(11)
    with open(path, "w") as f:
        for i in range(n_side ** 3):
            x, y, z = i % n_side, i // n_side % n_side, i // n_side ** 2
            f.write(f"{1 + 0.001 * x + 1e-5 * rng.random():.7f} {0.001 * y:.6f} {0.001 * z:.6f} "
                    f"{1 + 1e3 * rng.random() ** 6:.2f}\n")


def main():
    small, wide = os.path.join(WORK, "small.txt"), os.path.join(WORK, "wide.txt")
    make_data(small, 12)
    make_data(wide, 40)  # 64 000 samples
    out = os.path.join(WORK, "out.png")
    away = ["--eye", "0,0,0", "--forward", "0,0,-1"]  # rays that miss: the image is the cost
    base = [small, "-o", out, "--radius", "0.0015", "--quiet"]

    # image sides: 16384 is the limit, one more is refused before anything is allocated
    rc, err, _ = run(["render"] + base + ["--size", "16385x16385"])
    check(rc == 2 and "16384" in err, f"16385 x 16385 refused: {rc} {err[-200:]}")
    rc, err, _ = run(["render"] + base + ["--size", "0x10"])
    check(rc == 2 and "--size" in err, f"0 x 10 refused: {rc} {err[-200:]}")
    if PLAIN:
        with open(out, "wb") as f:
            f.write(b"previous")
        rc, err, _ = run(["render"] + base + away + ["--size", "16384x16384"], limit_as=700 << 20)
        check(rc == 1 and "out of memory for a 16384x16384 image" in err,
              f"16384^2 under a 700 MiB limit: clear failure ({rc}) {err[-300:]}")
        with open(out, "rb") as f:
            check(f.read() == b"previous", "the failed render left the old file")
        # (a 4096^2 image needs 64 MiB more than the process has: no hang at exit either)
        rc, err, _ = run(["render"] + base + ["--size", "4096x4096"], limit_as=100 << 20, timeout=60)
        check(rc == 1 and "out of memory" in err, f"100 MiB address space: clear failure ({rc}) {err[-300:]}")
        rc, err, peak = run(["render"] + base + away + ["--size", "16384x16384"], timeout=600)
        check(rc == 0 and png_size(out) == (16384, 16384), f"16384^2 renders: {rc} {err[-300:]}")
        print(f"16384 x 16384: peak RSS {peak:.0f} MiB")

    # BATCH_SIZE as large as config.txt allows: the loader still reads in small blocks
    cfg = os.path.join(WORK, "config.txt")
    with open(cfg, "w") as f:
        f.write("BATCH_SIZE=17179869184\nINTERPOLATION_RADIUS=0.0015\n")
    rc, err, peak = run(["render", small, "-o", out, "--config", cfg, "--size", "32x32", "--quiet"])
    check(rc == 0, f"BATCH_SIZE=2^34 works: {rc} {err[-300:]}")
    check(peak < 400, f"BATCH_SIZE=2^34 does not allocate a batch that large: peak {peak:.0f} MiB")
    rc, err, _ = run(["render"] + base + ["--batch-size", str((1 << 34) + 1)])
    check(rc == 2 and "--batch-size" in err, f"--batch-size over 2^34 refused: {rc} {err[-200:]}")

    # the kriging neighbour cap
    rc, err, _ = run(["render"] + base + ["--interp", "kriging", "--kriging-max", "513"])
    check(rc == 2 and "512" in err, f"--kriging-max 513 refused: {rc} {err[-200:]}")
    rc, err, _ = run(["render"] + base + ["--size", "8x8", "--interp", "kriging", "--kriging-max", "512",
                                          "--radius", "0.004"])
    check(rc == 0, f"--kriging-max 512 works: {rc} {err[-300:]}")

    # a radius so wide that every query returns every sample: works, with a warning
    rc, err, _ = run(["render", wide, "-o", out, "--radius", "100", "--threshold", "0", "--size", "12x12",
                      "--quiet"])
    check(rc == 0 and "warning: the radius 100 holds" in err, f"huge radius: works and warns: {rc} {err[-300:]}")
    rc, err, _ = run(["render", wide, "-o", out, "--radius", "0.0015", "--size", "12x12", "--quiet"])
    check(rc == 0 and "warning" not in err, f"a fitting radius gives no warning: {err[-300:]}")

    # a file that crashes the HDF5 library (found by fuzz_hdf5): the crash names the file
    if PLAIN:
        bug = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fuzz", "hdf5-library-bugs",
                           "crash-1be21c92ed749d")
        corrupt = os.path.join(WORK, "corrupt.h5")
        with open(bug, "rb") as f, open(corrupt, "wb") as g:
            g.write(f.read()[1:])  # the first byte is the fuzz target's object selector
        rc, err, _ = run(["info", corrupt])
        if rc == 1:  # an HDF5 that no longer crashes on it: a plain error is right too
            check(corrupt in err, f"corrupted HDF5: error names the file: {err[-300:]}")
        else:
            check(rc == -11 and f"crashed while reading {corrupt}" in err,
                  f"corrupted HDF5 crash reported with the file: {rc} {err[-300:]}")

    shutil.rmtree(WORK, ignore_errors=True)
    finish("resource_limits")


main()
