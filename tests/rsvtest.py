"""Helpers for the Python tests: run the rsv tool, collect failures, report."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

RSV = sys.argv[1]
FIXTURES = sys.argv[2]
SHARED = sys.argv[3]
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
