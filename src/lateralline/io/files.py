"""Outputs as units: the one atomic file write, output directories replaced whole, and the guards that protect inputs.

Rules (every command follows them; ``docs/bad-input.md`` shows them at work):

* A file is written to a hidden temporary sibling, flushed to disk and
  renamed over its name at the end (:func:`atomic_write`): a reader sees
  the old file or the whole new one, never a part.  File formats that write
  through a library (netCDF/HDF5, PNG) are rendered in memory first, so a
  full disk is an ordinary ``OSError`` of the final write (HDF5 left to hit
  a full disk itself crashes the interpreter at exit).
* An output directory is a unit too (:func:`output_directory`): the
  command writes everything into a temporary sibling directory and, once
  all is written, swaps it in for the old one.  After an interruption or a
  failure the directory holds the previous result or nothing, never a mix;
  debris a killed run (``SIGKILL``) leaves behind is removed, and a previous
  result it had moved aside is put back, by the next run.
* No output may be, or contain, one of the command's inputs
  (:func:`check_not_input`), and an existing file or directory that is not
  the command's own kind of output is only replaced with ``--force``.
"""

from __future__ import annotations

import json
import os
import shutil
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError

__all__ = ["atomic_write", "write_text", "write_bytes", "write_netcdf", "write_json", "write_npz", "check_not_input", "check_output_file", "output_directory", "MARKER"]

#: The file that marks a directory as the output of a lateralline command (its kind inside).
MARKER = ".lateralline-output.json"


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _sweep(path: Path):
    """Remove the temporaries that dead runs left beside ``path``; put back a result one of them had moved aside."""
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        return
    prefix = f".{path.name}."
    for entry in parent.iterdir():
        name = entry.name
        if not name.startswith(prefix):
            continue
        pid, _, suffix = name[len(prefix):].partition(".")
        if suffix not in ("part", "tmp", "old") or not pid.isdigit() or _alive(int(pid)):
            continue
        if suffix == "old" and not path.exists():
            os.replace(entry, path)  # killed between its two renames: the previous result comes back
        elif entry.is_dir() and not entry.is_symlink():
            shutil.rmtree(entry, ignore_errors=True)
        else:
            entry.unlink(missing_ok=True)


def _through_link(path: Path) -> Path:
    """The file or directory a symbolic link names (followed to the end), so that a linked output stays a link."""
    return Path(os.path.realpath(path)) if path.is_symlink() else path


def _fsync_dir(directory: Path):
    try:
        fd = os.open(directory, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write(path, writer):
    """Write ``path`` through ``writer(tmp_path)`` so that readers see the old file or the whole new one.

    The temporary file lies next to ``path`` (same directory, so the final
    ``os.replace`` is an atomic rename on the same file system) under a
    hidden name unique to this process; it is flushed to disk before the
    rename and removed if ``writer`` fails or the run is interrupted.  A
    symbolic link ``path`` stays a link: the file it points to is replaced.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to (re)write.
    writer : callable
        Called once as ``writer(tmp)`` with a :class:`pathlib.Path` to write the
        whole content to.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    OSError
        As the writer or the file system raise it, naming ``path`` (not the temporary).
    """
    path = _through_link(Path(path))
    _sweep(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        writer(tmp)
        with open(tmp, "rb+") as f:
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror or str(exc), str(path)) from None
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_bytes(path, data):
    """Write bytes atomically with :func:`atomic_write`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    data : bytes or memoryview
        Its whole content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write(path, lambda p: p.write_bytes(bytes(data)))


def write_netcdf(path, dataset):
    """Write an :class:`xarray.Dataset` as netCDF-4 (h5netcdf), rendered in memory first, atomically.

    HDF5 never meets the disk itself: on a full disk it leaves its objects in
    a state that crashes the interpreter at exit (a segmentation fault);
    here the only write is the plain one of :func:`write_bytes`.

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


def write_text(path, text):
    """Write text (UTF-8) atomically with :func:`atomic_write`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    text : str
        Its whole content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_bytes(path, text.encode("utf-8"))


def _json_default(o):
    import numpy as np

    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_json(path, obj, indent=1):
    """Write JSON atomically with :func:`atomic_write` (numpy scalars and arrays, paths converted).

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    obj : object
        JSON-serialisable content.
    indent : int or None
        Indentation of the JSON text.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return write_text(path, json.dumps(obj, indent=indent, default=_json_default, allow_nan=True) + "\n")


def write_npz(path, **arrays):
    """Write a compressed ``.npz`` atomically; object arrays are refused (it must load with ``allow_pickle=False``).

    Parameters
    ----------
    path : str or pathlib.Path
        The file (its name is kept as given, no ``.npz`` appended).
    **arrays : numpy.ndarray
        Named arrays.

    Returns
    -------
    pathlib.Path
        ``path``, holding the arrays under their keyword names.

    Raises
    ------
    TypeError
        If an array has dtype object.
    """
    import numpy as np

    for k, v in arrays.items():
        if np.asarray(v).dtype == object:
            raise TypeError(f"array {k!r} has dtype object; refusing to write a pickled array")

    def writer(tmp):
        with open(tmp, "wb") as fh:
            np.savez_compressed(fh, **arrays)

    return atomic_write(path, writer)


def _resolved(p):
    return Path(os.path.abspath(os.path.expanduser(str(p)))).resolve()


def check_not_input(output, inputs, option="--out"):
    """Refuse an output path that is one of the inputs or a directory holding one.

    Parameters
    ----------
    output : str or pathlib.Path
        The file or directory the command would (re)write.
    inputs : iterable of (str, str or pathlib.Path)
        ``(what, path)`` of each input file (``("the model file", "m.nc")``);
        names that are not existing paths are ignored.
    option : str
        The option that gave ``output``, for the message.

    Raises
    ------
    ConfigError
        ``"--out 'x' is the scenario file ..."`` or ``"... contains ..."``.
    """
    out = _resolved(output)
    for what, path in inputs:
        if not path or not Path(path).exists():
            continue
        src = _resolved(path)
        if src == out:
            raise ConfigError(f"{option} {str(output)!r} is {what}: writing it would destroy the input; choose another path")
        if out in src.parents:
            raise ConfigError(f"{option} {str(output)!r} contains {what} {str(path)!r}, which replacing the directory "
                              "would delete; choose another directory")
    if out in Path.cwd().resolve().parents or out == Path.cwd().resolve():
        raise ConfigError(f"{option} {str(output)!r} contains the working directory; choose a new or dedicated directory")


def check_output_file(path, is_own, what, force=False, option="--out", inputs=()):
    """Check a file output before the work starts: not an input, not a directory, not a foreign file unless forced.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to write.
    is_own : callable
        ``is_own(path)`` is True for an existing file of the command's own kind.
    what : str
        The kind, for the message (``"a lateralline model file"``).
    force : bool
        Replace a file of another kind.
    option : str
        The option that gave ``path``.
    inputs : iterable of (str, path)
        As :func:`check_not_input`.

    Raises
    ------
    ConfigError
        One line naming the path and the reason.
    """
    path = Path(path)
    check_not_input(path, inputs, option)
    if path.is_dir():
        raise ConfigError(f"{option} {str(path)!r} is a directory; give a file name, e.g. {str(path / 'model.nc')!r}")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.is_dir():
        raise ConfigError(f"{option} {str(path)!r}: directory {str(parent)!r} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise ConfigError(f"{option} {str(path)!r}: directory {str(parent)!r} is not writable")
    if path.exists() and not force and not is_own(path):
        raise ConfigError(f"{option} {str(path)!r} exists and is not {what}; use --force to replace it")


def _marker_kind(directory: Path):
    try:
        return json.loads((directory / MARKER).read_text(encoding="utf-8")).get("kind")
    except (OSError, ValueError, AttributeError):
        return None


@contextmanager
def output_directory(out, kind, inputs=(), force=False, option="--out"):
    """A temporary directory to write a command's whole output into, swapped in for ``out`` at the end.

    Parameters
    ----------
    out : str or pathlib.Path or None
        The output directory (None: no output; the context yields None).
    kind : str
        The command (``"estimate"``); stored in the directory's :data:`MARKER`.
    inputs : iterable of (str, path)
        The command's input files (:func:`check_not_input`).
    force : bool
        Replace an existing directory that is not this command's output.
    option : str
        The option that gave ``out``.

    Yields
    ------
    pathlib.Path or None
        The temporary directory; when the block ends without an exception it
        replaces ``out`` (the previous ``out`` is removed; a symbolic link is
        kept and the directory it points to replaced), otherwise it is
        removed and ``out`` is left as it was.

    Raises
    ------
    ConfigError
        If ``out`` is an input or holds one, is a file, or is a foreign
        non-empty directory without ``force``; all checked before the work.
    """
    if out is None:
        yield None
        return
    out = Path(out)
    check_not_input(out, inputs, option)
    out = _through_link(out)  # a linked --out stays a link: the directory it points to is replaced
    _sweep(out)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{option} {str(out)!r} exists and is not a directory")
    if out.is_dir() and any(out.iterdir()) and not force and _marker_kind(out) != kind:
        found = _marker_kind(out)
        what = f"the output of `lateralline {found}`" if found else "not the output of a lateralline command"
        raise ConfigError(f"{option} {str(out)!r} is {what}; use --force to replace it, or choose another directory")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        parent.mkdir(parents=True, exist_ok=True)
    tmp = parent / f".{out.name}.{os.getpid()}.tmp"
    old = parent / f".{out.name}.{os.getpid()}.old"
    try:
        tmp.mkdir()
    except OSError as exc:
        raise OSError(exc.errno, exc.strerror, str(out)) from None
    try:
        try:
            yield tmp
        except OSError as exc:  # name the output directory, not its temporary stand-in
            name = str(exc.filename).replace(str(tmp), str(out)) if exc.filename else None
            raise OSError(exc.errno, exc.strerror or str(exc), name) from None
        write_text(tmp / MARKER, json.dumps({"kind": kind}) + "\n")
        if out.exists():
            os.replace(out, old)
        os.replace(tmp, out)
        _fsync_dir(parent)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
        if old.exists() and not out.exists():
            os.replace(old, out)  # the swap failed half-way: the previous result comes back
        elif old.exists():  # the new result is in place (also when interrupted right after the swap)
            shutil.rmtree(old, ignore_errors=True)
