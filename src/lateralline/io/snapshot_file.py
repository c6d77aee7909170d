"""Our netCDF-4 layout of snapshot sets (docs/snapshot-format.md): written snapshot by snapshot, read whole.

The file has an unlimited ``snapshot`` dimension, so :class:`SnapshotWriter`
appends one source file's snapshots at a time without holding the others
in memory; it writes to a hidden temporary sibling and renames it only when
every snapshot is in (:func:`lateralline.io.files.atomic_write`), so a
failed import leaves nothing behind.  Units are CF ``units`` attributes.
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelFileError
from ..flow.snapshots import SnapshotSet
from .checked import check_declared
from .files import atomic_write

__all__ = ["LAYOUT_VERSION", "SnapshotWriter", "write_snapshot_stream", "save_snapshots", "load_snapshots", "snapshots_dataset"]

#: Version of the layout (1: grid only, before scattered points; 2: this one).
LAYOUT_VERSION = 2

#: Per-snapshot variables: name -> (dimensions after ``snapshot``, units, long name).
PER_SNAPSHOT = {
    "speed": ((), "m/s", "free-stream speed Q"),
    "alpha": ((), "rad", "angle of attack"),
    "time": ((), "s", "time"),
    "u": (("point",), "m/s", "x velocity (body frame)"),
    "v": (("point",), "m/s", "y velocity (body frame)"),
    "p": (("point",), "Pa", "pressure relative to the free stream"),
    "probe_u": (("probe",), "m/s", "x velocity at the surface probes"),
    "probe_v": (("probe",), "m/s", "y velocity at the surface probes"),
    "probe_p": (("probe",), "Pa", "pressure at the surface probes"),
}
#: Where each per-snapshot variable lives on a SnapshotSet.
_FIELD = {"time": "times"}


def _static(s: SnapshotSet):
    """The variables that do not depend on the snapshot: (dims, values, attrs) by name."""
    out = {}
    if s.is_structured:
        out["x"] = (("x",), s.x, {"units": "m", "long_name": "grid abscissa"})
        out["y"] = (("y",), s.y, {"units": "m", "long_name": "grid ordinate"})
        out["mask"] = (("y", "x"), s.mask.astype(np.int8), {"long_name": "1 at fluid points (the points, row-major)"})
    else:
        z = s.points()
        out["point_x"] = (("point",), z.real, {"units": "m", "long_name": "field point abscissa"})
        out["point_y"] = (("point",), z.imag, {"units": "m", "long_name": "field point ordinate"})
    if s.weights is not None:
        out["weights"] = (("point",), s.weights, {"units": "m2", "long_name": "quadrature weight (POD inner product)"})
    out["probe_theta"] = (("probe",), s.probe_theta, {"units": "rad", "long_name": "surface parameter of the probes"})
    if s.probe_z is not None:
        out["probe_x"] = (("probe",), s.probe_z.real, {"units": "m"})
        out["probe_y"] = (("probe",), s.probe_z.imag, {"units": "m"})
    if s.probe_arc is not None:
        out["probe_arc"] = (("probe",), s.probe_arc, {"units": "m", "long_name": "arc length along the wall"})
    return out


def _per_snapshot(s: SnapshotSet):
    return {name: getattr(s, _FIELD.get(name, name)) for name in PER_SNAPSHOT if getattr(s, _FIELD.get(name, name)) is not None}


def _attr(value):
    if isinstance(value, (bool, np.bool_)):
        return np.int8(value)
    return value


class SnapshotWriter:
    """Appends snapshot sets that share their points to one open netCDF file (use through :func:`write_snapshot_stream`).

    Parameters
    ----------
    path : pathlib.Path
        The file to create (the temporary one of an atomic write).
    dtype : str
        Storage type of the per-snapshot fields (``"float64"`` or ``"float32"``).
    """

    def __init__(self, path, dtype="float64"):
        import h5netcdf

        self._file = h5netcdf.File(path, "w")
        self.dtype = np.dtype(dtype)
        self.n = 0
        self._first = None
        self._names = None

    def append(self, s: SnapshotSet, where="input"):
        """Write the snapshots of ``s`` after those already written.

        Parameters
        ----------
        s : SnapshotSet
            Same points, weights and probes as the first set appended, and the
            same per-snapshot variables.
        where : str
            Named in the error if ``s`` does not match (its file).

        Raises
        ------
        ModelFileError
            If ``s`` does not match the first set.
        """
        per = _per_snapshot(s)
        if self._first is None:
            self._start(s, per)
        else:
            self._check(s, per, where)
        m = s.n_snapshots
        self._file.resize_dimension("snapshot", self.n + m)
        for name, values in per.items():
            self._file.variables[name][self.n : self.n + m] = values
        self.n += m

    def _start(self, s, per):
        f = self._file
        dims = {"snapshot": None, "point": s.n_points, "probe": s.probe_theta.size}
        if s.is_structured:
            dims.update(x=s.x.size, y=s.y.size)
        f.dimensions = dims
        for name, (d, values, attrs) in _static(s).items():
            var = f.create_variable(name, d, values.dtype, data=values)
            var.attrs.update(attrs)
        for name in per:
            tail, units, long_name = PER_SNAPSHOT[name]
            shape = [dims[d] for d in tail]
            chunks = (1, *[max(1, min(n, 1 << 19)) for n in shape]) if shape else (1024,)
            dtype = self.dtype if tail else np.float64
            var = f.create_variable(name, ("snapshot", *tail), dtype, chunks=chunks)
            var.attrs.update({"units": units, "long_name": long_name})
        f.attrs["lateralline_kind"] = "SnapshotSet"
        f.attrs["layout_version"] = np.int32(LAYOUT_VERSION)
        for key, value in s.attrs.items():
            f.attrs[key] = _attr(value)
        self._first = s
        self._names = sorted(per)

    def _check(self, s, per, where):
        first = self._first
        if s.n_points != first.n_points:
            raise ModelFileError(f"{where}: {s.n_points} field points, the first input has {first.n_points}")
        if sorted(per) != self._names:
            raise ModelFileError(f"{where}: variables {sorted(per)}, the first input has {self._names}")
        if s.probe_theta.size != first.probe_theta.size:
            raise ModelFileError(f"{where}: {s.probe_theta.size} probes, the first input has {first.probe_theta.size}")
        if not np.allclose(s.points(), first.points(), rtol=0, atol=1e-9 * max(1.0, np.abs(first.points()).max())):
            raise ModelFileError(f"{where}: the field points differ from the first input's")

    def close(self):
        """Close the file."""
        self._file.close()


def write_snapshot_stream(path, sets, dtype="float64"):
    """Write snapshot sets one after another into one file, atomically.

    Parameters
    ----------
    path : str or pathlib.Path
        The netCDF file to (re)write.
    sets : iterable of (str, SnapshotSet)
        ``(where, set)`` pairs (``where`` names the source in errors),
        consumed one at a time.
    dtype : str
        Storage type of the fields.

    Returns
    -------
    int
        Number of snapshots written.

    Raises
    ------
    ModelFileError
        If there is nothing to write or the sets do not match (nothing is left at ``path``).
    """
    count = []

    def writer(tmp):
        w = SnapshotWriter(tmp, dtype)
        try:
            for where, s in sets:
                w.append(s, where)
        finally:
            w.close()
        if w.n == 0:
            raise ModelFileError(f"no snapshots to write to {str(path)!r}")
        count.append(w.n)

    atomic_write(path, writer)
    return count[0]


def snapshots_dataset(snapshots: SnapshotSet):
    """A snapshot set as an :class:`xarray.Dataset` in our layout (CF units on every variable).

    Parameters
    ----------
    snapshots : SnapshotSet
        Any snapshot set.

    Returns
    -------
    xarray.Dataset
        The variables of docs/snapshot-format.md.
    """
    import xarray as xr

    data = {name: (d, values, attrs) for name, (d, values, attrs) in _static(snapshots).items()}
    for name, values in _per_snapshot(snapshots).items():
        tail, units, long_name = PER_SNAPSHOT[name]
        data[name] = (("snapshot", *tail), values, {"units": units, "long_name": long_name})
    attrs = {"lateralline_kind": "SnapshotSet", "layout_version": LAYOUT_VERSION, **{k: _attr(v) for k, v in snapshots.attrs.items()}}
    return xr.Dataset(data, attrs=attrs)


def save_snapshots(snapshots: SnapshotSet, path, dtype="float64"):
    """Write a snapshot set to a netCDF-4 file, atomically.

    Parameters
    ----------
    snapshots : SnapshotSet
        The set to write.
    path : str or pathlib.Path
        The file (conventionally ``*.nc``).
    dtype : str
        Storage type of the fields (``"float32"`` halves the file).
    """
    write_snapshot_stream(path, [("snapshot set", snapshots)], dtype)


def load_snapshots(path):
    """Read a file of our layout (this version or the grid-only version 1).

    Parameters
    ----------
    path : str or pathlib.Path
        A snapshot file.

    Returns
    -------
    SnapshotSet
        Fields in float64.

    Raises
    ------
    ModelFileError
        If the file is missing, unreadable, truncated or not a snapshot set.
    """
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            check_declared(path, sum(float(v.size) * v.dtype.itemsize for v in ds.variables.values()))
            ds.load()
    except ModelFileError:
        raise
    except (OSError, ValueError, KeyError) as exc:
        raise ModelFileError(f"cannot read snapshot file {str(path)!r}: {exc}") from None
    if ds.attrs.get("lateralline_kind") != "SnapshotSet":
        raise ModelFileError(f"{str(path)!r} is not a lateralline snapshot file")
    attrs = {k: v for k, v in ds.attrs.items() if k not in ("lateralline_kind", "layout_version")}
    if "no_slip" in attrs:
        attrs["no_slip"] = bool(attrs["no_slip"])
    get = lambda name: np.asarray(ds[name].values, dtype=float) if name in ds.variables else None  # noqa: E731
    if "mask" in ds:
        where = {"x": get("x"), "y": get("y"), "mask": ds["mask"].values.astype(bool)}
    elif "point_x" in ds:
        where = {"field_points": get("point_x") + 1j * get("point_y")}
    else:
        raise ModelFileError(f"snapshot file {str(path)!r} has neither a grid (x, y, mask) nor field points (point_x, point_y)")
    probe_z = get("probe_x") + 1j * get("probe_y") if "probe_x" in ds else None
    try:
        return SnapshotSet(
            u=get("u"), v=get("v"), p=get("p"), speed=get("speed"), alpha=get("alpha"), times=get("time"),
            weights=get("weights"), probe_theta=get("probe_theta"), probe_u=get("probe_u"), probe_v=get("probe_v"),
            probe_p=get("probe_p"), probe_z=probe_z, probe_arc=get("probe_arc"), attrs=attrs, **where,
        )
    except ModelFileError as exc:
        raise ModelFileError(f"snapshot file {str(path)!r}: {exc}") from None
