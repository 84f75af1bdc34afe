#!/usr/bin/python3
"""Hostile and careless inputs and outputs (issue #22), each made here: HDF5 files that declare
more than they hold (10^12 values of fill in 4 KB, 2^62 bytes, half the chunks never written)
are refused at once in little memory; a text input without a newline (/dev/zero) ends with an
error; a directory input says so; outputs that are devices, pipes or symbolic links are refused
before any work and left as they were; a failing fsync leaves no output (tests/fault_write.c)."""
import os
import resource
import subprocess
import time

import h5py
import numpy as np

from rsvtest import RSV, check, finish, run, tmpdir

d = tmpdir()


def timed(*args, env=None):
    t0 = time.monotonic()
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    p = subprocess.run([RSV, *args], capture_output=True, text=True, timeout=120, env=env)
    return p.returncode, p.stdout, p.stderr, time.monotonic() - t0, max(before, resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss)


# ---- declared sizes ---------------------------------------------------------------------------
huge = os.path.join(d, "huge.h5")
with h5py.File(huge, "w") as f:
    for k in ("qx", "qy", "qz", "intensity"):
        f.create_dataset("entry/data/" + k, shape=(10 ** 12,), dtype="f4", chunks=(65536,), fillvalue=1.0)
bytes_ = os.path.join(d, "bytes.h5")
with h5py.File(bytes_, "w") as f:
    for k in ("qx", "qy", "qz", "intensity"):
        f.create_dataset("entry/data/" + k, shape=(2 ** 62,), dtype="u1", chunks=(1 << 20,), fillvalue=1)
nanfill = os.path.join(d, "nan.h5")
with h5py.File(nanfill, "w") as f:
    for k in ("qx", "qy", "qz", "intensity"):
        f.create_dataset("entry/data/" + k, shape=(10 ** 11,), dtype="f4", chunks=(65536,), fillvalue=np.nan)
part = os.path.join(d, "part.h5")
with h5py.File(part, "w") as f:
    for k in ("qx", "qy", "qz", "intensity"):
        ds = f.create_dataset("entry/data/" + k, shape=(10 ** 6,), dtype="f4", chunks=(1000,), fillvalue=1.0)
        ds[:500000] = np.random.default_rng(1).random(500000)
matrix = os.path.join(d, "matrix.h5")
with h5py.File(matrix, "w") as f:
    f.create_dataset("m", shape=(10 ** 12, 4), dtype="f8", chunks=(4096, 4), fillvalue=2.0)
for path, what in ((huge, "10^12 fill values"), (bytes_, "2^62 bytes"), (nanfill, "NaN fill"),
                   (part, "half the chunks"), (matrix, "an (N, 4) of fill")):
    rc, out, err, took, rss = timed("info", path, "--no-spacing")
    check(rc == 1 and "ever written" in err and os.path.basename(path) in err and took < 10,
          f"{what}: exit {rc} in {took:.1f} s: {err.strip()[-300:]}")
    check(rss < 300 * 1024, f"{what}: peak memory {rss / 1024:.0f} MB")
# a file that holds what it declares, compressed hard, is read
full = os.path.join(d, "zeros.h5")
with h5py.File(full, "w") as f:
    for k in ("qx", "qy", "qz"):
        f.create_dataset("entry/data/" + k, data=np.zeros(10 ** 6, "f4"), chunks=(10 ** 5,), compression="gzip")
    f.create_dataset("entry/data/intensity", data=np.ones(10 ** 6, "f4"), chunks=(10 ** 5,), compression="gzip")
rc, out, err = run("info", full, "--no-spacing")
check(rc == 0 and "kept 1000000" in out, f"a compressed file that holds what it declares: {rc} {err[-200:]}")

# libhdf5 crashing or hanging on a file's metadata: the walk runs first in a child process
# with a budget, so either is an error, not a dead or stuck rsv (the fault is planted in the
# child by RSV_TEST_PROBE_FAULT: no libhdf5 crasher was at hand to commit)
# the inputs that break libhdf5 itself (tests/fuzz/hdf5-library-bugs: crashes, hangs and
# gigabytes inside HDF5 1.10): each is now a clear error, in the budget, never a dead rsv
bugs = os.path.join(os.path.dirname(os.path.abspath(__file__)), "fuzz", "hdf5-library-bugs")
env = {**os.environ, "RSV_HDF5_PROBE_SECONDS": "3"}
outcomes = {}
for name in sorted(os.listdir(bugs)):
    if "-" not in name or name.endswith(".md"):
        continue
    h5 = os.path.join(d, "bug.h5")
    with open(os.path.join(bugs, name), "rb") as f, open(h5, "wb") as g:
        g.write(f.read()[1:])  # (the fuzz input's first byte picks an object path)
    try:
        rc, out, err, took, _ = timed("info", h5, "--no-spacing", env=env)
    except subprocess.TimeoutExpired:
        rc, err, took = "hang", "", 120
    outcomes[name] = rc
    last = err.strip().splitlines()[-1] if err.strip() else ""  # (a sanitizer's report may come first)
    check(rc == 1 and last.startswith("rsv info: ") and "bug.h5" in last and took < 10,
          f"libhdf5 bug {name}: exit {rc} after {took:.1f} s: {err.strip()[:200]}")
check(len(outcomes) >= 20, f"the library-bug inputs replayed: {len(outcomes)}")

env = {**os.environ, "RSV_TEST_PROBE_FAULT": "segv"}
rc, out, err, took, _ = timed("info", full, "--no-spacing", env=env)
check(rc == 1 and "libhdf5 crashed reading the file's metadata and first rows" in err and "signal 11" in err
      and "rsv: crashed" not in err, f"a crash in libhdf5: exit {rc}: {err.strip()}")
env = {**os.environ, "RSV_TEST_PROBE_FAULT": "exit"}
rc, out, err, took, _ = timed("info", full, "--no-spacing", env=env)
check(rc == 1 and "failed in the check (exit status 3)" in err, f"a child that exits 3: exit {rc}: {err.strip()}")
env = {**os.environ, "RSV_TEST_PROBE_FAULT": "hang", "RSV_HDF5_PROBE_SECONDS": "1"}
rc, out, err, took, _ = timed("info", full, "--no-spacing", env=env)
check(rc == 1 and "took over 1 s" in err and took < 6, f"a hang in libhdf5: exit {rc} after {took:.1f} s: {err.strip()}")
env = {**os.environ, "RSV_TEST_PROBE_FAULT": "segv", "RSV_HDF5_PROBE": "0"}
rc, out, err, took, _ = timed("info", full, "--no-spacing", env=env)
check(rc == 0, f"RSV_HDF5_PROBE=0: no child, the file read: {rc} {err.strip()[-200:]}")

# ---- text without a newline, a directory, a device --------------------------------------------
zero = os.path.join(d, "zero.csv")
os.symlink("/dev/zero", zero)
rc, out, err, took, rss = timed("info", zero)
check(rc == 1 and "binary" in err and took < 10, f"/dev/zero as text: exit {rc} in {took:.1f} s: {err.strip()}")
long_line = os.path.join(d, "long.csv")
with open(long_line, "w") as f:
    f.write("1" * 300000)
rc, out, err, took, rss = timed("info", long_line)
check(rc == 1 and "longer than 4096" in err, f"a 300 kB line: exit {rc}: {err.strip()}")
rc, _, err = run("info", d)
check(rc == 1 and "is a directory" in err, f"a directory as input: {rc} {err.strip()}")
dev_h5 = os.path.join(d, "dev.h5")
os.symlink("/dev/zero", dev_h5)
rc, _, err, took, _ = timed("info", dev_h5)
check(rc == 1 and "not a regular file" in err and took < 10, f"/dev/zero as HDF5: {rc} {err.strip()}")

# ---- outputs that are not regular files -------------------------------------------------------
data = os.path.join(d, "cube.csv")
rng = np.random.default_rng(2)
np.savetxt(data, np.column_stack([rng.uniform(-1, 1, (500, 3)), rng.uniform(1, 100, 500)]), delimiter=",")
fifo = os.path.join(d, "out.fifo")
os.mkfifo(fifo)
target = os.path.join(d, "real.png")
link = os.path.join(d, "link.png")
os.symlink(target, link)
for out_path, what, needle in ((fifo, "a FIFO", "pipe"), (link, "a symbolic link", "symbolic link"),
                               ("/dev/null", "/dev/null", "character device")):
    rc, _, err = run("render", data, "-o", out_path, "--size", "16", "--quiet", "--radius", "0.3")
    check(rc == 1 and needle in err and "nothing was read" in err, f"-o {what}: exit {rc}: {err.strip()}")
check(os.path.islink(link) and not os.path.exists(target), "the link is still a link")
check(os.path.exists("/dev/null") and not os.path.isfile("/dev/null"), "/dev/null is still a device")
import stat
check(stat.S_ISFIFO(os.stat(fifo).st_mode), "the FIFO is still a FIFO")
rc, _, err = run("slice", data, "-o", fifo, "--radius", "0.3")
check(rc == 1 and "pipe" in err, f"slice -o a FIFO: {rc} {err.strip()}")

# ---- an HDF5 output over the file size limit, SIGXFSZ ignored: an error, no crash at exit
import signal


def small_files():
    resource.setrlimit(resource.RLIMIT_FSIZE, (200 * 1024, 200 * 1024))
    signal.signal(signal.SIGXFSZ, signal.SIG_IGN)


big = os.path.join(d, "big.h5")
p = subprocess.run([RSV, "simulate", "--preset", "film-small", "-o", big], capture_output=True, text=True,
                   timeout=120, preexec_fn=small_files)
check(p.returncode == 1 and "File too large" in p.stderr and not os.path.exists(big),
      f"simulate over RLIMIT_FSIZE: exit {p.returncode} (139 is the crash at exit): {p.stderr.strip()[-200:]}")
check(not [n for n in os.listdir(d) if ".rsv-tmp-" in n], f"no temporary left: {os.listdir(d)}")

# ---- -o -: the PNG on standard output, every message on stderr, no file named "-"
cwd = os.path.join(d, "cwd")
os.mkdir(cwd)
p = subprocess.run([RSV, "render", data, "-o", "-", "--size", "16", "--radius", "0.3"], capture_output=True,
                   timeout=120, cwd=cwd)
check(p.returncode == 0 and p.stdout[:8] == b"\x89PNG\r\n\x1a\n" and b"wrote" in p.stderr and not os.listdir(cwd),
      f"render -o -: exit {p.returncode}, stdout {p.stdout[:8]!r}, files {os.listdir(cwd)}")
rc, _, err = run("movie", data, "--orbit", "2", "-o", "-")
check(rc == 1 and "standard output takes the PNG of render and slice only" in err, f"movie -o -: {rc} {err.strip()}")

# ---- fsync fails: nothing is renamed into place -----------------------------------------------
lib = os.environ.get("RSV_FAULT_LIB")
if lib:
    out_png = os.path.join(d, "synced.png")
    env = {**os.environ, "LD_PRELOAD": lib, "RSV_FAULT_FSYNC": "1"}
    rc, _, err, _, _ = timed("render", data, "-o", out_png, "--size", "16", "--quiet", "--radius", "0.3", env=env)
    check(rc == 1 and "Input/output error" in err and not os.path.exists(out_png),
          f"fsync failing: exit {rc}, output {'there' if os.path.exists(out_png) else 'absent'}: {err.strip()}")
    check(not [n for n in os.listdir(d) if ".rsv-tmp-" in n], f"no temporary left: {os.listdir(d)}")
    rc, _, err = run("render", data, "-o", out_png, "--size", "16", "--quiet", "--radius", "0.3")
    check(rc == 0 and os.path.exists(out_png), f"without the fault: {rc} {err[-200:]}")

    # a full disk: the PNG's error says so (not libpng's "Write Error"), nothing replaced
    env = {**os.environ, "LD_PRELOAD": lib, "RSV_FAULT_WRITE_BYTES": "100"}
    before = open(out_png, "rb").read()
    rc, _, err, _, _ = timed("render", data, "-o", out_png, "--size", "64", "--quiet", "--radius", "0.3", env=env)
    check(rc == 1 and "No space left on device" in err and open(out_png, "rb").read() == before,
          f"a full disk over an existing PNG: exit {rc}: {err.strip()}")

finish("test_hostile")
