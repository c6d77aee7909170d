"""What the readers share: a snapshot set from arrays read from a file, every problem one line naming the file, and their docs."""

from __future__ import annotations

import inspect
import textwrap

import numpy as np

from .._docstrings import append
from ..errors import ConfigError, ModelFileError
from ..flow.snapshots import SnapshotSet

__all__ = ["snapshot_set", "reads_file"]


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
