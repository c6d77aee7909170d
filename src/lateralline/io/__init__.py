"""Every file format lateralline reads or writes: atomic writes, snapshot sets (our netCDF layout, and readers of .mat, .npz, PIV tables, VTK, OpenFOAM), mappings, model files, result datasets, the sample stream."""

from .files import (
    atomic_write,
    check_not_input,
    check_output_file,
    output_directory,
    write_bytes,
    write_netcdf,
    write_text,
)
from .model_file import load_model, save_model
from .netcdf import load_mapping, save_mapping
from .readers import FORMATS, import_snapshots, read_snapshots
from .results import control_dataset, estimation_dataset, placement_dataset
from .snapshot_file import load_snapshots, save_snapshots, snapshots_dataset
from .store import open_snapshots_lazy, save_snapshot_bands
from .stream import parse_sample, read_samples
from .viscous import SHIPPED_LIBRARIES, library_path, read_truth_library

__all__ = [
    "atomic_write", "write_text", "write_bytes", "write_netcdf", "check_not_input", "check_output_file", "output_directory",
    "load_model", "save_model",
    "load_mapping", "load_snapshots", "save_mapping", "save_snapshots", "snapshots_dataset", "FORMATS", "read_snapshots", "import_snapshots",
    "control_dataset", "estimation_dataset", "placement_dataset", "parse_sample", "read_samples",
    "SHIPPED_LIBRARIES", "library_path", "read_truth_library",
    "open_snapshots_lazy", "save_snapshot_bands",
]
