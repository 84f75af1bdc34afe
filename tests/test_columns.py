#!/usr/bin/python3
"""Which columns are Qx, Qy, Qz and I (issue #21): text files of any number of fields, with a
header whose names RSV knows (qx, qy, qz, intensity/I/data/counts, in any order) or with
--columns (header names or 0-based numbers); (N, M) and (M, N) HDF5 datasets with --columns
numbers (only the four columns are read, in any order); groups whose datasets --columns names.
Each load is checked against the numbers written (bounds and intensity range), and each bad
choice gives an error naming the file, the line or dataset and what it holds."""
import json
import os

import h5py
import numpy as np

from rsvtest import check, finish, run, tmpdir

d = tmpdir()
rng = np.random.default_rng(21)
n = 500
q = rng.uniform(-3, 3, (n, 3))
inten = rng.uniform(1, 1000, n)
hkl = rng.integers(-5, 5, (n, 3)).astype(float)
frame = np.arange(n) // 50
lo, hi = q.min(axis=0), q.max(axis=0)


def info(path, *args):
    rc, out, err = run("info", path, "--json", "--no-spacing", *args)
    return rc, (json.loads(out) if rc == 0 else None), err


def loads_right(what, path, *args):
    """The load gives the bounds and intensity range of q and inten."""
    rc, j, err = info(path, *args)
    ok = rc == 0 and np.allclose(j["bounds"]["lo"], lo, atol=1e-5) and np.allclose(
        j["bounds"]["hi"], hi, atol=1e-5) and np.isclose(j["intensity"]["min"], inten.min(), rtol=1e-6) \
        and np.isclose(j["intensity"]["max"], inten.max(), rtol=1e-6) and j["samples"]["kept"] == n
    check(ok, f"{what}: loads Qx, Qy, Qz, I: rc {rc} {err.strip()[-300:]} {j and (j['bounds'], j['intensity']['max'])}")
    return j


def refused(what, path, args, needles):
    rc, _, err = info(path, *args)
    check(rc != 0 and all(s in err for s in needles), f"{what}: exit {rc}, expected {needles} in: {err.strip()}")


def text(name, header, table):
    path = os.path.join(d, name)
    with open(path, "w") as f:
        if header:
            f.write(header + "\n")
        for row in table:
            f.write(" ".join(repr(float(v)) for v in row) + "\n")
    return path


# ---- text --------------------------------------------------------------------------------
seven = np.column_stack([hkl, q, inten])
p = text("named.txt", "h k l qx qy qz counts", seven)
j = loads_right("7 fields, a header RSV knows", p)
check(j is not None and "columns qx, qy, qz, counts" in j["source"], f"the source names the columns: {j and j['source']}")
loads_right("7 fields, --columns numbers", p, "--columns", "3,4,5,6")
loads_right("7 fields, --columns names", p, "--columns", "QX,qy,qz,counts")  # case aside
refused("a name the header lacks", p, ["--columns", "qx,qy,qz,cnt"], ["named.txt", "'cnt'", "h, k, l, qx, qy, qz, counts"])
refused("a number past the fields", p, ["--columns", "3,4,5,7"], ["named.txt", "line 2", "field 7", "0 to 6"])

reordered = np.column_stack([inten, q])
loads_right("4 fields named in another order", text("reordered.csv", "I,qx,qy,qz", reordered))
loads_right("4 fields, no header: Qx Qy Qz I", text("plain.txt", None, np.column_stack([q, inten])))

bare = np.column_stack([q, frame, inten])
p = text("bare.txt", None, bare)
refused("5 fields, no header", p, [], ["bare.txt", "line 1", "5 fields", "--columns"])
loads_right("5 fields, no header, --columns", p, "--columns", "0,1,2,4")
loads_right("5 fields, no header, --columns, batches of 3", p, "--columns", "0,1,2,4", "--batch-size", "3")
refused("names without a header", p, ["--columns", "qx,qy,qz,I"], ["bare.txt", "no header", "5 fields"])
p = text("unnamed.txt", "a b c d e", bare)
refused("5 fields, a header RSV does not know", p, [], ["unnamed.txt", "a, b, c, d, e", "--columns"])
loads_right("5 fields, its header's names", p, "--columns", "a,b,c,e")

# CSV headers as exported: names with spaces and units, quoted names; units of Q from them
def csv(name, header, table, fmt=repr):
    path = os.path.join(d, name)
    with open(path, "w") as f:
        f.write(header + "\n")
        for row in table:
            f.write(",".join(fmt(float(v)) for v in row) + "\n")
    return path


five = np.column_stack([q, inten, frame])
j = loads_right("names with spaces and units", csv("spaced.csv", "qx [1/A],qy [1/A],qz [1/A],intensity (counts),frame", five))
check(j is not None and "qx [1/A]" in j["source"], f"the source names the header's columns: {j and j['source']}")
loads_right("quoted names", csv("quoted.csv", '"h","k","l","qx","qy","qz","counts"', seven))
loads_right("--columns by a name's base", csv("spaced2.csv", "a [1/A],b [1/A],c [1/A],signal (counts),frame", five),
            "--columns", "a,b,c,signal")
nm = csv("nm.csv", "qx (1/nm),qy (1/nm),qz (1/nm),I", np.column_stack([q * 10, inten]))
j = loads_right("Q in 1/nm by the header", nm)
check(j is not None and "1/nm (the header), converted" in j["source"], f"the source says the conversion: {j and j['source']}")
refused("units of Q RSV does not know", csv("rlu.csv", "qx [r.l.u.],qy,qz,I", np.column_stack([q, inten])), [],
        ["rlu.csv", "'r.l.u.'", "--units"])
refused("two units of Q in the header", csv("mixed.csv", "qx (1/nm),qy (1/A),qz,I", np.column_stack([q, inten])), [],
        ["mixed.csv", "two units", "1/nm", "1/A"])
refused("a name and a number for one field", os.path.join(d, "unnamed.txt"), ["--columns", "a,0,c,e"],
        ["unnamed.txt", "Qx and Qy the same field (0, 0-based)"])
refused("a header narrower than the lines", csv("narrow.csv", "qx,qy,qz", np.column_stack([q, inten])), [],
        ["narrow.csv", "header names 3 columns", "line 2 has 4 fields"])
refused("a header wider than the lines", csv("wide.csv", "qx,qy,qz,I,frame,h", np.column_stack([q, inten])), [],
        ["wide.csv", "header names 6 columns"])

# every line as wide as the first
p = os.path.join(d, "ragged.txt")
with open(p, "w") as f:
    f.write("1 2 3 4 5\n1 2 3 4\n")
refused("a shorter line", p, ["--columns", "0,1,2,4"], ["ragged.txt", "line 2", "4 fields, but line 1 has 5"])

# the choice itself
for bad, needle in (("1,2,3", "three columns"), ("1,2,3,4,5", "more than four"), ("1,,2,3", "Qy column is empty"),
                    ("0,1,2,0", "Qx and I are the same column"), ("0,1,2,-1", "not a column number")):
    rc, _, err = run("render", "--columns", bad, "nothing.h5", "-o", os.path.join(d, "x.png"))
    check(rc == 2 and "--columns" in err and needle in err, f"--columns {bad}: exit {rc}: {err.strip()}")

# ---- HDF5 ----------------------------------------------------------------------------------
wide = np.column_stack([hkl, q[:, 2], q[:, 0], inten, q[:, 1]])  # Qx 4, Qy 6, Qz 3, I 5
path = os.path.join(d, "wide.h5")
with h5py.File(path, "w") as f:
    f["entry/m"] = wide
    f["entry/t"] = np.ascontiguousarray(wide.T)
loads_right("(N, 7) with --columns in any order", path + ":/entry/m", "--columns", "4,6,3,5")
loads_right("(7, N) with --columns", path + ":/entry/t", "--columns", "4,6,3,5")
for b in ("37", "1"):  # batches that start mid-dataset, read column by column
    loads_right(f"(N, 7) in batches of {b}", path + ":/entry/m", "--columns", "4,6,3,5", "--batch-size", b)
    loads_right(f"(7, N) in batches of {b}", path + ":/entry/t", "--columns", "4,6,3,5", "--batch-size", b)
refused("(N, 7) without --columns", path + ":/entry/m", [], ["wide.h5", "/entry/m", f"{n} x 7", "--columns"])
refused("(N, 7): numbers past its columns", path + ":/entry/m", ["--columns", "4,6,3,7"], ["/entry/m", "a column 7 for --columns", "0 to 6"])
refused("(N, 7): names", path + ":/entry/m", ["--columns", "a,b,c,d"], ["/entry/m", "0-based numbers"])
refused("two (N, 7) found", path, ["--columns", "4,6,3,5"], ["wide.h5", "2 datasets", "/entry/m", "/entry/t"])

# a side-by-side block that is not the first four columns: one block read
path2 = os.path.join(d, "block.h5")
with h5py.File(path2, "w") as f:
    f["m"] = np.column_stack([hkl, q, inten])
loads_right("(N, 7), columns 3..6", path2, "--columns", "3,4,5,6")

path3 = os.path.join(d, "group.h5")
with h5py.File(path3, "w") as f:
    g = f.create_group("entry/data")
    for k, col in zip(("Q_par", "Q_perp", "Q_z", "cts"), (*q.T, inten)):
        g[k] = col
    g["h"] = hkl[:, 0]
refused("a group RSV cannot read by itself", path3 + ":/entry/data", [], ["group.h5", "/entry/data", "Q_par", "cts", "--columns"])
loads_right("a group, --columns names", path3 + ":/entry/data", "--columns", "Q_par,Q_perp,Q_z,cts")
loads_right("a group found by --columns names", path3, "--columns", "Q_par,Q_perp,Q_z,cts")
refused("a group, --columns numbers", path3 + ":/entry/data", ["--columns", "0,1,2,3"], ["a group", "names, not numbers", "Q_par"])
refused("a group, a name it lacks", path3 + ":/entry/data", ["--columns", "Q_par,Q_perp,Qz,cts"], ["has no dataset Qz of --columns", "Q_par, Q_perp, Q_z, cts"])

# what to do when nothing is found: --columns for a table, in range, names for 1-D datasets
five_h5 = os.path.join(d, "five.h5")
with h5py.File(five_h5, "w") as f:
    f["table"] = np.ascontiguousarray(np.column_stack([q, inten, frame]).T)
refused("a (5, N) table, no --columns", five_h5, [], ["five.h5", "/table (5 x 500)", "--columns 0,1,2,3"])
refused("a (5, N) table, a number past its columns", five_h5, ["--columns", "0,1,2,5"],
        ["column 5 (0-based)", "0 to 4"])
loads_right("a (5, N) table found by --columns", five_h5, "--columns", "0,1,2,3")
refused("a group's datasets, no --columns", path3, [], ["group.h5", "--columns", "their names"])
refused("a group's datasets, numbers", path3, ["--columns", "0,1,2,3"], ["2-D dataset's columns", "name 1-D datasets"])
# a wrong path: the nearest one the file holds
refused("a misspelt path", path3 + ":/entry/dat", [], ["no object /entry/dat", "did you mean /entry/data?"])
refused("a path a letter off", path3 + ":/entry/dava", [], ["did you mean /entry/data?"])

# 'counts' is an intensity name RSV knows in groups too
path4 = os.path.join(d, "counts.h5")
with h5py.File(path4, "w") as f:
    for k, col in zip(("qx", "qy", "qz", "counts"), (*q.T, inten)):
        f["entry/data/" + k] = col
loads_right("a group with counts", path4)

finish("test_columns")
