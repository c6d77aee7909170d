"""What the readers share: a snapshot set from arrays read from a file, every problem one line naming the file, and their docs."""

from __future__ import annotations

import inspect
import textwrap
import warnings
from contextlib import contextmanager
from dataclasses import fields

import numpy as np

from .._docstrings import append
from ..errors import ConfigError, LateralLineError, ModelFileError
from ..flow.snapshots import SnapshotSet

__all__ = ["snapshot_set", "reads_file", "reading", "validate_snapshots", "check_declared", "MAX_ALPHA_RAD", "READ_LIMIT_GB"]

#: the most a file may declare before it is read [GB] (the default of run.memory_limit_gb; a small file can declare more)
READ_LIMIT_GB = 4.0

#: largest |alpha| an imported snapshot may have [rad] (one turn: a larger value is not an angle, or in degrees)
MAX_ALPHA_RAD = 2 * np.pi


def reads_file(raises, returns="SnapshotSet"):
    """Decorator of the functions that read a file: ends their docstrings with the Returns and Raises sections they share.

    Parameters
    ----------
    raises : str
        When the function raises :class:`~lateralline.errors.ModelFileError`
        (a message of one line that names the file).
    returns : str
        The type it returns.

    Returns
    -------
    callable
        The decorator (:func:`lateralline._docstrings.append`).
    """
    return append(f"Returns\n-------\n{returns}\n\nRaises\n------\nModelFileError\n{textwrap.indent(inspect.cleandoc(raises), '    ')}")


@reads_file("On non-finite field values or inconsistent shapes.")
def snapshot_set(where, **arrays):
    """A :class:`SnapshotSet` from arrays read from a file, every problem reported as one line naming the file.

    Parameters
    ----------
    where : str
        The file, named in errors.
    **arrays
        Keyword arguments of :class:`SnapshotSet`; fields are checked to be finite.
    """
    for name in ("u", "v", "p", "speed", "alpha", "times", "weights", "probe_u", "probe_v", "probe_p"):
        value = arrays.get(name)
        if value is not None:
            value = np.asarray(value, dtype=float)
            bad = ~np.isfinite(value)
            if bad.any():
                raise ModelFileError(f"{where}: {int(bad.sum())} non-finite (NaN or inf) values in {name!r}")
    try:
        return SnapshotSet(**arrays)
    except (ModelFileError, ConfigError) as exc:
        raise ModelFileError(f"{where}: {exc}") from None


@contextmanager
def reading(where):
    """The one handler of every reader: any failure inside becomes one line naming the file; warnings wait for success.

    Parameters
    ----------
    where : str
        The file (or case) being read; named (escaped) in the error.

    Yields
    ------
    None
        Inside, the reader runs (lazy parsers must be forced inside it).
        Warnings raised inside are held back and re-issued only when the
        block succeeds, so that nothing is printed before an error line; a
        complex value cast to real (numpy's ComplexWarning) is an error.

    Raises
    ------
    ModelFileError
        For any exception of the reader other than the package's own
        (passed on as they are), a ``SystemExit`` of a library included;
        ``MemoryError`` as "too large".
    """
    name = repr(str(where))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        except LateralLineError:
            raise
        except MemoryError:
            raise ModelFileError(f"{name}: too large to read into memory (it declares more data than run.memory_limit_gb allows)") from None
        except (Exception, SystemExit) as exc:  # parsers raise many types; some libraries call sys.exit
            text = str(exc).strip()
            reason = f"{type(exc).__name__}: {text.splitlines()[0][:200]}" if text else type(exc).__name__
            raise ModelFileError(f"{name}: cannot be read ({reason})") from None
    for w in caught:
        if issubclass(w.category, np.exceptions.ComplexWarning):
            raise ModelFileError(f"{name}: complex values where real ones are expected (the imaginary part would be lost)")
    for w in caught:
        warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def validate_snapshots(s: SnapshotSet, where) -> SnapshotSet:
    """Refuse, in one line, a snapshot set that no flow can be: non-finite or complex numbers, bad speeds, angles, grids.

    Parameters
    ----------
    s : SnapshotSet
        As a reader returns it.
    where : str
        The file, named (escaped) in the error.

    Returns
    -------
    SnapshotSet
        ``s`` itself.

    Raises
    ------
    ModelFileError
        On a non-finite or complex value in any array (positions may be
        complex numbers ``x + iy``), a speed that is not positive, an angle
        beyond one turn (:data:`MAX_ALPHA_RAD`), grid coordinates that do not
        increase, no field points, a weight that is not positive, or a
        density that is not positive.
    """
    name = repr(str(where))
    for f in fields(s):
        value = getattr(s, f.name)
        if not isinstance(value, np.ndarray) or value.dtype.kind not in "fciub":
            continue
        if value.dtype.kind == "c" and f.name not in ("field_points", "probe_z"):
            raise ModelFileError(f"{name}: array {f.name!r} holds complex values; snapshot arrays are real")
        bad = ~np.isfinite(value) if value.dtype.kind in "fc" else np.zeros(value.shape, bool)
        if bad.any():
            raise ModelFileError(f"{name}: {int(bad.sum())} non-finite (NaN or inf) values in {f.name!r}")
    if s.n_points == 0:
        raise ModelFileError(f"{name}: no field points")
    if s.speed is not None and np.any(np.asarray(s.speed) <= 0):
        raise ModelFileError(f"{name}: speed {float(np.min(s.speed)):g} m/s; flow speeds must be positive")
    if s.alpha is not None and np.any(np.abs(s.alpha) > MAX_ALPHA_RAD):
        raise ModelFileError(f"{name}: alpha {float(np.max(np.abs(s.alpha))):g} rad is beyond one turn (angles in radians)")
    for axis in ("x", "y"):
        v = getattr(s, axis)
        if v is not None and v.size > 1 and np.any(np.diff(v) <= 0):
            raise ModelFileError(f"{name}: grid coordinates {axis!r} do not increase")
    if s.weights is not None and np.any(np.asarray(s.weights) <= 0):
        raise ModelFileError(f"{name}: point weights must be positive")
    rho = s.attrs.get("density_kg_m3") if isinstance(s.attrs, dict) else None
    if rho is not None and not (isinstance(rho, (int, float, np.number)) and np.isfinite(rho) and rho > 0):
        raise ModelFileError(f"{name}: density {rho!r} kg/m^3 must be a positive number")
    return s


def check_declared(where, nbytes, limit_gb=None):
    """Refuse a file whose arrays, as its header declares them, would not fit the memory budget, before reading them.

    Parameters
    ----------
    where : str
        The file, named (escaped) in the error.
    nbytes : float
        Bytes its arrays take once read (from the header's shapes and types).
    limit_gb : float, optional
        The budget [GB]; default :data:`READ_LIMIT_GB`.

    Raises
    ------
    ModelFileError
        Naming the estimate and the budget.
    """
    limit = READ_LIMIT_GB if limit_gb is None else float(limit_gb)
    if nbytes > limit * 1e9:
        raise ModelFileError(f"{str(where)!r}: its arrays declare {nbytes / 1e9:.3g} GB, over the read budget of {limit:g} GB "
                             "(run.memory_limit_gb's default); split the data or check the file")
