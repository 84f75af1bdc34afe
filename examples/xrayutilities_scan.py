#!/usr/bin/env python3
"""An area-detector rocking scan, from angles to a picture, with and without a grid.

Where users start: a rocking (omega) scan on an area detector, converted to reciprocal space
with xrayutilities' QConversion.area. Here the scan is synthetic (no download): a Bragg peak
with a crystal truncation rod through it over a Poisson background, on a 195 x 487-pixel
detector (Pilatus 100K) in 61 frames: 5.8 M samples.

Then, the two routes side by side:
  * RSV renders the 5.8 M samples themselves (rsv.render: no grid; the threshold, radius,
    transfer function and camera chosen from the data) and cuts a slice through the peak;
  * xrayutilities grids them (FuzzyGridder3D) and matplotlib shows the same slice of the grid.

    PYTHONPATH=build/python python3 examples/xrayutilities_scan.py --out /tmp/scan

writes OUT/rsv-render.png (the 3-D view), OUT/compare.png (the slice, RSV's estimate against
the grid) and prints what each step took. docs/python.md walks through it.
"""
import argparse
import os
import time

import numpy as np
import xrayutilities as xu

import rsv

WAVELENGTH = 1.0  # angstrom
PIXEL = 172e-6    # m (Pilatus)
DISTANCE = 1.0    # m, sample to detector


def scan(frames, rows, cols, seed):
    """Q of every pixel of every frame (xrayutilities) and a synthetic intensity there."""
    # omega turns the sample about -y; the detector arm (2theta) about -y; the beam along +x
    qconv = xu.experiment.QConversion(["y-"], ["y-"], [1, 0, 0])
    qconv.init_area("z-", "y+", cch1=rows / 2, cch2=cols / 2, Nch1=rows, Nch2=cols,
                    distance=DISTANCE, pwidth1=PIXEL, pwidth2=PIXEL)
    tth = 36.0
    omega = np.linspace(tth / 2 - 0.75, tth / 2 + 0.75, frames)
    qx, qy, qz = qconv.area(omega, tth, wl=WAVELENGTH)  # each (frames, rows, cols)
    # the peak where the middle frame's centre pixel is: a Gaussian, and a rod along Qz
    q0 = np.array([qx[frames // 2, rows // 2, cols // 2], qy[frames // 2, rows // 2, cols // 2],
                   qz[frames // 2, rows // 2, cols // 2]])
    d2 = (qx - q0[0]) ** 2 + (qy - q0[1]) ** 2 + (qz - q0[2]) ** 2
    rod = np.exp(-((qx - q0[0]) ** 2 + (qy - q0[1]) ** 2) / (2 * 0.002 ** 2)) / (
        1 + ((qz - q0[2]) / 0.004) ** 2)
    expected = 2 + 2e5 * np.exp(-d2 / (2 * 0.004 ** 2)) + 3e3 * rod
    counts = np.random.default_rng(seed).poisson(expected).astype(np.float32)
    return qx, qy, qz, counts, q0


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="xrayutilities-scan", help="output folder")
    ap.add_argument("--frames", type=int, default=61)
    ap.add_argument("--size", type=int, default=512, help="image side")
    ap.add_argument("--grid", type=int, default=100, help="grid points a side (xrayutilities)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)

    t = time.perf_counter()
    qx, qy, qz, counts, q0 = scan(a.frames, 195, 487, seed=1)
    t_q = time.perf_counter() - t
    print(f"xrayutilities QConversion.area: {counts.size} samples in {t_q:.2f} s")

    # --- RSV: the samples themselves, no grid (three lines) ---------------------------------
    t = time.perf_counter()
    samples = rsv.Samples(qx, qy, qz, counts)  # 3-D arrays: raveled
    img = rsv.render(samples, size=(a.size, a.size))
    img.save(os.path.join(a.out, "rsv-render.png"))
    t_render = time.perf_counter() - t
    print(f"rsv.render {a.size}x{a.size}: {t_render:.2f} s (chose {img.view['threshold']:.3g} "
          f"counts as threshold, radius {img.view['radius']:.3g} 1/A)")

    # --- the slice through the peak at Qy = q0y: RSV's field against xrayutilities' grid ------
    half = 0.025
    lo = q0 - half
    t = time.perf_counter()
    n = a.grid
    gridder = xu.FuzzyGridder3D(n, n, n)
    gridder.dataRange(lo[0], lo[0] + 2 * half, lo[1], lo[1] + 2 * half, lo[2], lo[2] + 2 * half)
    gridder(qx, qy, qz, counts)
    t_grid = time.perf_counter() - t
    j = int(np.argmin(np.abs(gridder.yaxis - q0[1])))
    gridded = gridder.data[:, j, :].T  # [qz, qx]
    print(f"xrayutilities FuzzyGridder3D {n}^3: {t_grid:.2f} s")

    t = time.perf_counter()
    field = rsv.Field(samples, threshold=0)  # every sample, as the grid has; radius chosen
    cut = field.slice(origin=(lo[0], gridder.yaxis[j], lo[2]), u=(2 * half, 0, 0),
                      v=(0, 0, 2 * half), size=(n, n))  # [qz, qx], NaN where no sample is near
    t_slice = time.perf_counter() - t
    print(f"rsv Field + slice {n}x{n}: {t_slice:.2f} s")

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    fig, ax = plt.subplots(1, 3, figsize=(15, 4.6), constrained_layout=True)
    ax[0].imshow(np.asarray(img))
    ax[0].set_title(f"rsv.render of {counts.size / 1e6:.1f} M samples ({t_render:.1f} s)")
    ax[0].axis("off")
    ext = (lo[0], lo[0] + 2 * half, lo[2], lo[2] + 2 * half)
    vmax = np.nanmax(cut)
    norm = LogNorm(vmin=1, vmax=vmax)
    for k, (data, title) in enumerate(((cut, f"rsv.Field.slice (r = {field.describe()['radius']:.2g} 1/A)"),
                                       (gridded, f"FuzzyGridder3D {n}^3 ({t_grid:.1f} s)"))):
        im = ax[k + 1].imshow(np.where(data > 0, data, np.nan), origin="lower", extent=ext,
                              norm=norm, cmap="viridis", aspect="equal")
        ax[k + 1].set_title(f"{title}\nQy = {gridder.yaxis[j]:.4f} 1/A")
        ax[k + 1].set_xlabel("Qx (1/A)")
        ax[k + 1].set_ylabel("Qz (1/A)")
    fig.colorbar(im, ax=ax[1:], label="counts", shrink=0.9)
    out = os.path.join(a.out, "compare.png")
    fig.savefig(out, dpi=90)
    print(f"wrote {os.path.join(a.out, 'rsv-render.png')} and {out}")

    # the two agree where both have data: the peak's maximum within a few per cent
    both = np.isfinite(cut) & (gridded > 0)
    if not both.any() or np.nanmax(cut) <= 10 * np.nanmedian(cut):
        raise SystemExit("the slice shows no peak: something is wrong")
    ratio = np.nanmax(cut) / gridded.max()
    print(f"peak in the slice: RSV {np.nanmax(cut):.4g} counts, grid {gridded.max():.4g} "
          f"(ratio {ratio:.2f})")


if __name__ == "__main__":
    main()
