"""rsv — reciprocal space maps rendered from their samples, in Python.

numpy arrays (or an RSV-readable file) in; images, field values and slices out. The package is
a thin layer over librsv (the C library behind the ``rsv`` tool): the same loaders, the same
settings chosen from the data, the same images, byte for byte::

    import rsv
    samples = rsv.Samples(qx, qy, qz, intensity)      # numpy arrays of any shape
    rsv.render(samples, size=(512, 512))              # shows in a notebook

docs/python.md describes every function and setting.
"""

import difflib as _difflib
import json as _json
import os as _os
import sys as _sys

import numpy as _np

from . import _rsv
from ._rsv import (ArgumentError, DeviceError, EmptyError, Error, FileError,  # noqa: F401
                   FormatError, OutOfMemory)

__all__ = ["Samples", "load", "suggest", "Field", "Renderer", "Image", "render", "probe",
           "slice", "grid", "ub_from_cell", "colormaps", "version", "Error", "ArgumentError", "FileError",
           "FormatError", "EmptyError", "OutOfMemory", "DeviceError"]

__version__ = _rsv.version()


def version():
    """The library's version, e.g. "0.3.0"."""
    return _rsv.version()


def colormaps():
    """The named colormaps (``colormap=``), viridis first."""
    return _rsv.colormaps()


# ---- checks shared by the functions ---------------------------------------------------------

def _number(x, what, allow_none=False, allow_nan=False):
    """x as a float, or ArgumentError naming `what`."""
    if x is None and allow_none:
        return None
    if isinstance(x, (bool, _np.bool_)) or not isinstance(x, (int, float, _np.integer,
                                                                 _np.floating)):
        raise ArgumentError(f"{what}={x!r}: needs a number")
    x = float(x)
    if x != x and not allow_nan:
        raise ArgumentError(f"{what}=nan: needs a number, not NaN")
    return x


def _size(size, what="size"):
    """(width, height) of whole numbers from 1 to 16384."""
    try:
        w, h = size
    except (TypeError, ValueError):
        raise ArgumentError(f"{what}={size!r}: needs (width, height)") from None
    for v in (w, h):
        if (isinstance(v, (bool, _np.bool_)) or not isinstance(v, (int, _np.integer, float))
                or v != int(v) or not 1 <= v <= 16384):
            raise ArgumentError(f"{what}={size!r}: needs (width, height), whole numbers from 1 "
                                f"to 16384")
    return int(w), int(h)


def _samples(x, what="samples"):
    """x if it is Samples; a path is loaded (rsv.load); anything else is a TypeError."""
    if isinstance(x, Samples):
        return x
    if isinstance(x, (str, bytes, _os.PathLike)):
        return load(x)
    raise TypeError(f"{what}: needs rsv.Samples (rsv.load(path) or rsv.Samples(qx, qy, qz, "
                    f"intensity)) or a path, not {type(x).__name__}")


def _settings(kw, render):
    """The settings given (None: not given), their names checked."""
    known = _rsv.setting_names(render)
    for k in kw:
        if k not in known:
            near = _difflib.get_close_matches(k, known, n=1)
            hint = f"; did you mean '{near[0]}'?" if near else ""
            if not render and k in _rsv.setting_names(True):
                raise ArgumentError(f"'{k}' is a render setting: a field (probe, slice) does "
                                    f"not take it")
            raise ArgumentError(f"unknown setting '{k}'{hint} (the settings: "
                                f"{', '.join(known)})")
    if kw.get("size") is not None:
        kw = dict(kw, size=_size(kw["size"]))
    return {k: v for k, v in kw.items() if v is not None}


def _empty_error(ds, what):
    """EmptyError saying why nothing was kept (the library's words for a file)."""
    r = ds.report()
    return EmptyError(f"{what}: no sample left after filtering (read {r['read']}: "
                      f"{r['dropped_threshold']} below threshold {ds.threshold:g}, "
                      f"{r['dropped_nonfinite']} NaN/Inf)")


# ---- samples ---------------------------------------------------------------------------------

def _column(a, what, n):
    a = _np.asarray(a)
    if a.dtype.kind not in "fiu" or a.dtype.kind == "b":
        raise ArgumentError(f"{what}: needs real numbers, not {a.dtype}")
    if a.size != n:
        raise ArgumentError(f"{what}: {a.size} values where {n} were given for qx "
                            f"(shapes {a.shape})")
    return a.reshape(-1)  # a view where the layout allows


class Samples:
    """The kept samples (Qx, Qy, Qz, I) that RSV renders, in 1/angstrom.

    ``Samples(qx, qy, qz, intensity, frame=None, threshold=None)`` takes numpy arrays (or
    anything numpy reads) of one size and any shapes: xrayutilities returns 2-D and 3-D Q
    arrays, which are raveled. Float32 arrays that are contiguous, finite and not thresholded
    are shared without a copy (``.shared`` says so; keep them unchanged while the samples
    live); anything else is copied once, non-finite samples dropped and counted, ``frame``
    (integers, one per sample) kept. ``threshold`` drops samples with I < threshold and, as
    the CLI's --threshold does, stops renders from choosing a threshold of their own.

    ``rsv.load(path)`` reads a file instead. ``len()``, ``.bounds``, ``.info()``.
    """

    def __init__(self, qx, qy, qz, intensity, frame=None, threshold=None):
        threshold = _number(threshold, "threshold", allow_none=True)
        given = (qx, qy, qz, intensity)
        qx_arr = _np.asarray(qx)
        n = qx_arr.size
        cols = [_column(a, w, n) for a, w in
                zip(given, ("qx", "qy", "qz", "intensity"))]
        # masked arrays (a detector's bad pixels): the masked samples are left out
        masked = [_np.ma.getmaskarray(a).reshape(-1) for a in given if _np.ma.isMaskedArray(a)]
        keep = None
        if masked:
            keep = ~_np.logical_or.reduce(masked)
            cols = [_np.asarray(_np.ma.getdata(c))[keep] for c in cols]
        fr = None
        if frame is not None:
            fr = _np.asarray(frame)
            if fr.dtype.kind not in "iu":
                raise ArgumentError(f"frame: needs integers, not {fr.dtype}")
            fr = _column(fr, "frame", n)
            if fr.size and (fr.min() < -2**31 or fr.max() >= 2**31):
                raise ArgumentError("frame: values outside 32-bit integers")
            fr = _np.ascontiguousarray(fr if keep is None else fr[keep], dtype=_np.int32)
        self._ds = _rsv.Dataset(threshold=threshold)
        shareable = (fr is None and threshold is None and
                     all(c.dtype == _np.float32 and c.flags.c_contiguous for c in cols) and
                     all(_np.isfinite(c).all() for c in cols))
        if shareable:
            self._ds.share(*cols)
        else:
            self._ds.append(*[_np.ascontiguousarray(c, dtype=_np.float64) for c in cols], fr)
        if len(self._ds) == 0:
            raise _empty_error(self._ds, "Samples")

    def __reduce__(self):
        """Pickled as the kept samples themselves (float32 offsets, origin, frames)."""
        x, y, z, i, origin = self._ds.columns()
        return (_unpickle, (x.copy(), y.copy(), z.copy(), i.copy(), origin, self.frames(),
                            self.threshold if self._ds.threshold_given else None))

    @classmethod
    def _wrap(cls, ds):
        s = cls.__new__(cls)
        s._ds = ds
        return s

    def __len__(self):
        return len(self._ds)

    def __repr__(self):
        lo, hi = self.bounds
        n = len(self)
        return (f"<rsv.Samples {n} sample{'' if n == 1 else 's'} from {self.source!r}, "
                f"Q in [{lo[0]:.4g}, {hi[0]:.4g}] x [{lo[1]:.4g}, {hi[1]:.4g}] x "
                f"[{lo[2]:.4g}, {hi[2]:.4g}] {self.units}>")

    @property
    def bounds(self):
        """((qx, qy, qz) lowest, (qx, qy, qz) highest) of the kept samples."""
        return self._ds.bounds()

    @property
    def intensity_range(self):
        """(smallest, largest) kept intensity."""
        return self._ds.intensity_range()

    @property
    def source(self):
        """Where the samples came from."""
        return self._ds.source

    @property
    def units(self):
        """The units of Q ("1/angstrom")."""
        return self._ds.units

    @property
    def shared(self):
        """True when the samples are the caller's float32 arrays, not a copy."""
        return self._ds.shared

    @property
    def threshold(self):
        """The threshold the samples were filtered with (0: none)."""
        return self._ds.threshold

    @property
    def memory(self):
        """Bytes held for the samples (0 when shared)."""
        return self._ds.memory

    def info(self, spacing=True, probes=0, threads=0):
        """What ``rsv info --json`` prints: counts, bounds, intensity statistics, the sample
        spacing and the settings chosen from the data (``spacing=False``: without the last
        two, which take the analysis's time)."""
        return _json.loads(self._ds.info_json(bool(spacing), int(probes), int(threads)))

    def arrays(self):
        """(qx, qy, qz, intensity): float64 copies of the kept samples."""
        x, y, z, i, origin = self._ds.columns()
        return (x.astype(_np.float64) + origin[0], y.astype(_np.float64) + origin[1],
                z.astype(_np.float64) + origin[2], i.astype(_np.float64))

    def frames(self):
        """The frame of each kept sample (int32), or None when the input had none."""
        return self._ds.frames()

    def threshold_at(self, threshold):
        """New samples: a copy of those with I >= threshold."""
        return Samples._wrap(self._ds.copy(_number(threshold, "threshold")))


def _unpickle(x, y, z, i, origin, frames, threshold):
    if frames is None:  # the very floats, shared by the new samples
        s = Samples.__new__(Samples)
        s._ds = _rsv.Dataset(threshold=threshold)
        s._ds.share(x, y, z, i, origin)
        return s
    return Samples(x.astype(_np.float64) + origin[0], y.astype(_np.float64) + origin[1],
                   z.astype(_np.float64) + origin[2], i, frame=frames, threshold=threshold)


def load(path, threshold=None, units=None, columns=None, batch_size=None):
    """Reads a file as ``rsv`` does: FILE.h5 (NeXus NXdata, a group of qx, qy, qz, intensity
    datasets, or an (N, 4) dataset), FILE.h5:/path, or text (.csv, .txt, .xyz, .dat).
    ``threshold`` drops I < threshold while reading (and keeps renders from choosing one);
    ``units`` "1/angstrom" or "1/nm" whatever the file says; ``columns`` which columns are
    Qx, Qy, Qz, I ("qx,qy,qz,I", "0,1,2,5" or a list of 4); ``batch_size`` samples read at a
    time (default 10,000,000). Returns Samples; EmptyError when none is kept."""
    threshold = _number(threshold, "threshold", allow_none=True)
    if columns is not None and not isinstance(columns, str):
        try:
            columns = ",".join(str(c) for c in columns)
        except TypeError:
            raise ArgumentError(f"columns={columns!r}: needs \"qx,qy,qz,I\" or 4 names or "
                                f"numbers") from None
    if batch_size is not None and (isinstance(batch_size, bool) or
                                   not isinstance(batch_size, (int, _np.integer))):
        raise ArgumentError(f"batch_size={batch_size!r}: needs a whole number of samples")
    ds = _rsv.Dataset(threshold=threshold, units=units, columns=columns,
                      batch_size=batch_size or 0)
    ds.load(_os.fspath(path))
    if len(ds) == 0:
        raise _empty_error(ds, _os.fspath(path) if not isinstance(path, bytes) else path)
    return Samples._wrap(ds)


def suggest(samples):
    """The settings the automatic analysis chooses (docs/suggest.md): background, threshold,
    radius, step, tf_range (low, high in counts), feature size and steps, the signal's
    bounds, the spacing where the signal is. ``samples``: Samples or a path."""
    return _samples(samples)._ds.suggest()


# ---- fields: probes and slices -------------------------------------------------------------

def _points(points):
    p = _np.asarray(points)
    if p.dtype.kind not in "fiu":
        raise ArgumentError(f"points: needs real numbers, not {p.dtype}")
    p = p.astype(_np.float64, copy=False)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ArgumentError(f"points: needs an array of shape (..., 3), not {p.shape}")
    return _np.ascontiguousarray(p.reshape(-1, 3)), p.shape[:-1]


class Field:
    """The field RSV estimates from the samples (neighbours within r, IDW or kriging), for
    values at points and on planes. The settings are rsv.render's field settings (radius,
    interp, aniso, threshold, median, index, ...); those not given are chosen from the data
    as ``rsv probe`` chooses them. Built once, probed many times."""

    def __init__(self, samples, **settings):
        self._scene = _rsv.Scene(_samples(samples)._ds, _settings(settings, False), False)

    @property
    def chosen(self):
        """What was chosen from the data: {"threshold": ..., "radius": ...}."""
        return self._scene.chosen

    def describe(self):
        """The settings and the index: radius, threshold, samples, memory, build time."""
        return self._scene.describe()

    def probe(self, points, empty=_np.nan, neighbours=False):
        """The field at points (array of shape (..., 3), absolute Q): values of shape (...);
        where no sample lies within r, ``empty`` (NaN). ``neighbours=True`` also returns the
        neighbour count of each point."""
        p, shape = _points(points)
        empty = _number(empty, "empty", allow_none=True, allow_nan=True)
        if not isinstance(neighbours, (bool, _np.bool_)):
            raise ArgumentError(f"neighbours={neighbours!r}: needs True or False")
        v, n = self._scene.probe(p)
        if empty is not None:
            v[n == 0] = empty
        v, n = v.reshape(shape), n.reshape(shape)
        return (v, n) if neighbours else v

    def slice(self, origin, u, v, size=(256, 256), empty=_np.nan, neighbours=False, ub=None):
        """The field on the plane patch origin + a u + b v, a and b in [0, 1): an array of
        shape (height, width) whose [j, i] is at origin + i u / W + j v / H (row 0 at origin:
        matplotlib's ``imshow(..., origin="lower")`` shows v up), size (W, H) 256 x 256 unless
        given. Empty points: ``empty``. With ``ub`` (3x3, rsv.ub_from_cell) origin, u and v
        are in h, k, l: the point p is at Q = 2 pi UB p."""
        w, h = _size(size)
        empty = _number(empty, "empty", allow_none=True, allow_nan=True)
        if not isinstance(neighbours, (bool, _np.bool_)):
            raise ArgumentError(f"neighbours={neighbours!r}: needs True or False")
        ub = None if ub is None else _np.asarray(ub, float)
        vals, n = self._scene.slice(origin, u, v, w, h, ub)
        if empty is not None:
            vals[n == 0] = empty
        return (vals, n) if neighbours else vals


    def grid(self, shape=None, voxel=None, bounds=None, path=None, format=None, force=False,
             ub=None):
        """The field at the voxel centres of a box: voxel (i, j, k) at lo + (i + 1/2, j + 1/2,
        k + 1/2) * (hi - lo) / shape, i along Qx. ``shape`` (NX, NY, NZ) or ``voxel`` (a side,
        or three): one of them. ``bounds`` (x0, y0, z0, x1, y1, z1): the box (the samples'
        bounds unless given). Returns (values, (qx, qy, qz)): float32 (NX, NY, NZ), NaN where
        no sample lies within r, and the voxel centres along each axis. With ``path`` the
        grid is written there instead (slab by slab: memory stays small) as NeXus (.h5,
        .nxs), .npy or .vti (``format``: "nexus", "npy", "vti"), and (None, axes) returned.
        More than 2^31 voxels need ``force=True``. ``ub`` (3x3, rsv.ub_from_cell): the grid
        in h, k, l instead (bounds and voxel in r.l.u., the axes h, k, l; Q = 2 pi UB h)."""
        if (shape is None) == (voxel is None):
            raise ArgumentError("grid: give shape=(NX, NY, NZ) or voxel=D (one of them)")
        if shape is not None and _np.ndim(shape) == 0:
            shape = (shape,) * 3
        if voxel is not None and _np.ndim(voxel) == 0:
            voxel = (voxel,) * 3
        formats = {None: 0, "nexus": 1, "npy": 2, "vti": 3}
        if format not in formats:
            raise ArgumentError(f"format={format!r}: needs 'nexus', 'npy' or 'vti'")
        d = self.describe()
        note = _json.dumps({"radius": d["radius"], "threshold": d["threshold"]})
        vals, lo, hi, n = self._scene.grid(bounds, shape, voxel, bool(force),
                                           None if path is None else _os.fspath(path),
                                           formats[format], note,
                                           None if ub is None else _np.asarray(ub, float))
        # the centres as the library computes them: lo + (i + 1/2) (hi - lo) / n
        axes = tuple((_np.arange(n[a]) + 0.5) * (hi[a] - lo[a]) / n[a] + lo[a] for a in range(3))
        return vals, axes


def ub_from_cell(cell, orientation=None):
    """UB = U B (3x3) of the cell (a, b, c in angstrom, alpha, beta, gamma in degrees): B
    Busing & Levy's (a* along x; 1/angstrom without 2 pi: Q = 2 pi UB h), U the orientation
    (3x3 rotation; the identity unless given). xrayutilities' Crystal.B is 2 pi B."""
    u = None if orientation is None else _np.asarray(orientation, float).ravel()
    return _np.array(_rsv.ub_from_cell(tuple(cell), None if u is None else tuple(u))).reshape(3, 3)


def grid(samples, shape=None, voxel=None, bounds=None, path=None, format=None, force=False,
         ub=None, **settings):
    """``Field(samples, **settings).grid(...)``: the field on a grid of voxels (a volume for
    silx, napari, ParaView), in memory or written to path."""
    return Field(samples, **settings).grid(shape=shape, voxel=voxel, bounds=bounds, path=path,
                                           format=format, force=force, ub=ub)


def probe(samples, points, empty=_np.nan, neighbours=False, **settings):
    """``Field(samples, **settings).probe(points)``: the field at points, shape (..., 3)."""
    return Field(samples, **settings).probe(points, empty=empty, neighbours=neighbours)


def slice(samples, origin, u, v, size=(256, 256), empty=_np.nan, neighbours=False, ub=None,
          **settings):
    """``Field(samples, **settings).slice(origin, u, v, size, ub=ub)``: the field on a plane."""
    return Field(samples, **settings).slice(origin, u, v, size, empty=empty,
                                            neighbours=neighbours, ub=ub)


# ---- images ------------------------------------------------------------------------------------

class Image:
    """A rendered image: ``np.asarray(img)`` is H x W x 4 uint8 (RGBA; alpha 255 unless
    ``transparent=True``), ``img.view`` the view that made it (the JSON a PNG of ``rsv
    render`` carries), ``img.stats`` the render's counts, ``img.save(path)`` the PNG ``rsv
    render`` writes, byte for byte. A notebook shows it."""

    def __init__(self, rgba, view, stats):
        self._rgba = rgba
        self._view = view
        self.view = _json.loads(view)
        self.stats = stats

    @property
    def width(self):
        return self._rgba.shape[1]

    @property
    def height(self):
        return self._rgba.shape[0]

    def __array__(self, dtype=None, copy=None):
        if dtype is None or _np.dtype(dtype) == self._rgba.dtype:
            return self._rgba.copy() if copy else self._rgba
        return self._rgba.astype(dtype)

    def __repr__(self):
        return (f"<rsv.Image {self.width}x{self.height}, {self.view.get('mode', '?')}, "
                f"{self.stats['seconds']:.3f} s>")

    def png(self):
        """The PNG's bytes (RGB, or RGBA when transparent), with the view in its
        "rsv:view" chunk."""
        channels = 4 if self.view.get("transparent") else 3
        return _rsv.png_encode(self._rgba, channels, self._view)

    def save(self, path):
        """Writes the PNG to path (through a temporary and a rename)."""
        _rsv.write_file(_os.fspath(path), self.png())

    def _repr_png_(self):
        return self.png()


def _progress_fn(progress):
    """The callable the render calls with the fraction done: progress itself, or for True a
    tqdm bar (a line on stderr without tqdm)."""
    if progress is None or progress is False:
        return None, None
    if callable(progress):
        return progress, None
    if progress is not True:
        raise TypeError(f"progress={progress!r}: needs True, False, None or a callable(fraction)")
    try:
        from tqdm.auto import tqdm
        bar = tqdm(total=100, desc="rsv render", leave=False,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| [{elapsed}<{remaining}]")

        def update(f):
            bar.update(round(100 * f) - bar.n)
        return update, bar
    except ImportError:
        def update(f):
            _sys.stderr.write(f"\rrsv render: {100 * f:3.0f}%")
            if f >= 1:
                _sys.stderr.write("\n")
        return update, None


class Renderer:
    """The index, transfer function and renderer of a data set, kept for many views::

        r = rsv.Renderer(samples, size=(512, 512))
        frames = [r.render(eye=e) for e in orbit]

    Settings as rsv.render's; ``render()`` changes only the camera (eye, forward or look_at,
    fov; what is not given is resolved as ``rsv render`` does: towards the signal's centre).
    One render at a time per Renderer."""

    def __init__(self, samples, **settings):
        self._scene = _rsv.Scene(_samples(samples)._ds, _settings(settings, True), True)

    @property
    def chosen(self):
        """What was chosen from the data: threshold, radius, tf_range, eye, look_at."""
        return self._scene.chosen

    @property
    def camera(self):
        """{"eye": ..., "forward": ..., "fov": ...} in use."""
        return self._scene.camera()

    @property
    def device(self):
        """Where rays are cast: {"device": "cpu" or "cuda", "name", "note"}."""
        return self._scene.device

    @property
    def view(self):
        """The view the next image records (a dict)."""
        return _json.loads(self._scene.view())

    def describe(self):
        """The field's settings and index."""
        return self._scene.describe()

    def render(self, eye=None, forward=None, look_at=None, fov=None, progress=None):
        """An Image. Ctrl-C (KeyboardInterrupt) stops the render within a tile's time;
        ``progress``: a callable(fraction), or True for a tqdm bar. The GIL is released while
        the rays are cast."""
        fn, bar = _progress_fn(progress)
        try:
            rgba, view, stats = self._scene.render(eye, forward, look_at, fov, fn)
        finally:
            if bar is not None:
                bar.close()
        return Image(rgba, view, stats)


def render(samples, size=None, eye=None, forward=None, look_at=None, fov=None, progress=None,
           **settings):
    """Renders the samples as ``rsv render`` does, with the same defaults and the same settings
    chosen from the data (threshold, radius, transfer function, camera), and returns an Image.

    Settings (None: not given): size=(W, H), eye, forward or look_at, fov, radius, step,
    interp ("idw1", "idw2", "idw:U", "kriging"), aniso (3x3), threshold, median, tf (a
    color.txt path, or rows (x, r, g, b, a) with channels 0-255), colormap, tf_range=(low,
    high[, steps]) in counts, mode ("dvr", "mip", "sum"), skip, opacity_threshold,
    background, transparent, threads, device ("auto", "cpu", "cuda"), ... (docs/python.md)."""
    r = Renderer(samples, size=size, eye=eye, forward=forward, look_at=look_at, fov=fov,
                 **settings)
    return r.render(progress=progress)
