#!/usr/bin/env python3
"""check-includes.py — the include layers of RSV (docs/architecture.md), checked.

Reads every #include "..." in src/, cli/ and include/ and fails on an include from a lower
layer into a higher one, or from a directory with an allow-list into one not on it.

    scripts/check-includes.py [ROOT]     check the tree at ROOT (default: this checkout)
    scripts/check-includes.py --table    print which directory may include which

Output: one line per violation, "file:line: #include "x": from -> to (why)", paths relative
to ROOT, sorted; a count on stderr. Exit status 0: none; 1: violations; 2: usage.
"""
import os
import re
import sys

# ---- the layers: edit here ------------------------------------------------------------
# Bottom to top. A directory may include its own directory and any directory of a lower
# rank. Directories of one rank are siblings: neither includes the other (SAME_RANK_OK).
LAYERS = [
    ["include"],                      # the public header, rsv.h
    ["core"],                         # status, errors, select, hd.h
    ["io"],                           # loaders, dataset, config, atomic files
    ["sim"],                          # the simulator (writes NeXus through io)
    ["index"],                        # the cell grid, the neighbour index
    ["filter", "interp", "analysis"], # each uses the index (median filter, estimates, stats)
    ["ray"],                          # the per-point ray math (RSV_HD, CPU and CUDA)
    ["gpu"],                          # the CUDA backend and its scene
    ["render"],                       # images, slices, TFs, annotations, movies
    ["server"],                       # the HTTP viewer
    ["cli"],                          # the rsv tool
]
SAME_RANK_OK = False

# Directories that may include only their own directory and these, whatever their rank.
ONLY = {
    "cli": ["include"],
    "server": ["include", "core"],
}

# Where a bare "name.h" is looked for after the including file's directory: the include
# directories of CMakeLists.txt (target_include_directories of rsv_objects and rsv).
SEARCH = ["include", "src/server"]

SCANNED = ["src", "cli", "include"]
SUFFIXES = (".c", ".h", ".cu", ".cuh", ".cpp")
# -----------------------------------------------------------------------------------------

RANK = {d: r for r, names in enumerate(LAYERS) for d in names}
INCLUDE = re.compile(r'^\s*#\s*include\s*"([^"]+)"')


def layer_of(rel):
    """The layer of a file (path relative to the root, '/'-separated), or None."""
    parts = rel.split("/")
    if parts[0] in ("include", "cli"):
        return parts[0]
    if parts[0] == "src" and len(parts) > 2:
        return parts[1]
    return None


def allowed(src, dst):
    """None if layer src may include layer dst, else why not."""
    if src == dst:
        return None
    if src in ONLY:
        if dst in ONLY[src]:
            return None
        return "%s may include only %s" % (src, ", ".join([src] + ONLY[src]))
    if dst not in RANK:
        return "%s is not in the layer table" % dst
    if RANK[dst] < RANK[src] or (SAME_RANK_OK and RANK[dst] == RANK[src]):
        return None
    if RANK[dst] == RANK[src]:
        return "%s and %s are siblings" % (src, dst)
    return "%s is above %s" % (dst, src)


def resolve(root, rel, name):
    """The included file, relative to root, or None if it is not in the tree."""
    here = os.path.dirname(rel)
    for base in [here] + SEARCH:
        cand = os.path.normpath(os.path.join(base, name)).replace(os.sep, "/")
        if not cand.startswith("../") and os.path.isfile(os.path.join(root, cand)):
            return cand
    return None


def sources(root):
    for top in SCANNED:
        for dirpath, dirnames, filenames in os.walk(os.path.join(root, top)):
            dirnames.sort()
            for f in sorted(filenames):
                if f.endswith(SUFFIXES):
                    yield os.path.relpath(os.path.join(dirpath, f), root).replace(os.sep, "/")


def check(root):
    """(violations, includes seen, files seen)."""
    out, seen, files = [], 0, 0
    for rel in sources(root):
        files += 1
        src = layer_of(rel)
        with open(os.path.join(root, rel), encoding="utf-8", errors="replace") as fh:
            for lineno, line in enumerate(fh, 1):
                m = INCLUDE.match(line)
                if not m:
                    continue
                seen += 1
                name = m.group(1)
                where = '%s:%d: #include "%s"' % (rel, lineno, name)
                if src is None or (src not in RANK and src not in ONLY):
                    out.append("%s: %s is not in the layer table" % (where, src or rel))
                    continue
                target = resolve(root, rel, name)
                if target is None:
                    out.append("%s: %s -> ? (no such file in the tree)" % (where, src))
                    continue
                dst = layer_of(target)
                why = allowed(src, dst) if dst else "%s is outside the layers" % target
                if why:
                    out.append("%s: %s -> %s (%s)" % (where, src, dst or target, why))
    return out, seen, files


def table():
    names = [d for layer in LAYERS for d in layer]
    for src in names:
        ok = [d for d in names if d != src and allowed(src, d) is None]
        print("%-9s may include %s" % (src, ", ".join([src] + ok)))


def main(argv):
    if argv[1:] == ["--table"]:
        table()
        return 0
    if len(argv) > 2 or (len(argv) == 2 and argv[1].startswith("-")):
        print("usage: check-includes.py [ROOT] | --table", file=sys.stderr)
        return 2
    root = argv[1] if len(argv) == 2 else os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if not os.path.isdir(os.path.join(root, "src")):
        print("check-includes: %s has no src/" % root, file=sys.stderr)
        return 2
    violations, seen, files = check(root)
    for v in violations:
        print(v)
    if violations:
        print("check-includes: %d include(s) break the layers (of %d in %d files); the table is at "
              "the top of scripts/check-includes.py" % (len(violations), seen, files), file=sys.stderr)
        return 1
    print("check-includes: OK (%d includes in %d files)" % (seen, files), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
