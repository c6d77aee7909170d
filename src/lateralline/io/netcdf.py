"""netCDF-4 files of mappings, and (from :mod:`~lateralline.io.snapshot_file`) of snapshot sets (through xarray and h5netcdf; nothing is pickled).

Every write goes through :func:`lateralline.io.files.write_netcdf` (rendered in memory, then one plain atomic write).
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelFileError
from ..estimation import MAPPINGS, pod_fingerprint
from .files import write_netcdf
from .snapshot_file import load_snapshots, save_snapshots, snapshots_dataset

__all__ = ["snapshots_dataset", "save_snapshots", "load_snapshots", "save_mapping", "load_mapping"]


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
