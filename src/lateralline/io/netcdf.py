"""netCDF-4 files of snapshot sets and mappings (through xarray and h5netcdf; nothing is pickled).

Every write goes through :func:`write_netcdf`: the file is rendered in memory
and written by :func:`lateralline.io.files.write_bytes`, so HDF5 never meets a
full disk itself (it crashes the interpreter when it does).
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelFileError
from ..estimation import MAPPINGS, pod_fingerprint
from ..flow.snapshots import SnapshotSet
from .files import write_bytes

__all__ = ["write_netcdf", "snapshots_dataset", "save_snapshots", "load_snapshots", "save_mapping", "load_mapping"]


def write_netcdf(path, dataset):
    """Write an :class:`xarray.Dataset` as netCDF-4, atomically, rendered in memory first.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    dataset : xarray.Dataset
        Plain arrays and number/string attributes.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_bytes(path, dataset.to_netcdf(engine="h5netcdf"))


def snapshots_dataset(snapshots: SnapshotSet):
    """A snapshot set as an :class:`xarray.Dataset` (CF units on every variable).

    Parameters
    ----------
    snapshots : SnapshotSet
        Any snapshot set.

    Returns
    -------
    xarray.Dataset
        Variables ``speed``, ``alpha`` (snapshot), ``mask`` (y, x), ``u``,
        ``v`` (snapshot, point), ``probe_theta`` (probe), ``probe_u``,
        ``probe_v`` (snapshot, probe); coordinates ``x``, ``y``.
    """
    import xarray as xr

    self = snapshots
    return xr.Dataset(
        {
            "speed": ("snapshot", self.speed, {"units": "m/s", "long_name": "free-stream speed Q"}),
            "alpha": ("snapshot", self.alpha, {"units": "rad", "long_name": "angle of attack"}),
            "mask": (("y", "x"), self.mask.astype(np.int8), {"long_name": "1 at fluid points"}),
            "u": (("snapshot", "point"), self.u, {"units": "m/s"}),
            "v": (("snapshot", "point"), self.v, {"units": "m/s"}),
            "probe_theta": ("probe", self.probe_theta, {"units": "rad", "long_name": "circle-plane polar angle"}),
            "probe_u": (("snapshot", "probe"), self.probe_u, {"units": "m/s"}),
            "probe_v": (("snapshot", "probe"), self.probe_v, {"units": "m/s"}),
        },
        coords={"x": ("x", self.x, {"units": "m"}), "y": ("y", self.y, {"units": "m"})},
        attrs={"lateralline_kind": "SnapshotSet", **{k: v for k, v in self.attrs.items()}},
    )


def save_snapshots(snapshots: SnapshotSet, path):
    """Write a snapshot set to a netCDF-4 file, atomically.

    Parameters
    ----------
    snapshots : SnapshotSet
        The set to write.
    path : str or pathlib.Path
        The file (conventionally ``*.nc``).
    """
    write_netcdf(path, snapshots_dataset(snapshots))


def load_snapshots(path):
    """Read a file written by :func:`save_snapshots`.

    Parameters
    ----------
    path : str or pathlib.Path
        A snapshot file.

    Returns
    -------
    SnapshotSet

    Raises
    ------
    ModelFileError
        If the file is missing, unreadable or not a snapshot set.
    """
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds.load()
    except (OSError, ValueError) as exc:
        raise ModelFileError(f"cannot read snapshot file {str(path)!r}: {exc}") from None
    if ds.attrs.get("lateralline_kind") != "SnapshotSet":
        raise ModelFileError(f"{str(path)!r} is not a lateralline snapshot file")
    attrs = {k: v for k, v in ds.attrs.items() if k != "lateralline_kind"}
    return SnapshotSet(
        speed=ds["speed"].values, alpha=ds["alpha"].values, x=ds["x"].values, y=ds["y"].values,
        mask=ds["mask"].values.astype(bool), u=ds["u"].values, v=ds["v"].values,
        probe_theta=ds["probe_theta"].values, probe_u=ds["probe_u"].values,
        probe_v=ds["probe_v"].values, attrs=attrs,
    )


def _mapping_dataset(mapping, pod):
    import xarray as xr

    arrays, extra = mapping.to_arrays()
    data = {}
    for name, arr in arrays.items():
        arr = np.asarray(arr, dtype=float)
        data[name] = ([f"{name}_{i}" for i in range(arr.ndim)], arr)
    attrs = {"lateralline_mapping": mapping.kind, "n_inputs": int(mapping.n_inputs_), **extra}
    if pod is not None:
        data["pod_fingerprint"] = (["fingerprint"], pod_fingerprint(pod, mapping.n_inputs_))
        attrs["pod_formulation"] = pod.formulation
    return xr.Dataset(data, attrs=attrs)


def save_mapping(mapping, path, pod=None):
    """Write a fitted mapping to netCDF, atomically; see :func:`load_mapping`.

    Parameters
    ----------
    mapping : Mapping
        A fitted mapping of :data:`lateralline.estimation.MAPPINGS`.
    path : str or pathlib.Path
        The file (conventionally ``mapping.nc``).
    pod : POD, optional
        The model the mapping was trained on; its fingerprint is stored so
        that loading with another model fails.
    """
    write_netcdf(path, _mapping_dataset(mapping, pod))


def load_mapping(path, pod=None):
    """Read a mapping written by :func:`save_mapping`; never executes code from the file.

    Parameters
    ----------
    path : str or pathlib.Path
    pod : POD, optional
        If given, the file's stored fingerprint must match this model's first
        modes (same formulation, singular values and probe values).

    Returns
    -------
    MLPMapping or InterpolationMapping

    Raises
    ------
    ModelFileError
        If the file is unreadable, is not a mapping, or does not match ``pod``.
    """
    import xarray as xr

    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ModelFileError(f"cannot read mapping file {str(path)!r}: {exc}") from None
    kind = ds.attrs.get("lateralline_mapping")
    if kind not in MAPPINGS:
        raise ModelFileError(f"{str(path)!r} is not a lateralline mapping file (kind {kind!r})")
    arrays = {name: np.asarray(ds[name].values, dtype=float) for name in ds.data_vars if name != "pod_fingerprint"}
    try:
        mapping = MAPPINGS[kind].from_arrays(arrays, dict(ds.attrs))
    except KeyError as exc:
        raise ModelFileError(f"mapping file {str(path)!r} lacks {exc}") from None
    if pod is not None:
        if "pod_fingerprint" not in ds:
            raise ModelFileError(f"mapping file {str(path)!r} does not record the POD model it was trained on")
        if ds.attrs.get("pod_formulation") != pod.formulation:
            raise ModelFileError(
                f"mapping file {str(path)!r} was trained on a {ds.attrs.get('pod_formulation')!r} POD, "
                f"the model is {pod.formulation!r}"
            )
        if mapping.n_inputs_ > pod.n_available:
            raise ModelFileError(f"mapping file {str(path)!r} uses {mapping.n_inputs_} modes, the model has {pod.n_available}")
        ref = pod_fingerprint(pod, mapping.n_inputs_)
        stored = np.asarray(ds["pod_fingerprint"].values, dtype=float)
        if stored.shape != ref.shape or not np.allclose(stored, ref, rtol=1e-6, atol=1e-12 * np.abs(ref).max()):
            raise ModelFileError(f"mapping file {str(path)!r} was trained on a different POD model (fingerprint mismatch)")
    return mapping
