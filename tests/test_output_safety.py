#!/usr/bin/python3
"""No data loss: outputs killed in the middle of a large write.

Usage: test_output_safety.py RSV FIXTURES SHARED [plain|sanitized]

For a PNG (rsv render) and an MP4 (rsv movie, written by an ffmpeg child), the process is
killed with SIGKILL while its temporary file is being written: the previous output must be
intact byte for byte and no partial file may remain (their temporaries have no name). For
an HDF5 output (rsv simulate, which needs a named temporary), SIGTERM removes the temporary;
after a SIGKILL the next write of the same file removes what the dead process left.
"""
import glob
import os
import random
import resource
import shutil
import signal
import subprocess
import sys
import time

from rsvtest import RSV, check, finish, tmpdir

PLAIN = len(sys.argv) < 5 or sys.argv[4] == "plain"
WORK = tmpdir()


def listing(d):
    return sorted(os.listdir(d))


def read(path):
    with open(path, "rb") as f:
        return f.read()


def unnamed_temp_size(pids, directory):
    """Size of an O_TMPFILE file in `directory` held open by one of pids, or -1."""
    real = os.path.realpath(directory)
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:
            continue
        for fd in fds:
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
                if target.startswith(real + "/#") and target.endswith("(deleted)"):
                    return os.stat(f"/proc/{pid}/fd/{fd}").st_size
            except OSError:
                pass
    return -1


def children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as f:
            kids = [int(k) for k in f.read().split()]
    except OSError:
        return []
    return kids + [g for k in kids for g in children(k)]


def kill_mid_write(cmd, directory, sig=signal.SIGKILL, min_bytes=1, limit=120):
    """Starts cmd; once its unnamed temporary file holds min_bytes, sends sig. Returns
    (bytes seen when killed, the process's children then)."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    t0 = time.monotonic()
    seen, kids = -1, []
    while time.monotonic() - t0 < limit and p.poll() is None:
        kids = children(p.pid)
        seen = unnamed_temp_size([p.pid] + kids, directory)
        if seen >= min_bytes:
            p.send_signal(sig)
            break
        time.sleep(0.002)
    p.wait()
    return seen, kids, p.returncode


def wait_gone(pids, limit=60):
    t0 = time.monotonic()
    while time.monotonic() - t0 < limit and any(os.path.exists(f"/proc/{k}") for k in pids):
        time.sleep(0.05)


def make_data(d):
    path = os.path.join(d, "data.txt")
    rng = random.Random(3)
    with open(path, "w") as f:
        for i in range(16 ** 3):
            x, y, z = i % 16, i // 16 % 16, i // 256
            f.write(f"{1 + 0.001 * x + 1e-5 * rng.random():.7f} {0.001 * y:.6f} {0.001 * z:.6f} "
                    f"{1 + 1e4 * rng.random() ** 8:.2f}\n")
    return path


def main():
    data = make_data(WORK)
    common = ["--radius", "0.0015", "--quiet"]

    # ---- PNG: a large image killed while libpng writes it ----
    png = os.path.join(WORK, "out.png")
    r = subprocess.run([RSV, "render", data, "-o", png, "--size", "64x64"] + common, capture_output=True)
    check(r.returncode == 0, f"first render: {r.stderr.decode()[-300:]}")
    before, files = read(png), listing(WORK)
    # 8000 x 8000 looking away from the data: the rays are quick, the PNG write is long
    seen, _, rc = kill_mid_write([RSV, "render", data, "-o", png, "--size", "8000x8000",
                                  "--eye", "0,0,0", "--forward", "0,0,-1", "--background",
                                  "0.3,0.2,0.1"] + common, WORK, min_bytes=4096)
    check(seen >= 4096 and rc == -signal.SIGKILL, f"PNG killed mid-write (saw {seen} bytes, exit {rc})")
    check(read(png) == before, "PNG: the previous image is intact")
    check(listing(WORK) == files, f"PNG: no partial file: {listing(WORK)}")

    # ---- MP4: rsv killed while ffmpeg writes; ffmpeg finishes into the unnamed file ----
    if shutil.which("ffmpeg"):
        mp4 = os.path.join(WORK, "out.mp4")
        with open(mp4, "wb") as f:
            f.write(b"the previous movie")
        files = listing(WORK)
        seen, kids, rc = kill_mid_write([RSV, "movie", data, "--orbit", "400", "--size", "320x240",
                                         "-o", mp4] + common, WORK, min_bytes=1)
        wait_gone(kids)
        check(seen >= 1 and rc == -signal.SIGKILL, f"MP4 killed mid-write (saw {seen} bytes, exit {rc})")
        check(read(mp4) == b"the previous movie", "MP4: the previous movie is intact")
        check(listing(WORK) == files, f"MP4: no partial file: {listing(WORK)}")
    else:
        print("ffmpeg missing: MP4 case skipped")

    # ---- HDF5 (named temporary): SIGTERM cleans up; after SIGKILL the next write does ----
    h5 = os.path.join(WORK, "sim.h5")
    with open(h5, "wb") as f:
        f.write(b"the previous data")
    files = listing(WORK)
    sim = [RSV, "simulate", "--preset", "film-small", "--frames", "64", "--threads", "1", "-o", h5]

    def named_temps():
        return glob.glob(os.path.join(WORK, ".sim.h5.rsv-tmp-*"))

    for sig in (signal.SIGTERM, signal.SIGKILL):
        p = subprocess.Popen(sim, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        t0, grew = time.monotonic(), False
        while time.monotonic() - t0 < 120 and p.poll() is None:
            temps = named_temps()
            if temps and os.path.getsize(temps[0]) > 4096:
                grew = True
                p.send_signal(sig)
                break
            time.sleep(0.005)
        p.wait()
        check(grew and p.returncode == -sig, f"HDF5 {sig.name} mid-write (exit {p.returncode})")
        check(read(h5) == b"the previous data", f"HDF5 {sig.name}: the previous file is intact")
        left = named_temps()
        if sig == signal.SIGTERM:
            check(not left and listing(WORK) == files, f"HDF5 SIGTERM: temporary removed: {listing(WORK)}")
        else:
            check(len(left) == 1, f"HDF5 SIGKILL: the dead process's temporary stays until the next write: {left}")
    # the leftover is removed once untouched for a minute (a live writer elsewhere, e.g. in
    # another PID namespace, would still be changing it): age it
    for t in named_temps():
        os.utime(t, (time.time() - 120, time.time() - 120))
    r = subprocess.run(sim[:-2] + ["--frames", "2", "-o", h5], capture_output=True)
    check(r.returncode == 0 and read(h5)[:8] == b"\x89HDF\r\n\x1a\n", f"HDF5 rewrite: {r.stderr.decode()[-300:]}")
    check(not named_temps() and listing(WORK) == files, f"HDF5: the stale temporary is gone: {listing(WORK)}")

    # ---- HDF5 under a file-size limit (ulimit -f 1 MB): SIGXFSZ ends rsv as before, and its
    # temporary goes with it; the previous file intact ----
    prev = read(h5)
    r = subprocess.run(sim, capture_output=True, preexec_fn=lambda: resource.setrlimit(
        resource.RLIMIT_FSIZE, (1 << 20, resource.getrlimit(resource.RLIMIT_FSIZE)[1])))
    check(r.returncode == -signal.SIGXFSZ, f"HDF5 file-size limit: exit {r.returncode}: {r.stderr.decode()[-300:]}")
    check(read(h5) == prev, "HDF5 file-size limit: the previous file is intact")
    check(not named_temps() and listing(WORK) == files, f"HDF5 file-size limit: no temporary left: {listing(WORK)}")

    # ---- HDF5, the disk filling up (tests/fault_write.c: writes to the temporary fail with
    # ENOSPC after 2 MB): a clear error on one line, exit 1, no crash (HDF5 1.10 crashed at
    # exit after a close that failed), no temporary left, the previous file intact ----
    lib = os.environ.get("RSV_FAULT_LIB")
    if lib:
        prev = read(h5)
        r = subprocess.run(sim, capture_output=True,
                           env={**os.environ, "LD_PRELOAD": lib, "RSV_FAULT_WRITE_BYTES": str(2 << 20)})
        err = r.stderr.decode()
        last = err.strip().splitlines()[-1] if err.strip() else ""
        check(r.returncode == 1 and "writing frame" in last and h5 in last and "No space left" in last,
              f"HDF5 disk full: exit {r.returncode}: {err[-400:]}")
        check(read(h5) == prev, "HDF5 disk full: the previous file is intact")
        check(not named_temps() and listing(WORK) == files, f"HDF5 disk full: no temporary left: {listing(WORK)}")
    else:
        print("disk full case: no fault shim in a sanitized build (its runtime must load first)")

    shutil.rmtree(WORK, ignore_errors=True)
    finish("output_safety")


main()
