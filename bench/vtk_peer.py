#!/usr/bin/python3
"""The peer row of the benchmark (issue #6): what binning costs before any image is drawn.

Usage: vtk_peer.py FILM.h5 RADIUS [THRESHOLD] [GRID]

Interpolates the same samples with VTK's vtkPointInterpolator + vtkShepardKernel (IDW of
power 1 within RADIUS: conventions §3's interpolator) onto a GRID³ image (256³) over the samples'
bounds, and prints the time to build the grid alone and the grid's memory. Bench only
(Debian python3-vtk9 + python3-h5py); never a test dependency.
"""
import sys
import time

import h5py
import numpy as np
import vtk
from vtk.util import numpy_support

path, radius = sys.argv[1], float(sys.argv[2])
threshold = float(sys.argv[3]) if len(sys.argv) > 3 else 10.0
n = int(sys.argv[4]) if len(sys.argv) > 4 else 256

t0 = time.perf_counter()
with h5py.File(path, "r") as f:
    g = f["entry/data"]
    q = np.stack([g["qx"][...], g["qy"][...], g["qz"][...]], axis=1)
    intensity = g["intensity"][...].astype(np.float32)
keep = np.isfinite(intensity) & (intensity >= threshold) & np.isfinite(q).all(axis=1)
q, intensity = q[keep], intensity[keep]
t_load = time.perf_counter() - t0

points = vtk.vtkPoints()
points.SetData(numpy_support.numpy_to_vtk(np.ascontiguousarray(q), deep=True))
cloud = vtk.vtkPolyData()
cloud.SetPoints(points)
scalars = numpy_support.numpy_to_vtk(intensity, deep=True)
scalars.SetName("intensity")
cloud.GetPointData().AddArray(scalars)

lo, hi = q.min(axis=0), q.max(axis=0)
grid = vtk.vtkImageData()
grid.SetDimensions(n, n, n)
grid.SetOrigin(*lo)
grid.SetSpacing(*((hi - lo) / (n - 1)))

kernel = vtk.vtkShepardKernel()
kernel.SetPowerParameter(1.0)
kernel.SetKernelFootprintToRadius()
kernel.SetRadius(radius)
locator = vtk.vtkStaticPointLocator()
locator.SetDataSet(cloud)
interp = vtk.vtkPointInterpolator()
interp.SetInputData(grid)
interp.SetSourceData(cloud)
interp.SetKernel(kernel)
interp.SetLocator(locator)
interp.SetNullPointsStrategyToNullValue()  # no sample within r: 0, as conventions §3 says

t0 = time.perf_counter()
locator.BuildLocator()
interp.Update()
t_grid = time.perf_counter() - t0

out = interp.GetOutput().GetPointData()
grid_bytes = sum(out.GetArray(k).GetActualMemorySize() * 1024 for k in range(out.GetNumberOfArrays()))
print(f"VTK {vtk.vtkVersion.GetVTKVersion()} vtkPointInterpolator + vtkShepardKernel (p=1, r={radius}) "
      f"onto {n}^3: {len(intensity)} samples (load {t_load:.2f} s), grid built in {t_grid:.2f} s, "
      f"grid memory {grid_bytes / 2**20:.0f} MiB")
print(f"vtk_grid_seconds {t_grid:.3f}")
print(f"vtk_grid_mib {grid_bytes / 2**20:.1f}")
