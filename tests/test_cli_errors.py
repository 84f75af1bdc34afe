#!/usr/bin/python3
"""Bad input through the CLI: one clear line naming the file, the place and the problem, the
exit status of docs/conventions.md §8 (1 failure, 2 usage), never a crash."""
import os

from rsvtest import FIXTURES, check, finish, run, tmpdir

F = FIXTURES
# (arguments, exit status, substrings the message must contain)
DATA_ERRORS = [
    (["info", f"{F}/no-such-file.h5"], 1, ["no-such-file.h5", "cannot open", "No such file"]),
    (["info", f"{F}/not_hdf5.h5"], 1, ["not_hdf5.h5", "not an HDF5 file"]),
    (["info", f"{F}/empty.h5"], 1, ["empty.h5", "empty"]),
    (["info", f"{F}/truncated.h5"], 1, ["truncated.h5", "truncated"]),
    (["info", f"{F}/none.h5"], 1, ["none.h5", "no samples found", "/x (10 x 3)", "/y (5)"]),
    (["info", f"{F}/matrix_n3.h5"], 1, ["matrix_n3.h5", "/m (10 x 3)"]),
    (["info", f"{F}/two_matrices.h5"], 1, ["two_matrices.h5", "/a", "/b", ":/path"]),
    (["info", f"{F}/two_groups.h5"], 1, ["two_groups.h5", "/e1/data", "/e2/data", ":/path"]),
    (["info", f"{F}/wrong_rank.h5"], 1, ["wrong_rank.h5", "/g/qx (10 x 2) has 20 samples", "/g/qy (10) has 10", "raveled"]),
    (["info", f"{F}/wrong_type.h5"], 1, ["wrong_type.h5", "/g/intensity", "string"]),
    (["info", f"{F}/mismatch.h5"], 1, ["mismatch.h5", "/g/qx", "10", "/g/qy", "9"]),
    (["info", f"{F}/empty_columns.h5"], 1, ["empty_columns.h5", "no samples"]),
    (["info", f"{F}/cols_f32.h5:/entry/nothing"], 1, ["cols_f32.h5", "no object /entry/nothing",
                                                       "it holds /entry (group), /entry/data (group), /entry/data/counts (5000)", ":/path"]),
    (["info", f"{F}/cols_f32.h5:/entry/inten"], 1, ["no object /entry/inten", "did you mean /entry/intensity?"]),
    (["info", f"{F}/cols_f32.h5:/entry/nothing/deeper"], 1, ["no object /entry/nothing/deeper", "it holds"]),
    (["info", f"{F}/cols_f32.h5:/entry/intensity"], 1, ["/entry/intensity", "(10)", "(N, 4)"]),
    (["info", f"{F}/cols_f32.h5:/entry"], 1, ["group /entry lacks the columns"]),
    (["info", f"{F}/cols_f32.h5:entry/qx"], 1,
     [f"{F}/cols_f32.h5:entry/qx: no such file", "named from its root", f"{F}/cols_f32.h5:/entry/qx"]),
    (["info", f"{F}/not_hdf5.h5"], 1, [".csv, .txt, .tsv, .xyz or .dat"]),
    (["info", f"{F}/three.csv"], 1, ["three.csv", "line 3", "3 fields, but line 1 has 4"]),
    (["info", f"{F}/five.csv"], 1, ["five.csv", "line 2", "5 fields, but line 1 has 4"]),
    (["info", f"{F}/garbage.txt"], 1, ["garbage.txt", "line 2", "'abc' is not a number"]),
    (["info", f"{F}/long.txt"], 1, ["long.txt", "line 2", "longer than"]),
    (["info", f"{F}/binary.dat"], 1, ["binary.dat", "line 1", "binary"]),
    (["info", f"{F}/only_comments.csv"], 1, ["only_comments.csv", "no samples"]),
    (["info", f"{F}/good.csv", "--threshold", "1e9"], 1,
     ["good.csv", "no sample left after filtering", "700 below threshold"]),
]
USAGE_ERRORS = [
    ([], 2, ["usage"]),
    (["frobnicate"], 2, ["unknown subcommand 'frobnicate'"]),
    (["info"], 2, ["no INPUT"]),
    (["info", "a.h5", "b.h5"], 2, ["one INPUT"]),
    (["info", "--bogus", "a.h5"], 2, ["--bogus"]),
    (["info", "--threshold", "abc", "a.h5"], 2, ["--threshold", "'abc' is not a number"]),
    (["info", "--batch-size", "0", "a.h5"], 2, ["--batch-size", "out of range"]),
    (["info", "--batch-size", "1.5", "a.h5"], 2, ["--batch-size", "not a whole number"]),
    (["info", "--threads", "-3", "a.h5"], 2, ["--threads"]),
    # checked before the input is read (a.h5 does not exist: a late check would say so)
    (["render", "a.h5", "-o", "x.png", "--forward", "0,0,0"], 2, ["--forward 0,0,0: the forward vector is zero"]),
    (["render", "a.h5", "-o", "x.png", "--size", "10x10", "--trace-ray", "10,0"], 2,
     ["--trace-ray: pixel 10,0 is outside the 10x10 image"]),
    (["serve", "a.h5", "--host", "999.1.1.1"], 2, ["--host 999.1.1.1: not an IPv4 address"]),
    (["render", "a.h5", "-o", "x.png", "--aniso", "1,2,0,2,1,0,0,0,1"], 2, ["ANISO_MATRIX is not positive definite"]),
    (["slice", "a.h5", "-o", "x.png", "--index", "grid", "--neighbours", "leaf"], 2, ["needs the octree"]),
    (["simulate", "-o", "x.h5"], 2, ["--preset is required", "film"]),
    (["simulate", "--preset", "film"], 2, ["-o OUT.h5 is required"]),
    (["simulate", "--preset", "nope", "-o", "x.h5"], 2, ["unknown preset 'nope'", "film-small"]),
    (["simulate", "--preset", "film", "--detector", "0x5", "-o", "x.h5"], 2, ["--detector"]),
    (["simulate", "--preset", "film", "--detector", "12by5", "-o", "x.h5"], 2, ["WIDTHxHEIGHT"]),
    (["simulate", "--preset", "film", "--frames", "abc", "-o", "x.h5"], 2, ["--frames"]),
    (["simulate", "--preset", "film", "--seed", "-1", "-o", "x.h5"], 2, ["--seed", "negative"]),
]

for args, want_rc, parts in DATA_ERRORS + USAGE_ERRORS:
    rc, out, err = run(*args)
    what = "rsv " + " ".join(args)
    check(rc == want_rc, f"{what}: exit {rc}, expected {want_rc}; stderr: {err.strip()}")
    for p in parts:
        check(p in err, f"{what}: message lacks {p!r}: {err.strip()!r}")
    if want_rc == 1:
        check(len(err.strip().splitlines()) == 1, f"{what}: expected one line, got {err!r}")
        check(err.startswith("rsv info: "), f"{what}: message should name the command: {err!r}")
    check(rc in (1, 2), f"{what}: crashed or odd exit {rc}")

# --help works everywhere and exits 0
for cmd in (["--help"], ["info", "--help"], ["simulate", "--help"], ["--version"]):
    rc, out, err = run(*cmd)
    check(rc == 0 and out.strip(), f"rsv {' '.join(cmd)}: exit {rc}")

# An output in a missing directory fails cleanly and leaves nothing behind.
d = tmpdir()
rc, out, err = run("simulate", "--preset", "film-small", "--frames", "1", "-o", f"{d}/no/x.h5")
check(rc == 1 and "no/x.h5" in err, f"simulate into a missing directory: {rc} {err!r}")
check(os.listdir(d) == [], f"files left behind: {os.listdir(d)}")
finish("test_cli_errors")
