#!/usr/bin/python3
"""rsv render and rsv movie from the command line: every bad value gives a clear message
and the exit status of docs/conventions.md §8, never a crash, and never touches an
existing output; the legacy config.txt and DEFAULT_FOLDER, --annotate, --trace-ray, --transparent, odd sizes;
movies from batch.txt and --orbit, and without ffmpeg the frames are kept."""
import os
import re
import shutil
import subprocess

from rsvtest import RSV, check, finish, run, tmpdir

d = tmpdir()
film = os.path.join(d, "film.h5")
run("simulate", "--preset", "film-small", "--frames", "4", "-o", film, check_rc=0)
base = ["--radius", "0.0072", "--threshold", "5", "--size", "48x32", "--quiet"]


def png_size(path):
    with open(path, "rb") as f:
        head = f.read(26)
    check(head[:8] == b"\x89PNG\r\n\x1a\n", f"{path}: not a PNG")
    return int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big"), head[25]


out = os.path.join(d, "out.png")
run("render", film, "-o", out, *base, check_rc=0)
check(png_size(out) == (48, 32, 2), "48x32 RGB image")
before = open(out, "rb").read()

tf_bad = os.path.join(d, "bad_tf.txt")
open(tf_bad, "w").write("0 0 0 0 0\n0.6 1 1 1 1\n0.5 2 2 2 2\n")
cfg_bad = os.path.join(d, "bad_config.txt")
open(cfg_bad, "w").write("INTERPOLATION_RADIUS=0.01\nSTEP_SIZ=0.002\n")
bad = [
    (["--radius", "0"], 2, "--radius"),
    (["--radius", "nan"], 2, "not a number"),
    (["--radius", "-1"], 2, "--radius: -1 must be greater than 0"),
    (["--radius", "1e400"], 2, "--radius: 1e400 is not a finite number"),
    (["--radius", "-inf"], 2, "--radius: -inf is not a finite number"),
    (["--radius", "1e-400"], 2, "--radius: 1e-400 is too close to 0 for a double"),
    (["--step", "0"], 2, "--step"),
    (["--step", "-1"], 2, "--step"),
    (["--fov", "0"], 2, "(0, 180)"),
    (["--fov", "180"], 2, "(0, 180)"),
    (["--eye", "1,1,1", "--look-at", "1,1,1"], 2, "--look-at: the look-at point 1,1,1 is the eye itself: the camera looks nowhere"),
    (["--forward", "0,0,0"], 2, "forward vector is zero"),
    (["--aniso", "1,2,0,2,1,0,0,0,1"], 2, "not positive definite"),
    (["--tf", os.path.join(d, "missing.txt")], 1, "missing.txt: cannot open"),
    (["--tf", tf_bad], 2, "bad_tf.txt: line 3: x = 0.5 is not greater than the previous 0.6"),
    (["--size", "0x10"], 2, "--size"),
    (["--size", "16385x10"], 2, "--size"),
    (["--size", "abc"], 2, "WIDTHxHEIGHT"),
    (["--config", cfg_bad], 2, "bad_config.txt: line 2: unknown key STEP_SIZ (did you mean STEP_SIZE?)"),
    (["--config", os.path.join(d, "nope.txt")], 1, "nope.txt: cannot open"),
    (["--mode", "xray"], 2, "dvr, mip or sum"),
    (["--skip", "some"], 2, "exact, legacy or none"),
    (["--opacity-threshold", "0"], 2, "--opacity-threshold"),
    (["--background", "1,2"], 2, "--background"),
    (["--background", "300,0,0"], 2, "0-255"),
    (["--colormap", "jet"], 2, "unknown colormap 'jet'"),
    (["--trace-ray", "1.5,2"], 2, "--trace-ray"),
    (["--trace-ray", "100,1"], 2, "outside the 48x32 image"),
    (["--interp", "idw:0"], 2, "idw:U"),
    (["--device", "gpu"], 2, "--device: 'gpu' is not auto, cpu or cuda"),
    (["--repeat", "0"], 2, "--repeat"),
    (["--repeat", "x"], 2, "--repeat"),
    # two flags for one setting are refused, not one silently ignored
    (["--forward", "1,0,0", "--look-at", "0,0,3"], 2, "--forward and --look-at both set the view direction: give one"),
    (["--tf", tf_bad, "--colormap", "magma"], 2, "--tf and --colormap both set the transfer function: give one"),
    (["--transparent", "--annotate"], 2, "--annotate draws its axes and colour bar on the background"),
]
for args, want_rc, part in bad:
    rc, o, err = run("render", film, "-o", out, *base, *args)
    what = "rsv render " + " ".join(args)
    check(rc == want_rc, f"{what}: exit {rc}, expected {want_rc}: {err.strip()}")
    check(part in err, f"{what}: message lacks {part!r}: {err.strip()!r}")
    if "--trace-ray" not in args:
        check(open(out, "rb").read() == before, f"{what}: the existing output changed")
rc, o, err = run("render", film, *base)
check(rc == 2 and "-o OUT.png" in err, "render without -o")
rc, o, err = run("render", "-o", out, *base)
check(rc == 2 and "DEFAULT_FOLDER" in err, f"render without input: {err}")
rc, o, err = run("render", film, "-o", os.path.join(d, "no", "such", "x.png"), *base)
check(rc == 1 and "no/such" in err, f"render into a missing directory: {rc} {err}")

# config.txt with DEFAULT_FOLDER (a directory of data files), flags overriding the file
folder = os.path.join(d, "scan")
os.mkdir(folder)
shutil.copy(film, os.path.join(folder, "a.h5"))
cfg = os.path.join(d, "config.txt")
open(cfg, "w").write(f"DEFAULT_FOLDER={folder}\nINTERPOLATION_RADIUS=0.0072\nRESOLUTION=40\n"
                     "INTERPOLATION_MODE=2\nFILTERING_THRESHOLD=5\nSTEP_SIZE=0.004\n")
cfg_png = os.path.join(d, "cfg.png")
rc, o, err = run("render", "--config", cfg, "-o", cfg_png, "--quiet")
check(rc == 0 and png_size(cfg_png)[:2] == (40, 40), f"config + DEFAULT_FOLDER: {rc} {err}")
rc, o, err = run("render", "--config", cfg, "-o", cfg_png, "--size", "30x20", "--quiet")
check(rc == 0 and png_size(cfg_png)[:2] == (30, 20), "flags override the config")
# what getopt reads as --config is the file read: an abbreviation, --config=FILE, a flag
# after it still winning; a missing FILE is a usage error, and the other flags keep theirs
rc, o, err = run("render", "--conf", cfg, "-o", cfg_png, "--quiet")
check(rc == 0 and png_size(cfg_png)[:2] == (40, 40), f"--conf (abbreviation) reads the config: {rc} {err}")
rc, o, err = run("render", f"--config={cfg}", "--size", "24x16", "-o", cfg_png, "--quiet")
check(rc == 0 and png_size(cfg_png)[:2] == (24, 16), f"--config=FILE, then a flag: {rc} {err}")
rc, o, err = run("render", film, "-o", cfg_png, "--quiet", "--config")
check(rc == 2 and "'--config'" in err, f"--config without FILE: {rc} {err!r}")
rc, o, err = run("render", film, "--threads", "-o", cfg_png, "--quiet")
check(rc == 2 and "--threads" in err, f"--threads without N: {rc} {err!r}")

# a config's forward and a --look-at flag: the flag wins (no clash: only two flags clash)
cam_cfg = os.path.join(d, "cam_config.txt")
open(cam_cfg, "w").write("FORWARD_INITIAL=1 0 0\n")
rc, o, err = run("render", film, "--config", cam_cfg, "--look-at", "0,0,3", "-o", cfg_png, *base)
check(rc == 0, f"FORWARD_INITIAL in the config and --look-at: {rc} {err}")

# --config is read by every command that estimates the field (slice and probe too)
slice_cfg = os.path.join(d, "slice_config.txt")
open(slice_cfg, "w").write("INTERPOLATION_RADIUS=0.0072\nFILTERING_THRESHOLD=5\n")
rc, o, err = run("slice", film, "--config", slice_cfg, "--size", "20x20", "-o", os.path.join(d, "s.png"))
check(rc == 0 and "no --radius given" not in err, f"slice --config: {rc} {err}")

# rsv serve: the viewer's image size comes from --size or RESOLUTION, else 1024
import json
import urllib.request


def serve_view(*args):
    p = subprocess.Popen([RSV, "serve", film, "--radius", "0.0072", "--port", "0", *args],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    try:
        line = p.stdout.readline()
        url = line.split("open ", 1)[1].strip()
        return json.load(urllib.request.urlopen(url + "api/info", timeout=30))["view"]
    finally:
        p.terminate()
        p.wait(timeout=30)


# a kill reaches whichever thread the kernel picks (the server's, OpenMP's): the server must
# stop whichever it is (it waited in pause() for a signal on its main thread, and hung)
import ctypes
import platform
if platform.machine() == "x86_64" and platform.system() == "Linux":
    p = subprocess.Popen([RSV, "serve", film, "--radius", "0.0072", "--port", "0"],
                         stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
    p.stdout.readline()
    threads = [int(t) for t in os.listdir(f"/proc/{p.pid}/task") if int(t) != p.pid]
    if threads:
        ctypes.CDLL(None, use_errno=True).syscall(234, p.pid, threads[-1], 15)  # tgkill SIGTERM
    try:
        p.wait(timeout=10)
        stopped = True
    except subprocess.TimeoutExpired:
        p.kill()
        p.wait()
        stopped = False
    check(threads and stopped, f"serve stops on a SIGTERM delivered to another thread ({len(threads)} threads)")


def serve_width(*args):
    v = serve_view(*args)
    return v["width"], v["height"]


serve_cfg = os.path.join(d, "serve_config.txt")
open(serve_cfg, "w").write("RESOLUTION=256\n")
check(serve_width() == (1024, 1024), "serve: default 1024x1024")
check(serve_width("--size", "300x200") == (300, 200), "serve: --size")
check(serve_width("--config", serve_cfg) == (256, 256), "serve: RESOLUTION from --config")
# serve's camera flags as render's: --eye with --look-at (both were ignored), --eye alone
# (it looks at the centre)
v = serve_view("--eye", "0.5,-0.4,3.5", "--look-at", "0,0,3.1")
def unit(w):
    n = sum(c * c for c in w) ** 0.5
    return [c / n for c in w]


check(all(abs(a - b) < 1e-9 for a, b in zip(v["eye"], [0.5, -0.4, 3.5])) and
      all(abs(a - b) < 1e-9 for a, b in zip(unit(v["forward"]), unit([-0.5, 0.4, -0.4]))),
      f"serve --eye --look-at: eye {v['eye']}, forward {v['forward']}")
v2 = serve_view("--eye", "0.5,-0.4,3.5")
check(v2["eye"] == v["eye"] and v2["forward"] != v["forward"], f"serve --eye alone: {v2}")

# annotate, trace, transparent
ann = os.path.join(d, "ann.png")
rc, o, err = run("render", film, "-o", ann, *base, "--annotate", "--trace-ray", "24,16")
w, h, _ = png_size(ann)
check(rc == 0 and w > 48 and h > 32, f"--annotate: {rc} {w}x{h} {err}")
ray = ann + ".ray-24-16.csv"
check(os.path.exists(ray) and open(ray).readline().startswith("t,x,y,z,value,s,r,g,b,a"), "ray dump")
tr = os.path.join(d, "tr.png")
run("render", film, "-o", tr, *base, "--transparent", "--background", "0,0,1", check_rc=0)
check(png_size(tr)[2] == 6, "--transparent writes RGBA")
odd = os.path.join(d, "odd.png")
run("render", film, "-o", odd, "--radius", "0.0072", "--size", "33x17", "--mode", "sum", "--quiet", check_rc=0)
check(png_size(odd)[:2] == (33, 17), "odd sizes")

# --device: auto renders on the GPU when there is one, else on the CPU and says why; cuda
# without a GPU is an error that leaves the output alone; cpu and auto agree
rc, ver, err = run("--version")
has_gpu = rc == 0 and "GPU: none" not in ver
check(rc == 0 and "GPU: " in ver, f"--version names the GPU or why there is none: {ver!r}")
# the CPU's candidate loop: AVX-512F where the CPU has it, SSE2 when told not to; same image
check(re.search(r"^CPU: \d+ cores, (AVX-512F|SSE2|portable) candidate loop$", ver, re.M) is not None,
      f"--version names the CPU's candidate loop: {ver!r}")
os.environ["RSV_NO_AVX512"] = "1"
rc, ver_sse, err = run("--version")
check(re.search(r"(SSE2|portable) candidate loop", ver_sse) is not None, f"RSV_NO_AVX512 picks the SSE2 loop: {ver_sse!r}")
sse_png = os.path.join(d, "sse2.png")
run("render", film, "-o", sse_png, *base, "--size", "200x150", "--device", "cpu", check_rc=0)
del os.environ["RSV_NO_AVX512"]
simd_png = os.path.join(d, "simd.png")
run("render", film, "-o", simd_png, *base, "--size", "200x150", "--device", "cpu", check_rc=0)
check(open(sse_png, "rb").read() == open(simd_png, "rb").read(),
      "the SSE2 and AVX-512F candidate loops render the same PNG")
base_loud = [a for a in base if a != "--quiet"]
cpu_png, auto_png, cuda_png = (os.path.join(d, f"{n}.png") for n in ("cpu", "auto", "cuda"))
rc, o, err = run("render", film, "-o", cpu_png, *base_loud, "--device", "cpu")
check(rc == 0 and "device: CPU\n" in o, f"--device cpu: {rc} {o!r} {err!r}")
rc, o, err = run("render", film, "-o", auto_png, *base_loud, "--device", "auto")
if has_gpu:  # the images themselves are compared by test_render_reference and bench/gpu-check.sh
    check(rc == 0 and "device: GPU " in o, f"--device auto with a GPU: {rc} {o!r} {err!r}")
    rc, o, err = run("render", film, "-o", cuda_png, *base_loud, "--device", "cuda")
    check(rc == 0 and "device: GPU " in o and "gpu: " in o, f"--device cuda with a GPU: {rc} {o!r} {err!r}")
else:
    why = "no CUDA backend" if "no CUDA backend" in ver else "no CUDA device"  # sanitizer builds have none
    check(rc == 0 and "device: CPU (auto: " in o and why in o and "rendering on the CPU" in o,
          f"--device auto without a GPU: {rc} {o!r} {err!r}")
    check(open(auto_png, "rb").read() == open(cpu_png, "rb").read(), "auto (CPU) and cpu differ")
    shutil.copy(cpu_png, cuda_png)
    keep = open(cuda_png, "rb").read()
    rc, o, err = run("render", film, "-o", cuda_png, *base_loud, "--device", "cuda")
    check(rc == 1 and "cannot render on the GPU: " in err and why in err, f"--device cuda: {rc} {err!r}")
    check(open(cuda_png, "rb").read() == keep, "a failed --device cuda touched the output")

# --median: the filter says how many samples it dropped (the preset's hot pixels, at least)
rc, o, err = run("render", film, "-o", os.path.join(d, "med.png"), "--radius", "0.0072", "--size", "48x32",
                 "--quiet", "--median")
m = re.search(r"the median filter dropped (\d+) of (\d+) samples", err)
check(rc == 0 and m and 0 < int(m.group(1)) < int(m.group(2)), f"--median: {rc} {err!r}")

# --repeat N: N renders after the first, their median and fastest
rc, o, err = run("render", film, "-o", os.path.join(d, "rep.png"), *base_loud, "--repeat", "3")
check(rc == 0 and "repeat: 3 renders after a warm-up: median " in o and " ms, fastest " in o,
      f"--repeat 3: {rc} {o!r} {err!r}")

# movies
batch = os.path.join(d, "batch.txt")
open(batch, "w").write("1 -1 3.6 -1 1 -0.5\n3\n1 -1 3.6 -1 1 -0.5\n2\n-1 -1 3.6 1 1 -0.5\n")
mp4 = os.path.join(d, "path.mp4")
frames = os.path.join(d, "frames")
rc, o, err = run("movie", film, "--path", batch, "-o", mp4, *base, "--frames-dir", frames)
check(rc == 0, f"movie --path: {rc} {err}")
check(sorted(os.listdir(frames)) == [f"frame-{i:05d}.png" for i in range(6)], f"frames: {os.listdir(frames)}")
if shutil.which("ffprobe"):
    p = subprocess.run(["ffprobe", "-v", "error", "-count_frames", "-show_entries", "stream=nb_read_frames,codec_name",
                        "-of", "csv=p=0", mp4], capture_output=True, text=True)
    check(p.stdout.strip() == "h264,6", f"ffprobe: {p.stdout!r} {p.stderr!r}")
orbit = os.path.join(d, "orbit.mp4")
rc, o, err = run("movie", film, "--orbit", "8", "-o", orbit, *base)
check(rc == 0 and os.path.getsize(orbit) > 1000, f"movie --orbit: {rc} {err}")
rc, o, err = run("movie", film, "-o", orbit, *base)
check(rc == 2 and "--path" in err, "movie needs a path or an orbit")
# camera flags a movie does not use are refused, before anything is loaded or written
rc, o, err = run("movie", film, "--path", batch, "--look-at", "0,0,3", "-o", orbit, *base)
check(rc == 2 and "--path gives every frame's camera" in err, f"movie --path --look-at: {rc} {err}")
rc, o, err = run("movie", film, "--orbit", "4", "--forward", "1,0,0", "-o", orbit, *base)
check(rc == 2 and "an --orbit looks at its centre: --forward does not apply" in err, f"movie --orbit --forward: {rc} {err}")
rc, o, err = run("movie", film, "--orbit", "4", "--look-at", "0,0,3", "--orbit-centre", "0,0,3", "-o", orbit, *base)
check(rc == 2 and "both set the orbit's centre" in err, f"movie --look-at --orbit-centre: {rc} {err}")
rc, o, err = run("movie", film, "--path", batch, "--orbit-axis", "1,0,0", "-o", orbit, *base)
check(rc == 2 and "go with --orbit N" in err, f"movie --path --orbit-axis: {rc} {err}")
rc, o, err = run("movie", film, "--orbit", "4", "--orbit-axis", "0,0,0", "-o", orbit, *base)
check(rc == 2 and "the axis is zero" in err, f"movie --orbit-axis 0,0,0: {rc} {err}")
# an orbit about a chosen centre and axis: every frame looks at the centre from the same
# distance, and turning about x keeps the eye's x (the views in OUT.mp4.views.jsonl say)
import json
import numpy as np
for extra, centre, axis in ((["--look-at", "0.01,0,3.05"], [0.01, 0, 3.05], [0, 0, 1]),
                            (["--orbit-centre", "0,0.01,3", "--orbit-axis", "1,0,0"], [0, 0.01, 3], [1, 0, 0])):
    orb = os.path.join(d, "orb.mp4")
    rc, o, err = run("movie", film, "--orbit", "6", "-o", orb, *base, *extra)
    views = [json.loads(x) for x in open(orb + ".views.jsonl")] if rc == 0 or os.path.exists(orb + ".views.jsonl") else []
    c = np.array(centre)
    ok = len(views) == 6
    dist = [np.linalg.norm(np.array(v["eye"]) - c) for v in views]
    for v in views:
        e, f = np.array(v["eye"]), np.array(v["forward"])
        ok &= np.linalg.norm(np.cross(f / np.linalg.norm(f), c - e)) < 1e-6 * np.linalg.norm(c - e)  # looks at c
        ok &= abs(np.dot(e - c, axis) - np.dot(np.array(views[0]["eye"]) - c, axis)) < 1e-9  # turns about axis
    ok &= bool(dist) and max(dist) - min(dist) < 1e-9 * max(dist)
    check(ok, f"movie --orbit {extra}: frames about the centre and axis ({rc} {err[-200:]})")
# odd sides: the MP4 is padded by a pixel (H.264's 4:2:0), and the command says so
odd_mp4 = os.path.join(d, "odd.mp4")
rc, o, err = run("movie", film, "--orbit", "2", "-o", odd_mp4, "--radius", "0.0072", "--threshold", "5",
                 "--size", "33x17")
check(rc == 0 and "2 frames of 33x17" in o and "padded to even sides" in o, f"odd movie: {rc} {o!r} {err!r}")
if shutil.which("ffprobe"):
    p = subprocess.run(["ffprobe", "-v", "error", "-show_entries", "stream=width,height", "-of", "csv=p=0",
                        odd_mp4], capture_output=True, text=True)
    check(p.stdout.strip() == "34,18", f"odd movie's MP4: {p.stdout!r}")
rc, o, err = run("movie", film, "--orbit", "2", "-o", odd_mp4, *base_loud)
check(rc == 0 and "padded" not in o, f"even movie says it padded: {o!r}")
# annotated movies: every frame is the figure render --annotate draws for its view (the kept
# PNG frames carry the view and what the figure draws); the MP4's frames are those figures
ann_mp4, ann_frames = os.path.join(d, "ann.mp4"), os.path.join(d, "ann-frames")
rc, o, err = run("movie", film, "--orbit", "3", "-o", ann_mp4, *base_loud, "--annotate", "--frames-dir", ann_frames)
from rsvtest import read_png
fig0 = os.path.join(ann_frames, "frame-00000.png")
check(rc == 0 and os.path.exists(fig0), f"movie --annotate: {rc} {err[-300:]}")
if rc == 0 and os.path.exists(fig0):
    pix, text = read_png(fig0)
    v0 = json.loads(text["rsv:view"])
    fw, fh = v0["figure"]
    check(pix.shape[:2] == (fh, fw) and fw > 48 + 100 and "annotation" in v0 and v0["annotation"]["names"],
          f"movie --annotate: frame 0 is a {pix.shape} figure with its annotation: {v0.get('figure')}")
    check(f"3 frames of {fw}x{fh} (annotated)" in o, f"movie --annotate says the frames' size: {o!r}")
    plain0 = os.path.join(d, "plain0.png")
    rc2, _, err2 = run("render", film, "-o", plain0, "--view", fig0, "--annotate", "--quiet")
    check(rc2 == 0 and open(plain0, "rb").read() == open(fig0, "rb").read(),
          f"movie --annotate: frame 0 is render --annotate of its view, to the byte: {rc2} {err2[-200:]}")
    if shutil.which("ffmpeg"):
        p = subprocess.run(["ffmpeg", "-v", "error", "-i", ann_mp4, "-frames:v", "1", "-f", "rawvideo",
                            "-pix_fmt", "rgb24", "-"], capture_output=True)
        frame = np.frombuffer(p.stdout, np.uint8)
        ok = frame.size == fw * fh * 3
        if ok:
            diff = np.abs(frame.reshape(fh, fw, 3).astype(int) - pix[:, :, :3]).mean()
            ok = diff < 6
        check(ok, f"movie --annotate: the MP4's first frame is the figure (H.264 aside): {frame.size} bytes, "
                  f"mean difference {diff if frame.size == fw * fh * 3 else '-'}")
rc, o, err = run("movie", film, "--orbit", "2", "-o", ann_mp4, *base, "--annotate", "--transparent")
check(rc == 2 and "--annotate" in err and "transparent" in err, f"movie --annotate --transparent: {rc} {err}")
bad_batch = os.path.join(d, "bad_batch.txt")
open(bad_batch, "w").write("1 2 3 0 0 0\n")
rc, o, err = run("movie", film, "--path", bad_batch, "-o", orbit, *base)
check(rc == 2 and "line 1: the forward vector is zero" in err, f"bad batch: {err}")
# without ffmpeg on the PATH: a clear message, the frames kept, exit 1, no MP4
env = dict(os.environ, PATH="/nonexistent")
noff = os.path.join(d, "noff.mp4")
p = subprocess.run([RSV, "movie", film, "--orbit", "3", "-o", noff, *map(str, base)], capture_output=True,
                   text=True, env=env)
check(p.returncode == 1 and "ffmpeg not found" in p.stderr, f"no ffmpeg: {p.returncode} {p.stderr}")
check(not os.path.exists(noff), "an MP4 appeared without ffmpeg")
check(sorted(os.listdir(noff + ".frames")) == [f"frame-{i:05d}.png" for i in range(3)], "frames kept")
check(not any(".rsv-tmp-" in n for n in os.listdir(d)), "temporary files left behind")
# --size N is N x N (as RESOLUTION=N in a config)
square = os.path.join(d, "square.png")
rc, _, err = run("render", film, "-o", square, "--radius", "0.0072", "--threshold", "5", "--size", "40", "--quiet")
check(rc == 0 and png_size(square)[:2] == (40, 40), f"--size 40 renders 40x40: {rc} {err[-200:]}")

# an output that cannot be written is an error before anything is read (the input named here
# does not exist either: the message must be about the output)
missing_input = os.path.join(d, "no-such-input.h5")
for cmd, args in (("render", ["-o", "/no/such/dir/out.png"]), ("render", ["-o", d + "/"]),
                  ("render", ["-o", out, "--trace-ray", "1,1", "--trace-file", "/no/such/dir/t.csv"]),
                  ("slice", ["-o", "/no/such/dir/s.png"]), ("slice", ["-o", out, "--csv", "/no/such/dir/s.csv"]),
                  ("slice", ["-o", os.path.join(out, "s.png")]),  # its "directory" is a file
                  ("movie", ["--orbit", "2", "-o", "/no/such/dir/m.mp4"]),
                  ("movie", ["--orbit", "2", "-o", os.path.join(d, "m.mp4"), "--frames-dir", "/no/such/dir/frames"])):
    rc, _, err = run(cmd, missing_input, *args)
    check(rc == 1 and "nothing was read" in err and "no-such-input" not in err and err.count("\n") == 1,
          f"rsv {cmd} {' '.join(args)}: the output's error before any reading: {rc} {err!r}")
rc, _, err = run("simulate", "--preset", "film-small", "-o", "/no/such/dir/sim.h5")
check(rc == 1 and "/no/such/dir" in err and "does not exist" in err, f"simulate to a missing directory: {rc} {err!r}")

# a radius far below the samples' spacing: the error names the radius (not the STEP_SIZE the
# user never set) and suggests one; a slice that would be all grey is not written
rc, _, err = run("render", film, "-o", os.path.join(d, "tiny.png"), "--radius", "1e-7", "--quiet")
check(rc == 2 and "the radius 1e-07 is too small" in err and "STEP_SIZE" not in err and "a radius of at least" in err,
      f"render --radius 1e-7: {rc} {err!r}")
rc, _, err = run("render", film, "-o", os.path.join(d, "tiny.png"), "--radius", "0.01", "--step", "1e-9", "--quiet")
check(rc == 2 and "STEP_SIZE 1e-09 is too small" in err, f"render --step 1e-9 names the step: {rc} {err!r}")
tiny = os.path.join(d, "tiny-slice.png")
for extra in ([], ["--threshold", "5"]):  # with the analysis, and with nothing left to choose
    rc, _, err = run("slice", film, "-o", tiny, "--radius", "1e-7", *extra)
    check(rc == 1 and "no sample lies within r = 1e-07" in err and "spacing is" in err and "try --radius" in err
          and not os.path.exists(tiny), f"slice --radius 1e-7 {extra}: {rc} {err!r}")
rc, _, err = run("render", film, "-o", os.path.join(d, "small-r.png"), "--radius", "0.0005", "--size", "16", "--quiet")
check(rc == 0 and "warning: the radius 0.0005 is below half the samples' spacing" in err and "--radius" in err,
      f"a radius below the spacing warns: {rc} {err!r}")

# slices keep square pixels unless both sides are given
import json
sq = os.path.join(d, "slice-square.png")
info = json.loads(run("info", film, "--json", "--no-spacing", "--threshold", "5")[1])
ex, ey = (info["bounds"]["hi"][a] - info["bounds"]["lo"][a] for a in (0, 1))
rc, o, err = run("slice", film, "-o", sq, "--radius", "0.0072", "--threshold", "5")
m = re.search(r"\((\d+)x(\d+) points", o)
w, h = (int(m.group(1)), int(m.group(2))) if m else (1, 1)
check(rc == 0 and max(w, h) == 512 and abs(w / h - ex / ey) < 2 / min(w, h),
      f"default slice {w}x{h} for u:v = {ex:.4g}:{ey:.4g} ({err[-200:]})")
rc, o, err = run("slice", film, "-o", sq, "--radius", "0.0072", "--threshold", "5", "--size", "64x64")
check(rc == 0 and "(64x64 points" in o, f"--size 64x64 keeps both sides: {o} {err[-200:]}")
rc, o, err = run("slice", film, "-o", sq, "--radius", "0.0072", "--threshold", "5", "--size", "100")
check(rc == 0 and re.search(r"\((100x\d+|\d+x100) points", o), f"--size 100: the longer side 100: {o}")

# --timings: one line whose parts lie within the whole, for the samples the field kept; the
# image is the one rendered without it (timing changes nothing)
timed = os.path.join(d, "timed.png")
rc, o, err = run("render", film, "-o", timed, *base, "--timings")
m = re.search(r"^timings: load ([0-9.]+) s, analysis ([0-9.]+) s, index ([0-9.]+) s, other ([0-9.]+) s, "
              r"renderer set-up ([0-9.]+) s, rays ([0-9.]+) s, PNG ([0-9.]+) s; whole ([0-9.]+) s "
              r"\((\d+) samples\)$", o, re.M)
check(rc == 0 and m is not None, f"--timings line: {o!r} {err[-200:]}")
if m:
    parts, whole, samples = [float(v) for v in m.groups()[:7]], float(m.group(8)), int(m.group(9))
    check(sum(parts) <= whole + 0.01 and whole > 0, f"--timings: parts {parts} sum past the whole {whole}")
    check(samples == info["samples"]["kept"], f"--timings: {samples} samples, the load kept {info['samples']['kept']}")
    check(open(timed, "rb").read() == before, "--timings changed the image")

finish("test_render_cli")
