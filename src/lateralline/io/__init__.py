"""Every file format lateralline reads or writes: atomic writes, netCDF snapshot sets and mappings, model files, result datasets, the sample stream."""

from .files import atomic_write, write_text
from .model_file import load_model, save_model
from .netcdf import load_mapping, load_snapshots, save_mapping, save_snapshots, snapshots_dataset
from .store import open_snapshots_lazy, save_snapshot_bands
from .results import control_dataset, estimation_dataset, placement_dataset
from .stream import parse_sample, read_samples

__all__ = [
    "atomic_write", "write_text", "load_model", "save_model",
    "load_mapping", "load_snapshots", "save_mapping", "save_snapshots", "snapshots_dataset",
    "control_dataset", "estimation_dataset", "placement_dataset", "parse_sample", "read_samples",
    "open_snapshots_lazy", "save_snapshot_bands",
]
