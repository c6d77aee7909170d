"""The live sample stream: CSV lines ``t, p1, ..., pN`` (time [s], gauge pressures [Pa]), read from Python or the CLI.

Rules (documented in ``lateralline track --help``): blank lines and lines
starting with ``#`` are skipped; a header line before the first sample (its
first field is not a number) is skipped; empty fields and ``nan`` are
missing readings; a line with the wrong number of fields, a field that is
not a number, or a missing time stops with a :class:`StreamError` naming the
line and field.
"""

from __future__ import annotations

import numpy as np

from ..errors import StreamError

__all__ = ["parse_sample", "read_samples"]


def parse_sample(line, lineno, n_sensors):
    """``(t, pressures)`` of one CSV line.

    Parameters
    ----------
    line : str
        One line of the stream.
    lineno : int
        Its 1-based number, for messages.
    n_sensors : int
        Number of pressures N the model expects.

    Returns
    -------
    tuple or None or str
        ``(t [s], pressures [Pa] of shape (N,), NaN missing)``; None for a
        blank or comment line; ``"header"`` if the first field is not a number.

    Raises
    ------
    StreamError
        For the wrong number of fields, a missing time or a field that is not a number.
    """
    text = line.strip()
    if not text or text.startswith("#"):
        return None
    fields = [f.strip() for f in text.split(",")]
    if len(fields) != n_sensors + 1:
        raise StreamError(
            f"line {lineno}: {len(fields)} fields, but the model has {n_sensors} sensors, so each line must be "
            f"t, p1, ..., p{n_sensors} ({n_sensors + 1} fields)"
        )
    try:
        t = float(fields[0]) if fields[0] else np.nan
    except ValueError:
        return "header"
    if not np.isfinite(t):
        raise StreamError(f"line {lineno}: the time (field 1) is missing")
    values = np.empty(n_sensors)
    for k, f in enumerate(fields[1:]):
        try:
            values[k] = float(f) if f else np.nan
        except ValueError:
            raise StreamError(f"line {lineno}, field {k + 2}: {f!r} is not a number") from None
    return t, values


def read_samples(lines, n_sensors):
    """Samples of a stream, in order, as they arrive.

    Parameters
    ----------
    lines : iterable of str
        The stream's lines (a file, ``sys.stdin``, a list).
    n_sensors : int
        Number of pressures N per sample.

    Yields
    ------
    lineno : int
        1-based line number of the sample.
    t : float
        Sample time [s].
    pressures : numpy.ndarray, shape (N,)
        Gauge pressures [Pa], NaN where missing.

    Raises
    ------
    StreamError
        As :func:`parse_sample`, and for a header line after the first sample.
    """
    seen = False
    for lineno, line in enumerate(lines, start=1):
        sample = parse_sample(line, lineno, n_sensors)
        if sample is None or (sample == "header" and not seen):
            continue
        if sample == "header":
            raise StreamError(f"line {lineno}, field 1: {line.split(',')[0].strip()!r} is not a number")
        seen = True
        yield (lineno, *sample)
