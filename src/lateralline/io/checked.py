"""A snapshot set from arrays read from a file, every problem one line naming the file (shared by the readers)."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..flow.snapshots import SnapshotSet

__all__ = ["snapshot_set"]


def snapshot_set(where, **arrays):
    """A :class:`SnapshotSet` from arrays read from a file, every problem reported as one line naming the file.

    Parameters
    ----------
    where : str
        The file, named in errors.
    **arrays
        Keyword arguments of :class:`SnapshotSet`; fields are checked to be finite.

    Returns
    -------
    SnapshotSet

    Raises
    ------
    ModelFileError
        On non-finite field values or inconsistent shapes.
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
