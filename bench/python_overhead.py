#!/usr/bin/env python3
"""What the Python package adds to a render: the same 1024^2 film image from the CLI and from
Python, alternating, in one run.

    PYTHONPATH=build/python python3 bench/python_overhead.py [--data film.h5] [--runs 5]

Rows:
  whole  `rsv render FILE --size 1024 -o x.png` (a process: load, analysis, index, rays,
         PNG) against rsv.load + rsv.render + Image.save in this interpreter;
  view   Renderer.render (a new view of a kept index: the thread, the waits, the image array)
         against the library's own time for the rays (the render's stats.seconds);
the medians, and Python's extra time as a share of the C time.
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

import rsv

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="/tmp/rsv-bench/film.h5")
    ap.add_argument("--rsv", default=os.path.join(HERE, "..", "build", "rsv"))
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--size", type=int, default=1024)
    a = ap.parse_args()
    if not os.path.exists(a.data):
        subprocess.run([a.rsv, "simulate", "--preset", "film", "-o", a.data], check=True)
    out = tempfile.mkdtemp()
    cli, py, view, rays = [], [], [], []
    for k in range(a.runs):
        t = time.perf_counter()
        subprocess.run([a.rsv, "render", a.data, "--size", str(a.size), "-o",
                        os.path.join(out, "cli.png"), "--quiet"], check=True,
                       stderr=subprocess.DEVNULL)
        cli.append(time.perf_counter() - t)
        t = time.perf_counter()
        img = rsv.render(rsv.load(a.data), size=(a.size, a.size))
        img.save(os.path.join(out, "py.png"))
        py.append(time.perf_counter() - t)
        if k == 0:
            same = open(os.path.join(out, "cli.png"), "rb").read() == img.png()
            r = rsv.Renderer(rsv.load(a.data), size=(a.size, a.size))
        t = time.perf_counter()
        v = r.render()
        view.append(time.perf_counter() - t)
        rays.append(v.stats["seconds"])
        print(f"run {k + 1}: cli {cli[-1]:.3f} s, python {py[-1]:.3f} s; view {view[-1]:.4f} s, "
              f"of which rays {rays[-1]:.4f} s", flush=True)
    m = statistics.median
    print(f"\nfilm {a.size}x{a.size}, {a.runs} runs each, alternating; medians; PNG equal: {same}")
    print(f"{'':6} {'C':>9} {'Python':>9} {'extra':>9} {'share':>7}")
    for name, c, p in (("whole", m(cli), m(py)), ("view", m(rays), m(view))):
        print(f"{name:6} {c:8.4f}s {p:8.4f}s {p - c:+8.4f}s {100 * (p - c) / c:+6.1f}%")


if __name__ == "__main__":
    main()
