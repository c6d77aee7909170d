"""Snapshot sets from the formats people have: one entry point that recognises the format.

:func:`read_snapshots` returns one :class:`~lateralline.flow.SnapshotSet`;
:func:`import_snapshots` streams any source into our netCDF layout file by
file (``lateralline import``).  Formats (``format=``, or recognised from the
path):

``netcdf``   our layout (docs/snapshot-format.md), ``*.nc``
``mat``      MATLAB ``*.mat``, v5 (scipy.io) and v7.3 (h5py)
``npz``      numpy ``*.npz`` (never with pickle)
``csv``      PIV vector files ``*.csv``, ``*.tsv``, ``*.txt``, ``*.dat``: one per snapshot
``vtk``      ``*.vtu``, ``*.vtk`` (meshio), e.g. from ``foamToVTK``: one per snapshot
``openfoam`` a case directory (foamlib): each time directory a snapshot

Files of one snapshot each take their flow parameters from a side table
(``parameters=`` a CSV with a ``file`` column and ``speed``, ``alpha_deg``
or ``alpha``, ``time`` columns) or a file-name pattern (``pattern=`` a
regular expression with groups named ``speed``, ``alpha_deg``, ``alpha``,
``time``).  Every problem is one :class:`~lateralline.errors.ModelFileError`
line that names the file.
"""

from __future__ import annotations

import csv
import glob
import re
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..flow.snapshots import SnapshotSet
from .checked import reading, reads_file, snapshot_set, validate_snapshots
from .snapshot_file import load_snapshots, write_snapshot_stream

__all__ = ["FORMATS", "detect_format", "source_files", "iter_snapshots", "read_snapshots", "import_snapshots", "FileParameters",
           "snapshot_set", "concatenate", "read_library"]

#: Format names and the file suffixes they are recognised by.
FORMATS = {
    "netcdf": (".nc", ".nc4", ".netcdf"),
    "mat": (".mat",),
    "npz": (".npz",),
    "csv": (".csv", ".tsv", ".txt", ".dat"),
    "vtk": (".vtu", ".vtk"),
    "openfoam": (),
}
#: Formats with one snapshot per file (their parameters come from a side table or the file names).
PER_FILE = ("csv", "vtk")


def _is_foam_case(path):
    return path.is_dir() and ((path / "constant" / "polyMesh").is_dir() or (path / "system" / "controlDict").is_file())


def detect_format(path):
    """The format of a file or directory from its suffix or structure.

    Parameters
    ----------
    path : str or pathlib.Path
        A file, a directory of files, or an OpenFOAM case directory.

    Returns
    -------
    str
        A key of :data:`FORMATS`.

    Raises
    ------
    ModelFileError
        If the format is not recognised.
    """
    path = Path(path)
    if _is_foam_case(path):
        return "openfoam"
    if path.is_dir():
        kinds = {detect_format(f) for f in path.iterdir() if f.is_file() and f.suffix.lower() in _SUFFIXES}
        if len(kinds) == 1:
            return kinds.pop()
        raise ModelFileError(f"{str(path)!r}: cannot tell the format of the directory (found {sorted(kinds) or 'no known files'}); give --format")
    suffix = path.suffix.lower()
    for name, suffixes in FORMATS.items():
        if suffix in suffixes:
            return name
    raise ModelFileError(
        f"{str(path)!r}: unknown snapshot format {suffix or '(no suffix)'!r}; known: "
        + ", ".join(f"{n} ({' '.join(s) or 'case directory'})" for n, s in FORMATS.items())
    )


_SUFFIXES = {s for suffixes in FORMATS.values() for s in suffixes}


def _natural(path):
    return [int(t) if t.isdigit() else t for t in re.split(r"(\d+)", Path(path).name)]


def source_files(source, format=None):
    """The files (or case directories) of a source, in natural order of their names.

    Parameters
    ----------
    source : str, pathlib.Path or sequence of them
        A file, a directory of files of one format, a glob pattern, an
        OpenFOAM case, or a list of any of these.
    format : str, optional
        A key of :data:`FORMATS`; recognised from the files if None.

    Returns
    -------
    format : str
    files : list of pathlib.Path

    Raises
    ------
    ModelFileError
        If nothing matches, a file is missing or formats are mixed.
    """
    items = [source] if isinstance(source, (str, Path)) else list(source)
    files = []
    for item in items:
        path = Path(item)
        if path.is_dir() and not _is_foam_case(path) and format != "openfoam":
            found = sorted((f for f in path.iterdir() if f.is_file() and f.suffix.lower() in _SUFFIXES), key=_natural)
            if format is not None:
                found = [f for f in found if f.suffix.lower() in FORMATS[format]]
            if not found:
                raise ModelFileError(f"{str(path)!r}: no snapshot files in the directory")
            files += found
        elif path.exists():
            files.append(path)
        elif any(c in str(item) for c in "*?["):
            found = sorted((Path(f) for f in glob.glob(str(item))), key=_natural)
            if not found:
                raise ModelFileError(f"{str(item)!r}: no file matches the pattern")
            files += found
        else:
            raise ModelFileError(f"{str(item)!r}: no such file or directory")
    if format is None:
        kinds = {detect_format(f) for f in files}
        if len(kinds) > 1:
            raise ModelFileError(f"{str(source)!r}: files of several formats ({', '.join(sorted(kinds))}); give one format")
        format = kinds.pop()
    elif format not in FORMATS:
        raise ConfigError(f"unknown format {format!r}; use one of {', '.join(FORMATS)}")
    return format, files


class FileParameters:
    """Flow parameters of one-snapshot files from a side table or a file-name pattern.

    Parameters
    ----------
    table : str or pathlib.Path, optional
        CSV (or TSV) with a column ``file`` (file name, with or without its
        directory) and any of ``speed`` [m/s], ``alpha_deg`` [deg], ``alpha``
        [rad], ``time`` [s].
    pattern : str, optional
        Regular expression searched in each file name, with named groups among
        ``speed``, ``alpha_deg``, ``alpha``, ``time``, e.g.
        ``r"Q(?P<speed>[0-9.]+)_a(?P<alpha_deg>-?[0-9.]+)"``.
    """

    KEYS = ("speed", "alpha_deg", "alpha", "time")

    def __init__(self, table=None, pattern=None):
        if table is not None and pattern is not None:
            raise ConfigError("give the flow parameters by a side table or by a file-name pattern, not both")
        self.rows = None
        self.pattern = None
        if table is not None:
            self.rows = self._read_table(Path(table))
        if pattern is not None:
            try:
                self.pattern = re.compile(pattern)
            except re.error as exc:
                raise ConfigError(f"file-name pattern {pattern!r} is not a regular expression: {exc}") from None
            unknown = set(self.pattern.groupindex) - set(self.KEYS)
            if unknown or not self.pattern.groupindex:
                raise ConfigError(f"file-name pattern {pattern!r} needs groups named among {self.KEYS}, got {sorted(self.pattern.groupindex)}")

    def _read_table(self, path):
        try:
            text = path.read_text(encoding="utf-8-sig")
        except OSError as exc:
            raise ModelFileError(f"parameter table {str(path)!r}: {exc.strerror or exc}") from None
        except UnicodeDecodeError:
            raise ModelFileError(f"parameter table {str(path)!r} is not UTF-8 text (a CSV of file, speed, alpha_deg)") from None
        if not text.strip():
            raise ModelFileError(f"parameter table {str(path)!r} is empty (a CSV of file, speed, alpha_deg)")
        dialect = csv.excel_tab if "\t" in text.splitlines()[0] else csv.excel
        reader = csv.DictReader(text.splitlines(), dialect=dialect)
        fields = [f.strip() for f in (reader.fieldnames or [])]
        if "file" not in fields or not set(fields) & set(self.KEYS):
            raise ModelFileError(f"parameter table {str(path)!r} needs a 'file' column and one of {self.KEYS}; found {fields}")
        rows = {}
        for n, row in enumerate(reader, start=2):
            row = {k.strip(): (v or "").strip() for k, v in row.items() if k}
            try:
                rows[Path(row["file"]).name] = {k: float(row[k]) for k in self.KEYS if k in row}
            except ValueError:
                raise ModelFileError(f"parameter table {str(path)!r} line {n}: not a number in {row}") from None
        return rows

    def __call__(self, path):
        """``dict`` of ``speed``, ``alpha`` [rad], ``times`` (each shape (1,)) for one file, possibly empty."""
        path = Path(path)
        if self.rows is not None:
            if path.name not in self.rows:
                raise ModelFileError(f"{str(path)!r} is not in the parameter table")
            values = self.rows[path.name]
        elif self.pattern is not None:
            match = self.pattern.search(path.name)
            if match is None:
                raise ModelFileError(f"{str(path)!r}: the file name does not match the pattern {self.pattern.pattern!r}")
            try:
                values = {k: float(v) for k, v in match.groupdict().items() if v is not None}
            except ValueError:
                raise ModelFileError(f"{str(path)!r}: the pattern's groups are not numbers: {match.groupdict()}") from None
        else:
            return {}
        out = {}
        if "alpha_deg" in values:
            values["alpha"] = np.radians(values["alpha_deg"])
        if "speed" in values or "alpha" in values:
            if not ("speed" in values and "alpha" in values):
                raise ModelFileError(f"{str(path)!r}: the flow parameters need both speed and alpha")
            out["speed"], out["alpha"] = np.array([values["speed"]]), np.array([values["alpha"]])
        if "time" in values:
            out["times"] = np.array([values["time"]])
        return out


def _reader(format):
    if format == "netcdf":
        return lambda path, **_: load_snapshots(path)
    if format in ("mat", "npz"):
        from .arrays import read_array_file

        return read_array_file
    if format == "csv":
        from .tables import read_vector_file

        return read_vector_file
    if format == "vtk":
        from .vtk import read_vtk

        return read_vtk
    from .openfoam import iter_case

    return iter_case


def iter_snapshots(source, format=None, parameters=None, pattern=None, **options):
    """The snapshot sets of a source, one file (or time directory) at a time.

    Parameters
    ----------
    source : str, pathlib.Path or sequence of them
        See :func:`source_files`.
    format : str, optional
        A key of :data:`FORMATS` (recognised if None).
    parameters : str or pathlib.Path, optional
        Side table of flow parameters (:class:`FileParameters`), for one-snapshot files.
    pattern : str, optional
        File-name pattern of flow parameters (:class:`FileParameters`).
    **options
        Passed to the format's reader (e.g. ``names`` for ``mat``/``npz``,
        ``columns`` for ``csv``, ``patch`` and ``density`` for ``openfoam``).

    Returns
    -------
    count : int
        Number of items (files, or time directories of a case).
    items : iterator of (str, SnapshotSet)
        ``(where, set)``, read lazily.
    """
    format, files = source_files(source, format)
    density = options.get("density")
    if density is not None and not (isinstance(density, (int, float)) and np.isfinite(density) and density > 0):
        raise ConfigError(f"--density {density!r} must be a positive number of kg/m^3 (water: 1000)")
    with reading(parameters if parameters is not None else "the file-name pattern"):
        params = FileParameters(parameters, pattern)
    reader = _reader(format)
    if format == "openfoam":
        if len(files) != 1:
            raise ModelFileError(f"give one OpenFOAM case directory, got {len(files)}")
        with reading(files[0]):
            count, case_items = reader(files[0], **options)
        return count, _guarded(case_items, str(files[0]))
    if format not in PER_FILE and (parameters is not None or pattern is not None):
        raise ConfigError(f"the {format} format stores its own flow parameters; --parameters and --pattern are for one-snapshot files")

    def items():
        for f in files:
            with reading(f):
                extra = params(f) if format in PER_FILE else {}
                s = reader(f, extra=extra, **options) if format in PER_FILE else reader(f, **options)
            yield str(f), validate_snapshots(s, f)

    return len(files), items()


def _guarded(items, where):
    """The items of a lazy reader, each read inside the one handler and validated."""
    it = iter(items)
    while True:
        with reading(where):
            try:
                name, s = next(it)
            except StopIteration:
                return
        yield name, validate_snapshots(s, name)


def concatenate(sets, where="input"):
    """One snapshot set from several with the same points, in order.

    Parameters
    ----------
    sets : sequence of SnapshotSet
        At least one; the points, weights and probes of the first are kept.
    where : str
        Named in errors.

    Returns
    -------
    SnapshotSet
    """
    sets = list(sets)
    if len(sets) == 1:
        return sets[0]
    first = sets[0]
    out = {}
    for name in ("u", "v", "p", "speed", "alpha", "times", "probe_u", "probe_v", "probe_p"):
        have = [getattr(s, name) is not None for s in sets]
        if any(have) and not all(have):
            raise ModelFileError(f"{where}: {name!r} is in some snapshots and not in others")
        if all(have):
            out[name] = np.concatenate([getattr(s, name) for s in sets], axis=0)
    grid = {"x": first.x, "y": first.y, "mask": first.mask} if first.is_structured else {"field_points": first.field_points}
    return snapshot_set(where, **out, **grid, weights=first.weights, probe_theta=first.probe_theta, probe_z=first.probe_z,
                        probe_arc=first.probe_arc, attrs=dict(first.attrs))


@reads_file("If a file is missing, malformed or inconsistent with the others (one line naming it).")
def read_snapshots(path_or_paths, format=None, parameters=None, pattern=None, **options):
    """Read snapshots from any supported format into one :class:`SnapshotSet`.

    Parameters
    ----------
    path_or_paths : str, pathlib.Path or sequence of them
        A file, a directory of one-snapshot files, a glob pattern, an
        OpenFOAM case directory, or a list of files.
    format : str, optional
        A key of :data:`FORMATS`; recognised from the path if None.
    parameters, pattern : optional
        Flow parameters of one-snapshot files (:class:`FileParameters`).
    **options
        Passed to the format's reader.
    """
    _, items = iter_snapshots(path_or_paths, format, parameters, pattern, **options)
    sets = []
    for where, s in items:
        if sets and s.n_points != sets[0].n_points:
            raise ModelFileError(f"{where}: {s.n_points} field points, the first file has {sets[0].n_points}")
        sets.append(s)
    if not sets:
        raise ModelFileError(f"{path_or_paths!r}: no snapshots")
    return concatenate(sets, str(path_or_paths))


def import_snapshots(source, out, format=None, parameters=None, pattern=None, dtype="float64", progress=None, **options):
    """Convert a source into our netCDF layout, file by file (never all in memory), atomically.

    Parameters
    ----------
    source : str, pathlib.Path or sequence of them
        As for :func:`read_snapshots`.
    out : str or pathlib.Path
        The netCDF file to write; nothing is left there if any input fails.
    format : str, optional
        A key of :data:`FORMATS`.
    parameters, pattern : optional
        Flow parameters of one-snapshot files.
    dtype : str
        Storage type of the fields (``"float64"`` or ``"float32"``).
    progress : callable, optional
        ``progress(k, n)`` after each of the n items.
    **options
        Passed to the format's reader.

    Returns
    -------
    int
        Snapshots written.
    """
    count, items = iter_snapshots(source, format, parameters, pattern, **options)

    def tracked():
        for k, item in enumerate(items, start=1):
            yield item
            if progress is not None:
                progress(k, count)

    return write_snapshot_stream(out, tracked(), dtype)


@reads_file("""
    If the file is unreadable, or its snapshots have no flow parameters
    (speed, alpha: the mapping is trained on them) or no field grid (a
    model file stores the field on a grid).
""")
def read_library(path, viscous_scattered=False) -> SnapshotSet:
    """A snapshot library read from a file (``library.file``) through :func:`read_snapshots`.

    Parameters
    ----------
    path : str or pathlib.Path
        Our netCDF layout or any format ``lateralline import`` reads.
    viscous_scattered : bool
        Accept scattered points for viscous (no-slip) data, which the offline
        stage interpolates onto the scenario's field grid.
    """
    snaps = read_snapshots(path)
    if snaps.speed is None:
        raise ModelFileError(f"library.file {str(path)!r} has no flow parameters (speed, alpha) per snapshot; the mapping needs them")
    if not snaps.is_structured and not (viscous_scattered and snaps.attrs.get("no_slip")):
        raise ModelFileError(
            f"library.file {str(path)!r} has scattered points; the estimation studies and model files need a field grid "
            "(interpolate the snapshots onto a grid, or use the POD and sensor models directly)"
        )
    return snaps
