"""Fixtures of the Python package's tests: the rsv tool, simulated data and the real data sets.

CTest runs pytest here with PYTHONPATH=build/python and RSV_BIN (the CLI the images are compared
with), RSV_SHARED_DATA (../shared/data) and RSV_DATA (the repository's crops) in the
environment."""
import os
import subprocess

import pytest

RSV_BIN = os.environ.get("RSV_BIN", "build/rsv")
SHARED = os.environ.get("RSV_SHARED_DATA", "")
CROPS = os.environ.get("RSV_DATA", "")


def run_cli(*args, check=True):
    """Runs the rsv tool; returns (rc, stdout, stderr)."""
    p = subprocess.run([RSV_BIN, *map(str, args)], capture_output=True, text=True, timeout=600)
    if check and p.returncode != 0:
        raise AssertionError(f"rsv {' '.join(map(str, args))}: exit {p.returncode}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


@pytest.fixture(scope="session")
def film(tmp_path_factory):
    """A small simulated thin-film scan (film-small, 4 frames: ~96 k samples), with frames."""
    path = tmp_path_factory.mktemp("data") / "film.h5"
    run_cli("simulate", "--preset", "film-small", "--frames", "4", "-o", path)
    return str(path)


@pytest.fixture(scope="session")
def film_big(tmp_path_factory):
    """film-small with its 16 frames (383 k samples): for renders that must take a while."""
    path = tmp_path_factory.mktemp("data") / "film16.h5"
    run_cli("simulate", "--preset", "film-small", "-o", path)
    return str(path)


def real(name, crop):
    """The full real data set of ../shared/data, else the repository's crop, else skip."""
    for p in (os.path.join(SHARED, name), os.path.join(CROPS, crop)):
        if p and os.path.exists(p):
            return p
    if os.environ.get("RSV_REQUIRE_DATA") == "1":
        raise AssertionError(f"{name}: neither {SHARED} nor the crop {crop} is there")
    pytest.skip(f"{name} is not on this machine")
