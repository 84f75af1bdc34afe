#!/usr/bin/python3
"""The settings travel with the image (issue #20): every PNG that render and movie write
carries its view as JSON in an iTXt chunk `rsv:view` (docs/api.md's view object), and
`rsv render --view FILE` re-renders from such a PNG, from the viewer's saved JSON or from a
movie's views, flags overriding it: the same image byte for byte. Bad views are clear errors."""
import json
import os
import struct
import zlib

from rsvtest import check, finish, read_png, run, tmpdir

d = tmpdir()
data = os.path.join(d, "film.h5")
run("simulate", "--preset", "film-small", "--frames", "6", "-o", data, check_rc=0)


def render(out, *args):
    rc, _, err = run("render", data, "-o", out, "--quiet", "--size", "96x80", *args)
    check(rc == 0, f"render {' '.join(map(str, args))}: exit {rc}: {err[-300:]}")
    return err


def view_of(path):
    return json.loads(read_png(path)[1].get("rsv:view", "{}"))


def same_file(a, b):
    return os.path.exists(a) and os.path.exists(b) and open(a, "rb").read() == open(b, "rb").read()


# ---- the chunk, and the round trip of the default (chosen) settings ----
first = os.path.join(d, "first.png")
render(first)
v = view_of(first)
for key in ("eye", "forward", "fov", "width", "height", "radius", "step", "interp", "mode",
            "background", "tf", "threshold", "tf_range", "colormap"):
    check(key in v, f"the view has '{key}': {sorted(v)}")
check(v.get("width") == 96 and v.get("height") == 80, f"the view's size: {v.get('width')}x{v.get('height')}")
again = os.path.join(d, "again.png")
rc, _, err = run("render", data, "-o", again, "--quiet", "--view", first)
check(rc == 0 and same_file(first, again), f"--view PNG: the same image byte for byte ({rc}: {err[-200:]})")
check("chose" not in err, f"--view PNG chooses nothing from the data: {err[-200:]}")

# every setting that shapes the image, given on the line, travels too
odd = os.path.join(d, "odd.png")
render(odd, "--mode", "mip", "--interp", "idw2", "--threshold", "3", "--radius", "0.01",
       "--colormap", "magma", "--fov", "22", "--background", "0.1,0.2,0.3", "--skip", "none")
odd2 = os.path.join(d, "odd2.png")
rc, _, err = run("render", data, "-o", odd2, "--quiet", "--view", odd)
check(rc == 0 and same_file(odd, odd2), f"--view of a MIP/idw2/magma view: the same bytes ({rc}: {err[-200:]})")
vo = view_of(odd)
check(vo.get("mode") == "mip" and vo.get("interp") == "idw2" and vo.get("colormap") == "magma"
      and vo.get("threshold") == 3 and vo.get("radius") == 0.01 and vo.get("skip") == "none",
      f"the view records mode, interp, colormap, threshold, radius, skip: {vo}")

# flags override the view
small = os.path.join(d, "small.png")
rc, _, err = run("render", data, "-o", small, "--quiet", "--view", first, "--size", "40x30", "--mode", "sum")
vs = view_of(small) if rc == 0 else {}
check(rc == 0 and vs.get("width") == 40 and vs.get("height") == 30 and vs.get("mode") == "sum"
      and vs.get("eye") == v.get("eye"), f"flags win over --view: {rc} {err[-200:]}")

# an annotated figure says where its view lies; the view re-renders the plain image
fig = os.path.join(d, "fig.png")
render(fig, "--annotate", "--view", first)
vf = view_of(fig)
check(len(vf.get("offset", [])) == 2 and len(vf.get("figure", [])) == 2
      and vf["figure"][0] > vf["offset"][0] + 96, f"an annotated view has offset and figure: {vf.get('offset')} {vf.get('figure')}")
plain = os.path.join(d, "plain.png")
rc, _, _ = run("render", data, "-o", plain, "--quiet", "--view", fig)
check(rc == 0 and same_file(plain, first), "--view of an annotated figure renders the plain view")
if "offset" in vf:
    px = read_png(fig)[0]
    x0, y0 = int(vf["offset"][0]), int(vf["offset"][1])
    inner = px[y0:y0 + 80, x0:x0 + 96, :3]
    check((inner == read_png(first)[0][..., :3]).all(axis=2).mean() > 0.75,
          "the figure holds the view's pixels at its offset (where no axis is drawn)")

# the viewer's saved JSON: a view object with eye, forward and a few settings
saved = os.path.join(d, "rsv-view.json")
with open(saved, "w") as f:
    json.dump({"eye": v["eye"], "forward": v["forward"], "fov": v["fov"], "width": 96, "height": 80,
               "radius": v["radius"], "step": v["step"], "threshold": v["threshold"],
               "interp": "idw1", "mode": "dvr", "background": [0, 0, 0], "tf": v["tf"],
               "session": "abc"}, f, indent=1)
from_json = os.path.join(d, "from-json.png")
rc, _, err = run("render", data, "-o", from_json, "--quiet", "--view", saved)
check(rc == 0, f"--view of the viewer's JSON works: {err[-200:]}")
if rc == 0:
    a, b = read_png(from_json)[0], read_png(first)[0]
    check(abs(a.astype(float) - b).max() <= 1, "the viewer's JSON (TF as 0-255 points) gives the image within 1/255")

# an older viewer's saved view (a square "size" instead of width and height)
older = os.path.join(d, "older-view.json")
with open(older, "w") as f:
    json.dump({"eye": v["eye"], "forward": v["forward"], "size": 64}, f)
from_older = os.path.join(d, "from-older.png")
rc, _, err = run("render", data, "-o", from_older, "--quiet", "--view", older)
check(rc == 0 and read_png(from_older)[0].shape[:2] == (64, 64), f"--view with 'size': a 64x64 image ({err[-200:]})")

# a movie: every frame's view, a line each; its PNG frames carry theirs
mp4 = os.path.join(d, "orbit.mp4")
frames = os.path.join(d, "frames")
rc, _, err = run("movie", data, "--orbit", "3", "--size", "48x40", "-o", mp4, "--frames-dir", frames, "--quiet")
views = mp4 + ".views.jsonl"
if os.path.exists(views):
    lines = open(views).read().splitlines()
    check(len(lines) == 3, f"the movie's views: {len(lines)} lines for 3 frames")
    f1 = os.path.join(frames, "frame-00001.png")
    check(json.loads(lines[1]) == view_of(f1), "frame 1's PNG carries the view of line 2")
    first_frame = os.path.join(d, "movie-0.png")
    rc2, _, err2 = run("render", data, "-o", first_frame, "--quiet", "--view", views)
    check(rc2 == 0 and same_file(first_frame, os.path.join(frames, "frame-00000.png")),
          f"--view of a movie's views renders its first frame: {err2[-200:]}")
else:
    check(rc != 0 and "ffmpeg" in err, f"the movie's views file is written: {rc} {err[-200:]}")


# ---- bad views: one line naming the file and what is wrong, exit 2 (1 if unreadable) ----
def png_without_chunk(path):
    raw = b"".join(b"\0" + b"\x10\x20\x30" * 4 for _ in range(3))
    chunk = lambda k, b: struct.pack(">I", len(b)) + k + b + struct.pack(">I", zlib.crc32(k + b))
    with open(path, "wb") as f:
        f.write(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 4, 3, 8, 2, 0, 0, 0))
                + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


bad = {}
for name, body in (("binary.bin", b"\x00\x01\x02garbage"), ("text.json", b"hello"),
                   ("array.json", b"[1, 2]"), ("width.json", b'{"width": 100000}'),
                   ("eye.json", b'{"eye": [1, 2]}'), ("forward.json", b'{"forward": [0, 0, 0]}'),
                   ("fov.json", b'{"fov": 200}'), ("mode.json", b'{"mode": "xray"}'),
                   ("tf.json", b'{"tf": [[0.5, 0, 0, 0, 0], [0.2, 1, 1, 1, 1]]}'),
                   ("radius.json", b'{"radius": -1}'), ("trailing.json", b'{"fov": 20} junk'),
                   ("truncated.png", open(first, "rb").read()[:200])):
    path = os.path.join(d, name)
    with open(path, "wb") as f:
        f.write(body)
    bad[name] = path
nochunk = os.path.join(d, "nochunk.png")
png_without_chunk(nochunk)
bad["nochunk.png"] = nochunk
want = {"binary.bin": "neither a PNG nor a JSON", "text.json": "not a JSON view", "array.json": "not a JSON view",
        "width.json": '"width"', "eye.json": '"eye"', "forward.json": '"forward"', "fov.json": '"fov"',
        "mode.json": '"mode"', "tf.json": '"tf"', "radius.json": '"radius"', "trailing.json": "not a JSON view",
        "truncated.png": "damaged PNG", "nochunk.png": "no 'rsv:view' chunk"}
out = os.path.join(d, "never.png")
for name, path in bad.items():
    rc, _, err = run("render", data, "-o", out, "--view", path)
    check(rc == 2 and path in err and want[name] in err and err.count("\n") == 1,
          f"--view {name}: exit {rc}, one line naming the file and '{want[name]}': {err!r}")
    check(not os.path.exists(out), f"--view {name}: no image written")
rc, _, err = run("render", data, "-o", out, "--view", os.path.join(d, "missing.png"))
check(rc == 1 and "missing.png" in err and "cannot read" in err, f"--view of a missing file: {rc} {err!r}")

finish("test_view")
