#!/usr/bin/python3
"""One list of colormaps: the library's table. `rsv slice --help` and `rsv render --help`
print it through rsv_colormap_name(), `rsv serve`'s /api/info lists the same names in the
same order (colormap_names, and the keys of colormaps), and the page (web/) names none of
them itself: its preset menu can only be built from /api/info (tests/e2e checks the menu)."""
import json
import os
import re
import subprocess
import urllib.request

from rsvtest import RSV, check, finish, run, tmpdir


def help_colormaps(cmd):
    rc, out, _ = run(cmd, "--help")
    line = next((l for l in out.splitlines() if "--colormap NAME" in l), "")
    names = [n.replace(" (default)", "").strip() for n in re.sub(r".*--colormap NAME\s+", "", line).split(",")]
    check(rc == 0 and len(names) >= 6 and "viridis (default)" in line, f"rsv {cmd} --help: {rc} {line!r}")
    return names


library = help_colormaps("slice")
check(help_colormaps("render") == library, "render and slice list the same colormaps")

# the page hard-codes no colormap: each name as a whole word in web/ is a copy of the list
web = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "web")
for f in sorted(os.listdir(web)):
    text = open(os.path.join(web, f), encoding="utf-8", errors="replace").read()
    named = [n for n in library if re.search(r"\b%s\b" % re.escape(n), text)]
    check(not named, f"web/{f} names colormaps itself: {named}")

# /api/info lists the library's, in its order
d = tmpdir()
data = os.path.join(d, "film.h5")
run("simulate", "--preset", "film-small", "--frames", "2", "-o", data, check_rc=0)
p = subprocess.Popen([RSV, "serve", data, "--radius", "0.0072", "--port", "0"],
                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
try:
    line = p.stdout.readline()
    url = line.split("open ", 1)[1].strip() if "open " in line else ""
    info = json.load(urllib.request.urlopen(url + "api/info", timeout=60)) if url else {}
finally:
    p.terminate()
    p.wait(timeout=30)
check(info.get("colormap_names") == library, f"/api/info colormap_names {info.get('colormap_names')} vs {library}")
check(list(info.get("colormaps", {})) == library, f"/api/info colormaps {list(info.get('colormaps', {}))}")

finish("test_web_colormaps")
