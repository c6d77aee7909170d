"""Snapshot sets stored as named arrays: MATLAB ``.mat`` (v5 through scipy.io, v7.3 through h5py) and numpy ``.npz``.

The variables are named as in our netCDF layout (docs/snapshot-format.md):
``u``, ``v`` (M, P) [m/s] and optionally ``p`` (M, P) [Pa]; the points as a
grid ``x`` (nx,), ``y`` (ny,) with an optional ``mask`` (ny, nx), or
scattered as ``point_x``, ``point_y`` (P,) or ``points`` (P, 2); optional
``weights`` (P,) [m^2]; ``speed`` [m/s] with ``alpha`` [rad] or ``alpha_deg``
[deg], and/or ``time`` (M,) [s]; probes ``probe_theta`` (S,) [rad],
``probe_u``, ``probe_v``, ``probe_p`` (M, S), ``probe_x``, ``probe_y``,
``probe_arc`` (S,).  Other names are mapped with ``names={"u": "U", ...}``.
A single snapshot may be given as vectors (P,).  Scalar attributes (strings,
numbers) become the set's ``attrs`` only if named in ``attrs``.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from .checked import check_declared, reads_file, snapshot_set

__all__ = ["ARRAY_NAMES", "read_array_file", "read_mat", "read_npz"]

#: The variable names read (our layout's); ``names`` maps them to a file's own.
ARRAY_NAMES = ("u", "v", "p", "x", "y", "mask", "point_x", "point_y", "points", "weights", "speed", "alpha", "alpha_deg", "time",
               "probe_theta", "probe_u", "probe_v", "probe_p", "probe_x", "probe_y", "probe_arc")
_PER_SNAPSHOT = ("u", "v", "p", "probe_u", "probe_v", "probe_p")


@reads_file("If the file is truncated or not a MATLAB file.", returns="dict of str to numpy.ndarray")
def read_mat(path):
    """Every numeric variable of a MATLAB file, v5 or v7.3, as numpy arrays in MATLAB's own shapes.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.mat`` file.
    """
    import h5py
    import scipy.io

    try:
        check_declared(path, sum(8.0 * float(np.prod(shape)) for _, shape, _ in scipy.io.whosmat(path)))
        raw = scipy.io.loadmat(path, squeeze_me=False)
        return {k: np.asarray(v) for k, v in raw.items() if not k.startswith("__")}
    except NotImplementedError:  # v7.3: HDF5
        pass
    except (ValueError, TypeError, OSError, EOFError) as exc:
        if not h5py.is_hdf5(path):
            raise ModelFileError(f"{str(path)!r}: not a readable MATLAB file ({exc})") from None

    try:
        with h5py.File(path, "r") as f:
            check_declared(path, sum(8.0 * f[k].size for k in f.keys() if isinstance(f[k], h5py.Dataset)))
            # HDF5 stores MATLAB's column-major arrays with the axes reversed
            return {k: np.asarray(f[k][()]).T for k in f.keys() if isinstance(f[k], h5py.Dataset) and not k.startswith("#")}
    except OSError as exc:
        raise ModelFileError(f"{str(path)!r}: not a readable MATLAB v7.3 file ({exc})") from None


def _npz_bytes(path):
    """Bytes the members of a ``.npz`` declare in their headers (read without reading the arrays)."""
    total = 0.0
    with zipfile.ZipFile(path) as z:
        for name in z.namelist():
            if not name.endswith(".npy"):
                continue
            with z.open(name) as f:
                version = np.lib.format.read_magic(f)
                read = np.lib.format.read_array_header_1_0 if version == (1, 0) else np.lib.format.read_array_header_2_0
                shape, _, dtype = read(f)
                total += float(np.prod(shape)) * dtype.itemsize
    return total


@reads_file("If the file is truncated, not an archive, declares more than the read budget, or holds objects (which would need pickle).",
            returns="dict of str to numpy.ndarray")
def read_npz(path):
    """Every array of a ``.npz`` file, read with allow_pickle=False.

    Parameters
    ----------
    path : str or pathlib.Path
        A ``.npz`` file.
    """
    try:
        check_declared(path, _npz_bytes(path))
        with np.load(path, allow_pickle=False) as z:
            return {k: z[k] for k in z.files}
    except ModelFileError:
        raise
    except ValueError as exc:
        raise ModelFileError(f"{str(path)!r}: holds Python objects, which are never unpickled ({exc})") from None
    except (OSError, EOFError, zipfile.BadZipFile) as exc:
        raise ModelFileError(f"{str(path)!r}: not a readable .npz archive ({exc})") from None


def _vector(where, name, value, length=None):
    a = np.asarray(value)
    if a.dtype.kind not in "biuf":
        raise ModelFileError(f"{where}: variable {name!r} is not numeric (type {a.dtype})")
    a = np.squeeze(a.astype(float)) if a.size != 1 else a.astype(float).reshape(1)
    if a.ndim != 1 or (length is not None and a.size != length):
        want = f"({length},)" if length is not None else "a vector"
        raise ModelFileError(f"{where}: variable {name!r} has shape {np.shape(value)}, expected {want}")
    return a


@reads_file("""
    If ``u`` or ``v`` or the points are missing (the message lists the
    variables found), or an array has the wrong shape or non-finite values.
""")
def read_array_file(path, names=None, attrs=()):
    """A snapshot set from a ``.mat`` or ``.npz`` file of named arrays.

    Parameters
    ----------
    path : str or pathlib.Path
        The file; ``.mat`` (either version) or ``.npz``.
    names : dict, optional
        Our name -> the file's name, for variables named otherwise.
    attrs : sequence of str
        Variables (scalars or strings) to copy into the set's ``attrs``.
    """
    path = Path(path)
    where = str(path)
    data = read_mat(path) if path.suffix.lower() == ".mat" else read_npz(path)
    names = dict(names or {})
    get = {ours: data.get(names.get(ours, ours)) for ours in ARRAY_NAMES}
    found = ", ".join(sorted(data)) or "none"
    for need in ("u", "v"):
        if get[need] is None:
            raise ModelFileError(f"{where}: no variable {names.get(need, need)!r} (velocity {need}); variables found: {found}")
    u = np.asarray(get["u"], dtype=float)
    if u.ndim == 1 or (u.ndim == 2 and 1 in u.shape and get["mask"] is None and _points_count(get) == u.size):
        u = u.reshape(1, -1)
    if u.ndim != 2:
        raise ModelFileError(f"{where}: variable 'u' has shape {u.shape}, expected (snapshots, points)")
    m, p = u.shape
    arrays = {}
    for name in _PER_SNAPSHOT:
        if get[name] is not None:
            a = np.asarray(get[name], dtype=float)
            arrays[name] = a.reshape(m, -1) if a.size == m * (a.size // max(m, 1)) and a.ndim <= 2 else a
    if get["point_x"] is not None or get["points"] is not None:
        if get["points"] is not None:
            pts = np.asarray(get["points"], dtype=float)
            pts = pts.T if pts.ndim == 2 and pts.shape[0] == 2 and pts.shape[1] != 2 else pts
            if pts.ndim != 2 or pts.shape[1] != 2:
                raise ModelFileError(f"{where}: variable 'points' has shape {pts.shape}, expected (P, 2)")
            arrays["field_points"] = pts
        else:
            if get["point_y"] is None:
                raise ModelFileError(f"{where}: 'point_x' without 'point_y'; variables found: {found}")
            arrays["field_points"] = _vector(where, "point_x", get["point_x"]) + 1j * _vector(where, "point_y", get["point_y"])
    elif get["x"] is not None and get["y"] is not None:
        x, y = _vector(where, "x", get["x"]), _vector(where, "y", get["y"])
        if get["mask"] is None and x.size == y.size == p:
            arrays["field_points"] = x + 1j * y  # scattered points given as x, y
        else:
            arrays["x"], arrays["y"] = x, y
            if get["mask"] is not None:
                arrays["mask"] = np.asarray(get["mask"]).astype(bool)
    else:
        raise ModelFileError(f"{where}: no field points (x and y, point_x and point_y, or points); variables found: {found}")
    if get["weights"] is not None:
        arrays["weights"] = _vector(where, "weights", get["weights"])
    for name in ("speed", "time"):
        if get[name] is not None:
            arrays["times" if name == "time" else name] = _vector(where, name, get[name])
    if get["alpha"] is not None:
        arrays["alpha"] = _vector(where, "alpha", get["alpha"])
    elif get["alpha_deg"] is not None:
        arrays["alpha"] = np.radians(_vector(where, "alpha_deg", get["alpha_deg"]))
    if get["probe_theta"] is not None:
        arrays["probe_theta"] = _vector(where, "probe_theta", get["probe_theta"])
    if get["probe_x"] is not None and get["probe_y"] is not None:
        arrays["probe_z"] = _vector(where, "probe_x", get["probe_x"]) + 1j * _vector(where, "probe_y", get["probe_y"])
    if get["probe_arc"] is not None:
        arrays["probe_arc"] = _vector(where, "probe_arc", get["probe_arc"])
    meta = {"source": f"imported from {path.name}"}
    for key in attrs:
        if key not in data:
            raise ModelFileError(f"{where}: no variable {key!r} for the attributes; variables found: {found}")
        value = np.asarray(data[key]).squeeze()
        meta[key] = value.item() if value.ndim == 0 else str(value)
    arrays["u"] = u
    return snapshot_set(where, **arrays, attrs=meta)


def _points_count(get):
    for name in ("point_x", "points"):
        if get[name] is not None:
            return np.asarray(get[name]).size // (2 if name == "points" else 1)
    return -1
