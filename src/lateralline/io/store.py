"""Snapshot sets larger than memory: written band by band to one netCDF file, opened lazily as dask arrays.

:func:`save_snapshot_bands` writes a snapshot set given as consecutive bands
of grid rows (each an ordinary :class:`~lateralline.flow.SnapshotSet`, e.g.
from :func:`~lateralline.flow.generate_library` on a sub-grid), so only one
band is ever in memory; the file is the one :func:`~lateralline.io.save_snapshots`
writes (same variables, units and attributes), chunked along the points.
:func:`open_snapshots_lazy` opens such a file, or a zarr store of the same
variables (``snapshots_dataset(s).to_zarr(path)``), with the velocities as
dask arrays chunked along the points: a POD with ``method="dask"`` (or
``"auto"``) then streams them chunk by chunk (:mod:`lateralline.pod.cluster`).
Needs the ``scale`` extra (dask; zarr for zarr stores).
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..flow.snapshots import SnapshotSet
from .files import atomic_write

__all__ = ["save_snapshot_bands", "open_snapshots_lazy"]

_UNITS = {"speed": "m/s", "alpha": "rad", "u": "m/s", "v": "m/s", "probe_theta": "rad", "probe_u": "m/s", "probe_v": "m/s",
          "x": "m", "y": "m"}


def _create(f, band, chunk_points):
    m, s = band.n_snapshots, band.probe_theta.size
    f.dimensions = {"snapshot": m, "probe": s, "x": band.x.size, "y": None, "point": None}
    for name, dims, data in (("speed", ("snapshot",), band.speed), ("alpha", ("snapshot",), band.alpha),
                             ("x", ("x",), band.x), ("probe_theta", ("probe",), band.probe_theta),
                             ("probe_u", ("snapshot", "probe"), band.probe_u), ("probe_v", ("snapshot", "probe"), band.probe_v)):
        var = f.create_variable(name, dims, data=np.asarray(data, dtype=float))
        var.attrs["units"] = _UNITS[name]
    f.create_variable("y", ("y",), float, chunks=(1024,)).attrs["units"] = "m"
    f.create_variable("mask", ("y", "x"), np.int8, chunks=(64, band.x.size)).attrs["long_name"] = "1 at fluid points"
    for name in ("u", "v"):
        f.create_variable(name, ("snapshot", "point"), float, chunks=(m, int(chunk_points))).attrs["units"] = "m/s"
    f.attrs["lateralline_kind"] = "SnapshotSet"
    for key, value in band.attrs.items():
        f.attrs[key] = value


def _same_snapshots(first, band):
    return (band.n_snapshots == first.n_snapshots and np.array_equal(band.speed, first.speed) and np.array_equal(band.alpha, first.alpha)
            and np.array_equal(band.x, first.x) and np.array_equal(band.probe_theta, first.probe_theta))


def save_snapshot_bands(bands, path, chunk_points=65536):
    """Write a snapshot set band by band to one netCDF-4 file, atomically.

    Parameters
    ----------
    bands : iterable of SnapshotSet
        Consecutive bands of grid rows, bottom to top: the same snapshots
        (speed, alpha), abscissae ``x`` and probes in each, ordinates
        ``y`` following on; the file holds their concatenation (the points
        in row-major order of the whole mask, as one
        :func:`~lateralline.flow.generate_library` on the whole grid gives).
        Consumed once; one band in memory at a time.
    path : str or pathlib.Path
        The file (conventionally ``*.nc``).
    chunk_points : int
        HDF5 chunk length along the points of ``u`` and ``v``.

    Returns
    -------
    int
        Number of fluid points written.

    Raises
    ------
    ConfigError
        If there is no band, or the bands do not share snapshots, abscissae and probes.
    """
    import h5netcdf

    written = {}

    def writer(tmp):
        first, n_points, n_rows = None, 0, 0
        with h5netcdf.File(tmp, "w") as f:
            for band in bands:
                if first is None:
                    first = band
                    _create(f, band, chunk_points)
                elif not _same_snapshots(first, band):
                    raise ConfigError("snapshot bands must share their snapshots (speed, alpha), x and probes")
                p, r = band.n_points, band.y.size
                f.resize_dimension("point", n_points + p)
                f.resize_dimension("y", n_rows + r)
                f.variables["u"][:, n_points:n_points + p] = band.u
                f.variables["v"][:, n_points:n_points + p] = band.v
                f.variables["y"][n_rows:n_rows + r] = band.y
                f.variables["mask"][n_rows:n_rows + r, :] = band.mask.astype(np.int8)
                n_points, n_rows = n_points + p, n_rows + r
            if first is None:
                raise ConfigError("no snapshot band to write")
        written["points"] = n_points

    atomic_write(path, writer)
    return written["points"]


def open_snapshots_lazy(path, chunk_points=65536):
    """Open a snapshot file or zarr store without reading the velocities.

    Parameters
    ----------
    path : str or pathlib.Path
        A netCDF file of :func:`save_snapshot_bands` or
        :func:`~lateralline.io.save_snapshots`, or a zarr store (directory) of
        :func:`~lateralline.io.snapshots_dataset`.
    chunk_points : int
        Points per dask chunk of ``u`` and ``v`` (every snapshot in each chunk).

    Returns
    -------
    SnapshotSet
        ``u`` and ``v`` are dask arrays of shape (M, P), chunked ``(M,
        chunk_points)``; everything else is read into memory.

    Raises
    ------
    ModelFileError
        If the path is missing, unreadable or not a snapshot set.
    """
    import xarray as xr

    path = Path(path)
    engine = "zarr" if path.is_dir() else "h5netcdf"
    try:
        with warnings.catch_warnings():  # chunks that split the stored ones are allowed: they only cost reads
            warnings.simplefilter("ignore", UserWarning)
            warnings.simplefilter("ignore", RuntimeWarning)  # a zarr store without consolidated metadata
            ds = xr.open_dataset(path, engine=engine, chunks={"snapshot": -1, "point": int(chunk_points)})
    except (OSError, ValueError, KeyError, ImportError) as exc:
        raise ModelFileError(f"cannot open snapshot store {str(path)!r}: {exc}") from None
    if ds.attrs.get("lateralline_kind") != "SnapshotSet":
        raise ModelFileError(f"{str(path)!r} is not a lateralline snapshot store")
    small = {name: ds[name].values for name in ("speed", "alpha", "x", "y", "probe_theta", "probe_u", "probe_v")}
    return SnapshotSet(
        mask=ds["mask"].values.astype(bool), u=ds["u"].data, v=ds["v"].data, **small,
        attrs={k: v for k, v in ds.attrs.items() if k != "lateralline_kind"},
    )
