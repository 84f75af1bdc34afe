#!/usr/bin/env python3
"""rsv grid against VTK's vtkPointInterpolator + vtkShepardKernel (power 1, the same radius):
the same field on the same voxel centres, the values compared and the times side by side, in
one run (issue #26).

    PYTHONPATH=build/python python3 bench/grid_vs_vtk.py [--data film.h5] [--shape 256]
                                                          [--runs 3] [--threads 0]

The samples: every one of the file (threshold 0); r = 2x the in-layer spacing (rsv info's);
IDW power 1 within r, NaN where no sample lies within r (VTK: NULL_VALUE). RSV is timed as the
CLI runs it (load, index, grid, .npy written), and as rsv.Field.grid in memory; VTK from the
same arrays already in memory (its build of the locator included)."""
import argparse
import json
import os
import statistics
import subprocess
import tempfile
import time

import numpy as np
import vtk
from vtk.util.numpy_support import numpy_to_vtk, vtk_to_numpy

import rsv

HERE = os.path.dirname(os.path.abspath(__file__))


def vtk_grid(q, values, lo, hi, shape, r, threads):
    pts = vtk.vtkPoints()
    pts.SetData(numpy_to_vtk(q, deep=1))
    src = vtk.vtkPolyData()
    src.SetPoints(pts)
    arr = numpy_to_vtk(values, deep=1)
    arr.SetName("intensity")
    src.GetPointData().AddArray(arr)
    img = vtk.vtkImageData()
    img.SetDimensions(*shape)
    spacing = [(hi[a] - lo[a]) / shape[a] for a in range(3)]
    img.SetSpacing(*spacing)
    img.SetOrigin(*[lo[a] + 0.5 * spacing[a] for a in range(3)])
    kernel = vtk.vtkShepardKernel()
    kernel.SetPowerParameter(1)
    kernel.SetKernelFootprintToRadius()
    kernel.SetRadius(r)
    interp = vtk.vtkPointInterpolator()
    interp.SetInputData(img)
    interp.SetSourceData(src)
    interp.SetKernel(kernel)
    interp.SetNullPointsStrategyToNullValue()
    interp.SetNullValue(np.nan)
    if threads:
        vtk.vtkSMPTools.Initialize(threads)
    t = time.perf_counter()
    interp.Update()
    seconds = time.perf_counter() - t
    out = vtk_to_numpy(interp.GetOutput().GetPointData().GetArray("intensity"))
    return out.reshape(shape[::-1]).transpose(2, 1, 0), seconds


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--data", default="/tmp/rsv-bench/film.h5")
    ap.add_argument("--rsv", default=os.path.join(HERE, "..", "build", "rsv"))
    ap.add_argument("--shape", type=int, default=256)
    ap.add_argument("--runs", type=int, default=3)
    ap.add_argument("--threads", type=int, default=0)
    a = ap.parse_args()
    info = json.loads(subprocess.run([a.rsv, "info", "--json", a.data], capture_output=True,
                                     text=True, check=True).stdout)
    r = 2 * info["spacing"]["in_layer"]
    s = rsv.load(a.data)
    lo, hi = s.bounds
    shape = (a.shape,) * 3
    qx, qy, qz, inten = s.arrays()
    q = np.stack([qx, qy, qz], 1)
    print(f"{a.data}: {len(s)} samples, r = 2 x {info['spacing']['in_layer']:.4g} = {r:.4g}, "
          f"grid {a.shape}^3 over the samples' bounds", flush=True)
    out = tempfile.mkdtemp()
    cli, mem, vt = [], [], []
    for k in range(a.runs):
        t = time.perf_counter()
        subprocess.run([a.rsv, "grid", a.data, "--threshold", "0", "--radius", repr(r),
                        "--shape", str(a.shape), "-o", os.path.join(out, "g.npy"), "--quiet"],
                       check=True)
        cli.append(time.perf_counter() - t)
        f = rsv.Field(s, threshold=0, radius=r)
        t = time.perf_counter()
        ours, _ = f.grid(shape=shape)
        mem.append(time.perf_counter() - t)
        theirs, seconds = vtk_grid(q, inten, lo, hi, shape, r, a.threads)
        vt.append(seconds)
        print(f"run {k + 1}: rsv grid (CLI, whole) {cli[-1]:.2f} s, rsv.Field.grid "
              f"{mem[-1]:.2f} s, VTK {vt[-1]:.2f} s", flush=True)
    both = np.isfinite(ours) & np.isfinite(theirs)
    rel = np.abs(ours[both] - theirs[both]) / np.maximum(np.abs(theirs[both]), 1e-30)
    empty_agree = np.mean(np.isnan(ours) == np.isnan(theirs))
    m = statistics.median
    print(f"\nvalues: {both.sum()} voxels with a value in both; largest relative difference "
          f"{rel.max():.3g} (median {np.median(rel):.3g}); empty voxels agree at "
          f"{100 * empty_agree:.4f} %; the CLI's file equals rsv.Field.grid: "
          f"{np.array_equal(np.load(os.path.join(out, 'g.npy')), ours, equal_nan=True)}")
    print(f"medians of {a.runs}: rsv grid (CLI, whole) {m(cli):.2f} s, rsv.Field.grid "
          f"{m(mem):.2f} s, VTK vtkPointInterpolator {m(vt):.2f} s: VTK / rsv.Field.grid "
          f"{m(vt) / m(mem):.1f}x, VTK / CLI whole {m(vt) / m(cli):.1f}x")


if __name__ == "__main__":
    main()
