#!/usr/bin/python3
"""The cap on a transfer function's control points (RSV_TF_MAX_POINTS, 1024) is said, never
applied silently: rsv render --tf with 1025 lines and --view with 1025 points fail naming the
cap (and the count where it is known); 1024 are taken; rsv serve --tf with 300 points serves
all 300 (the server once cut every TF to 256 points without a word) and its API refuses
1025 naming the count and the cap."""
import json
import os
import subprocess
import urllib.error
import urllib.request

from rsvtest import RSV, check, finish, run, tmpdir

d = tmpdir()
film = os.path.join(d, "film.h5")
run("simulate", "--preset", "film-small", "--frames", "2", "-o", film, check_rc=0)
base = ["--radius", "0.0072", "--threshold", "5", "--size", "16x12", "--quiet"]


def tf_points(n):
    return [[k / n, 10, 20, 30, 40 + k % 200] for k in range(n)]


def tf_file(n):
    path = os.path.join(d, f"tf{n}.txt")
    with open(path, "w") as f:
        for p in tf_points(n):
            f.write("%.6f %d %d %d %d\n" % tuple(p))
    return path


out = os.path.join(d, "out.png")
rc, _, err = run("render", film, "-o", out, *base, "--tf", tf_file(1024))
check(rc == 0, f"render --tf of 1024 points: {rc} {err[-300:]}")
rc, _, err = run("render", film, "-o", out, *base, "--tf", tf_file(1025))
check(rc == 2 and "tf1025.txt: more than 1024 control points" in err, f"render --tf of 1025 points: {rc} {err!r}")

view = os.path.join(d, "view.json")
json.dump({"eye": [1, -1, 3.5], "forward": [-1, 1, -0.5], "tf": tf_points(1025)}, open(view, "w"))
rc, _, err = run("render", film, "-o", out, *base, "--view", view)
check(rc == 2 and '"tf": has 1025 points, over the cap of 1024' in err, f"render --view of 1025 points: {rc} {err!r}")

p = subprocess.Popen([RSV, "serve", film, "--radius", "0.0072", "--port", "0", "--tf", tf_file(300)],
                     stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
try:
    line = p.stdout.readline()
    url = line.split("open ", 1)[1].strip() if "open " in line else ""
    info = json.load(urllib.request.urlopen(url + "api/info", timeout=60)) if url else {}
    check(len(info.get("view", {}).get("tf", [])) == 300,
          f"serve --tf of 300 points serves {len(info.get('view', {}).get('tf', []))}")
    body = json.dumps({"session": "cap", "eye": [1, -1, 3.5], "forward": [-1, 1, -0.5],
                       "tf": tf_points(1025)}).encode()
    req = urllib.request.Request(url + "api/view", body, {"Content-Type": "application/json"})
    try:
        status, msg = urllib.request.urlopen(req, timeout=60).status, ""
    except urllib.error.HTTPError as e:
        status, msg = e.code, json.load(e).get("error", "")
    check(status == 400 and msg == "field 'tf' has 1025 points, over the cap of 1024",
          f"a view of 1025 points: {status} {msg!r}")
finally:
    p.terminate()
    p.wait(timeout=30)

finish("test_tf_cap")
