"""The data command: ``lateralline import`` (snapshots from CFD and PIV files into our netCDF layout)."""

from __future__ import annotations

from pathlib import Path

import typer

from ..errors import ConfigError
from ..io.files import check_output_file
from .app import ForceOpt, _friendly, _progress, app

__all__ = []


@app.command("import")
@_friendly
def import_(
    source: list[str] = typer.Argument(..., help="A file, a directory of files, a glob pattern, an OpenFOAM case, or several files."),
    out: Path = typer.Option(..., "--out", help="The netCDF file to write (our layout, docs/snapshot-format.md)."),
    format: str | None = typer.Option(None, "--format", help="netcdf, mat, npz, csv, vtk or openfoam (default: from the files)."),
    parameters: Path | None = typer.Option(None, "--parameters", help="CSV side table: file, speed, alpha_deg (or alpha), time."),
    pattern: str | None = typer.Option(None, "--pattern", help="File-name regex with groups speed, alpha_deg, alpha, time."),
    patch: str | None = typer.Option(None, "--patch", help="OpenFOAM: the wall patch of the surface data (default body)."),
    density: float | None = typer.Option(None, "--density", help="Converts a kinematic pressure to Pa [kg/m^3] (OpenFOAM: default 1000)."),
    float32: bool = typer.Option(False, "--float32", help="Store the fields in single precision."),
    force: ForceOpt = False,
):
    """Convert CFD or PIV snapshots into a lateralline snapshot file, file by file (never all in memory)."""
    from ..io.readers import import_snapshots, source_files

    if out.suffix.lower() not in (".nc", ".nc4"):
        raise ConfigError(f"--out {str(out)!r} must be a netCDF file (*.nc)")
    src = source[0] if len(source) == 1 else source
    fmt, files = source_files(src, format)
    inputs = [("an input file", f) for f in (files if isinstance(files, (list, tuple)) else [files])]
    inputs += [("the --parameters file", parameters)] + [("an input", s) for s in source]
    check_output_file(out, _is_snapshot_file, "a lateralline snapshot file", force, "--out", inputs)
    options = {}
    if patch is not None:
        if fmt != "openfoam":
            raise ConfigError("--patch is for OpenFOAM cases")
        options["patch"] = patch
    if density is not None:
        if fmt not in ("openfoam", "vtk"):
            raise ConfigError("--density is for OpenFOAM cases and VTK files")
        options["density"] = density
    n = import_snapshots(src, out, format=fmt, parameters=parameters, pattern=pattern, dtype="float32" if float32 else "float64",
                         progress=_progress("reading", unit="file"), **options)
    typer.echo(f"wrote {n} snapshots ({fmt}) to {out}")


def _is_snapshot_file(path):
    """True for an HDF5 file of our snapshot layout (a file ``import --out`` may replace)."""
    import h5py

    try:
        with h5py.File(path, "r") as f:
            kind = f.attrs.get("lateralline_kind")
    except Exception:  # not HDF5, unreadable
        return False
    return (kind.decode() if isinstance(kind, bytes) else str(kind)) == "SnapshotSet"
