"""The live sample stream: CSV lines ``t, p1, ..., pN`` (time [s], gauge pressures [Pa]), read from Python or the CLI.

Rules (documented in ``lateralline track --help``):

* Files and standard input are read the same way: as bytes, decoded line by
  line as UTF-8 (a byte that is not UTF-8 stops with an error naming the
  line and column); a UTF-8 byte-order mark at the start is dropped; ``\\r\\n``
  line ends are accepted.
* Blank lines and lines starting with ``#`` are skipped.
* The first other line is a *header* if one of its fields is not a number;
  it must have the sample's number of fields, and it is the only header: a
  field that is not a number on any later line is an error naming the line
  and the field (so a label column is reported, not silently skipped).
* A field may be quoted (``"1.25"`` or ``'1.25'``); empty fields and ``nan``
  are missing readings.
* A line with the wrong number of fields or a missing time stops with a
  :class:`StreamError` naming the line.
"""

from __future__ import annotations

import sys

import numpy as np

from ..errors import StreamError

__all__ = ["parse_sample", "read_samples", "stream_lines"]

_BOM = "\ufeff"


def _unquote(field):
    f = field.strip()
    if len(f) >= 2 and f[0] == f[-1] and f[0] in "\"'":
        return f[1:-1].strip()
    return f


def _number(text):
    try:
        return float(text) if text else np.nan
    except ValueError:
        return None


def _decode(line, lineno):
    if isinstance(line, str):
        return line
    try:
        return line.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise StreamError(
            f"line {lineno}, column {exc.start + 1}: byte 0x{line[exc.start]:02x} is not UTF-8 text (save the file as UTF-8)"
        ) from None


def parse_sample(line, lineno, n_sensors):
    """``(t, pressures)`` of one CSV line.

    Parameters
    ----------
    line : str or bytes
        One line of the stream (bytes are decoded as UTF-8).
    lineno : int
        Its 1-based number, for messages.
    n_sensors : int
        Number of pressures N the model expects.

    Returns
    -------
    tuple or None or str
        ``(t [s], pressures [Pa] of shape (N,), NaN missing)``; None for a
        blank or comment line; ``"header"`` if a field is not a number (the
        caller decides whether a header may stand there).

    Raises
    ------
    StreamError
        For undecodable bytes, the wrong number of fields or a missing time.
    """
    text = _decode(line, lineno).strip()
    if lineno == 1 and text.startswith(_BOM):
        text = text[len(_BOM):].strip()
    if not text or text.startswith("#"):
        return None
    fields = [_unquote(f) for f in text.split(",")]
    if len(fields) != n_sensors + 1:
        raise StreamError(
            f"line {lineno}: {len(fields)} fields, but the model has {n_sensors} sensors, so each line must be "
            f"t, p1, ..., p{n_sensors} ({n_sensors + 1} fields)"
        )
    values = [_number(f) for f in fields]
    if any(v is None for v in values):
        return "header"
    if not np.isfinite(values[0]):
        raise StreamError(f"line {lineno}: the time (field 1) is missing" if not fields[0] else
                          f"line {lineno}: the time (field 1) {fields[0]!r} is not a finite number")
    return values[0], np.array(values[1:], dtype=float)


def read_samples(lines, n_sensors):
    """Samples of a stream, in order, as they arrive.

    Parameters
    ----------
    lines : iterable of str or bytes
        The stream's lines (:func:`stream_lines`, a list...).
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
        As :func:`parse_sample`, and for a field that is not a number on any
        line but the first content line.
    """
    first = True
    for lineno, line in enumerate(lines, start=1):
        sample = parse_sample(line, lineno, n_sensors)
        if sample is None:
            continue
        if isinstance(sample, str):
            if first:
                first = False
                continue
            text = _decode(line, lineno).strip().lstrip(_BOM)
            for k, f in enumerate(text.split(",")):
                if _number(_unquote(f)) is None:
                    raise StreamError(f"line {lineno}, field {k + 1}: {_unquote(f)!r} is not a number "
                                      "(only the first line may be a header)")
        first = False
        yield (lineno, *sample)


def stream_lines(name):
    """The lines of ``--input``, as bytes: a file, or standard input for ``"-"``.

    Parameters
    ----------
    name : str
        A file name or ``"-"``.

    Yields
    ------
    bytes
        One line each, as read (decoded by :func:`parse_sample`).

    Raises
    ------
    StreamError
        If standard input is closed.
    OSError
        If the file cannot be opened or read.
    """
    if name == "-":
        stdin = sys.stdin
        if stdin is None or getattr(stdin, "closed", False):
            raise StreamError("standard input is closed; give --input FILE")
        buffer = getattr(stdin, "buffer", None)
        if buffer is None:
            for line in iter(stdin.readline, ""):
                yield line
            return
        yield from iter(buffer.readline, b"")
        return
    with open(name, "rb") as f:
        yield from iter(f.readline, b"")
