#!/usr/bin/python3
"""Writes the seed corpus of every fuzz target into tests/fuzz/corpus/TARGET/ (run once; the
files are committed, and the fuzzers add what they find). Usage: make_seeds.py [CORPUS_DIR]"""
import os
import sys

import h5py
import numpy as np

root = sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "corpus")


def put(target, name, data):
    os.makedirs(os.path.join(root, target), exist_ok=True)
    if isinstance(data, str):
        data = data.encode()
    with open(os.path.join(root, target, "seed-" + name), "wb") as f:
        f.write(data)


# ---- text samples ----
put("text_samples", "plain", "2.5 -3.1 0.7 12\n2.5001 -3.1 0.7 1e5\n2.5002 -3.09 0.71 3\n")
put("text_samples", "header-csv", "qx,qy,qz,intensity\n1,2,3,4\n1.5;2.5;3.5;nan\n1 2 3 inf\r\n")
put("text_samples", "comments", "# a map\n\n  1 2 3 40 # inline\n\t-1e-3\t2e-3\t3\t5.5\n")
put("text_samples", "bad", "1 2 3\n1 2 3 4 5\n1 2 x 4\n")

# ---- config.txt: every key, then some bad lines ----
put("config", "all-keys", """DEFAULT_FOLDER=/data/run1
INTERPOLATION_RADIUS=0.002
RESOLUTION=640x480
INTERPOLATION_MODE=1
NEIGHBOUR_MODE=1
STEP_SIZE=0.001
ANISO_MATRIX=1 0 0 0 1 0 0 0 4
EYE_INITIAL=0.1, -0.2, 0.3
FORWARD_INITIAL=-1 1 -1
GRID_BASE=0 0 0
GRID_SPACING=0.01
VERBOSE=1
FILTERING_THRESHOLD=10
MEDIAN_FILTERING=1
NUM_THREADS=2
COLOR_BANDS=16
DATA_STRUCTURE=0
STEP_FACTOR=2
STEP_LIMIT=8
OPACITY_THRESHOLD=0.95
THRESHOLD_MEDIAN_FILTER=15
VARIOGRAM_RADIUS=0.004
BATCH_SIZE=1000000
MEDIAN_RADIUS=0.003
""")
put("config", "bad-key", "RESOLUTON=512\n")
put("config", "bad-values", "# comment\nRESOLUTION = 20000\nINTERPOLATION_MODE=3\n")
put("config", "kriging", "INTERPOLATION_MODE=0\ninterpolation_radius = 1e-3\nresolution=256\n")

# ---- color.txt (first byte: COLOR_BANDS selector) ----
put("color", "xrgba", b"\x00" + b"0 0 0 0 0\n0.5 255 0 0 40\n1 255 255 255 255\n")
put("color", "legacy", b"\x00" + b"0 0 0 0\n128 0 0 10\n255 255 0 200\n255 255 255 255\n")
put("color", "bands4", b"\x04" + b"# legacy, 4 bands\n0 0 0 0\n10 20 30 40\n50 60 70 80\n255 255 255 255\n")
put("color", "bad", b"\x00" + b"0.5 1 2 3 4\n0.2 1 2 3 4\n")

# ---- batch.txt ----
put("batch", "two-keys", "0.1 0.2 0.3 -1 -1 -1\n30\n0.3 0.2 0.1 -1 0 -1\n")
put("batch", "opposite", "# turn around\n1 0 0 -1 0 0\n10\n-1 0 0 1 0 0\n5\n0 1 0 0 -1 0\n")
put("batch", "bad", "1 2 3 0 0 0\n")

# ---- server requests: first byte picks the route (see fuzz_server_json.c) ----
view = ('{"session":"s1","eye":[1.2,-0.1,0.1],"forward":[-1,1,0.4],"width":12,"height":9,'
        '"mode":"mip","interp":"idw2","tf":[[0,0,0,0,0],[1,255,255,255,255]]}')
put("server_json", "view", b"\x00" + view.encode())
put("server_json", "frame", b"\x01" + b"session=s1&seq=1&level=-1")
put("server_json", "trace", b"\x02" + b'{"session":"s1","eye":[1.2,-0.1,0.1],"forward":[-1,1,0.4],'
    b'"width":12,"height":9,"pixel":[3,4]}')
put("server_json", "slice", b"\x03" + b'{"session":"s1","axis":"z","position":0.03,"width":16,"height":16}')
put("server_json", "parse", b"\x04" + b'{"config":"RESOLUTION=64\\nINTERPOLATION_RADIUS=0.01\\n",'
    b'"color":"0 0 0 0 0\\n1 255 0 0 255\\n"}')
put("server_json", "export", b"\x05" + view.encode())
put("server_json", "info", b"\x06")
put("server_json", "bad-json", b"\x00" + b'{"session":"s1",')
put("server_json", "bad-utf8", b"\x00" + b'{"session":"\xff\xfe","eye":[1,2,3]}')

# ---- CLI options (one argument a line) ----
put("cli_options", "render", "\n".join(["data.h5", "--size", "640x480", "--eye", "0.1,0.2,0.3",
    "--forward", "-1 -1 -1", "--fov", "25", "--step", "0.001", "--mode", "mip", "--skip", "legacy",
    "--step-factor", "3", "--background", "0.1,0.2,0.3", "--colormap", "viridis",
    "--radius", "0.002", "--interp", "kriging", "--kriging-max", "32", "--threshold", "10",
    "--aniso", "1,0,0,0,2,0,0,0,3", "--index", "octree", "--threads", "2", "--median",
    "--median-sigma", "10", "--batch-size", "100000", "--opacity-threshold", "0.9"]))
put("cli_options", "look-at", "--look-at=1,2,3\n--eye=0,0,0\n--size=1024\n--transparent")
put("cli_options", "bad", "--size\n0x5\n--aniso\n1,2,3\n--radius=-1")

# ---- small HDF5 files (first byte: the object path selector) ----
tmp = os.path.join(root, ".h5tmp")
rng = np.random.default_rng(8)


def h5seed(name, sel, write):
    with h5py.File(tmp, "w") as f:
        write(f)
    with open(tmp, "rb") as f:
        put("hdf5", name, bytes([sel]) + f.read())
    os.remove(tmp)


def columns(f, dtype="f4", chunks=None):
    g = f.create_group("entry/data")
    g.attrs["NX_class"] = "NXdata"
    g.attrs["signal"] = "intensity"
    for k, col in enumerate(("qx", "qy", "qz", "intensity")):
        g.create_dataset(col, data=rng.random(12).astype(dtype), chunks=chunks,
                         compression="gzip" if chunks else None)


h5seed("columns", 0, columns)
h5seed("columns-gzip", 1, lambda f: columns(f, "f8", (4,)))
h5seed("matrix", 2, lambda f: f.create_dataset("samples", data=rng.random((9, 4))))
h5seed("int-matrix", 0, lambda f: f.create_dataset("samples", data=rng.integers(0, 9, (9, 4))))
h5seed("wrong-rank", 0, lambda f: f.create_dataset("samples", data=rng.random((2, 3, 4))))
h5seed("empty", 3, lambda f: f.create_group("nothing"))
