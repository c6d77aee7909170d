"""The live sample stream: one reader interface over CSV files, standard input, serial ports, UDP and ROS bags.

:func:`lateralline.io.inputs.open_stream` turns an ``--input`` URL into an iterator of
:class:`Sample` (a good sample) and :class:`Rejected` (a bad line or
message, with the reason; the caller stops or warns and goes on).  Errors
that end the stream itself (a file that cannot be read, a truncated bag, a
closed port, a wrong topic type) are raised as
:class:`~lateralline.errors.StreamError`.

URL kinds (``lateralline track --input``):

* a file name, or ``-`` for standard input: CSV lines;
* ``serial:///dev/ttyUSB0?baud=115200`` (any pyserial URL after ``serial:``,
  e.g. ``serial:loop://``): CSV lines (:mod:`lateralline.io.ports`);
* ``udp://127.0.0.1:9870``: one CSV line per datagram (:mod:`lateralline.io.ports`);
* a ROS 1 bag (``.bag``), a ROS 2 bag (its directory, sqlite3 or MCAP
  storage) or an MCAP file (``.mcap``), with topics (:mod:`lateralline.io.bags`).

CSV rules (documented in ``lateralline track --help``):

* Lines are read as bytes and decoded as UTF-8 (a byte that is not UTF-8 is
  an error naming the line and column); a UTF-8 byte-order mark at the start
  is dropped; ``\\r\\n`` line ends are accepted; a line longer than
  :data:`MAX_LINE_BYTES` is refused.
* Blank lines and lines starting with ``#`` are skipped.
* The first other line is a *header* if one of its fields is not a number;
  it is the only header: a field that is not a number on any later line is
  an error naming the line and the field.
* Each line is ``t, p1, ..., pN`` (time [s], gauge pressures [Pa]) or
  ``t, p1, ..., pN, omega`` with the robot's turn rate from a gyro [rad/s];
  the first content line (header or sample) decides which, and every line
  must then have that many fields.
* A field may be quoted (``"1.25"`` or ``'1.25'``); empty fields and ``nan``
  are missing pressures; the time and the gyro rate must be finite, the
  rate at most :data:`MAX_GYRO_RAD_S` in magnitude.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np

from ..errors import StreamError

__all__ = ["Sample", "Rejected", "csv_samples", "parse_sample", "read_samples", "stream_lines",
           "MAX_LINE_BYTES", "MAX_GYRO_RAD_S", "BAG_SUFFIXES"]

_BOM = "\ufeff"
#: longest line accepted [bytes] (a longer one is refused, not read into memory)
MAX_LINE_BYTES = 1 << 20
#: largest gyro rate accepted [rad/s] (about 5700 deg/s; MEMS gyros saturate at 35 rad/s)
MAX_GYRO_RAD_S = 100.0
#: file suffixes read as bags or MCAP files
BAG_SUFFIXES = (".bag", ".mcap", ".db3")


@dataclass(frozen=True, eq=False)
class Sample:
    """One sample of a live stream.

    Parameters
    ----------
    t : float
        Sample time [s].
    pressures : numpy.ndarray, shape (N,)
        Gauge pressures [Pa], NaN where missing.
    gyro : float or None
        The robot's turn rate [rad/s] if the stream has a gyro channel.
    where : str
        Where it came from, for messages (``"line 12"``, ``"datagram 3"``,
        ``"message 7 (stamp 0.35 s)"``).
    """

    t: float
    pressures: np.ndarray
    gyro: float | None = None
    where: str = ""


@dataclass(frozen=True)
class Rejected:
    """A line or message that is not a sample, and why.

    Parameters
    ----------
    where : str
        As :attr:`Sample.where`.
    reason : str
        One line, without ``where``.
    """

    where: str
    reason: str

    @property
    def message(self):
        """``"<where>: <reason>"``, one line."""
        return f"{self.where}: {self.reason}"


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


def _fields_rule(n_sensors):
    return (f"{n_sensors} sensors, so each line must be t, p1, ..., p{n_sensors} ({n_sensors + 1} fields) "
            f"or t, p1, ..., p{n_sensors}, omega ({n_sensors + 2} fields, the gyro rate in rad/s)")


def parse_sample(line, lineno, n_sensors, n_fields=None):
    """``(t, pressures)`` or ``(t, pressures, omega)`` of one CSV line.

    Parameters
    ----------
    line : str or bytes
        One line of the stream (bytes are decoded as UTF-8).
    lineno : int
        Its 1-based number, for messages.
    n_sensors : int
        Number of pressures N the model expects.
    n_fields : int, optional
        The stream's field count, ``N + 1`` or ``N + 2`` (with the gyro
        rate); None accepts either (the first content line).

    Returns
    -------
    tuple or None or str
        ``(t [s], pressures [Pa] of shape (N,), NaN missing)``, with the gyro
        rate [rad/s] as a third item for ``N + 2`` fields; None for a blank
        or comment line; ``"header"`` if a field is not a number (the caller
        decides whether a header may stand there).

    Raises
    ------
    StreamError
        For undecodable bytes, the wrong number of fields, a missing time or
        a gyro rate that is not a finite number within :data:`MAX_GYRO_RAD_S`.
    """
    text = _decode(line, lineno).strip()
    if lineno == 1 and text.startswith(_BOM):
        text = text[len(_BOM):].strip()
    if not text or text.startswith("#"):
        return None
    fields = [_unquote(f) for f in text.split(",")]
    allowed = (n_sensors + 1, n_sensors + 2) if n_fields is None else (n_fields,)
    if len(fields) not in allowed:
        rule = (_fields_rule(n_sensors) if n_fields is None else
                f"{n_sensors} sensors, so each line must be t, p1, ..., p{n_sensors} ({n_sensors + 1} fields)"
                if n_fields == n_sensors + 1 else
                f"{n_sensors} sensors and a gyro column, so each line must be t, p1, ..., p{n_sensors}, omega "
                f"({n_sensors + 2} fields, as the first line)")
        raise StreamError(f"line {lineno}: {len(fields)} fields, but the model has {rule}")
    values = [_number(f) for f in fields]
    if any(v is None for v in values):
        return "header"
    if not np.isfinite(values[0]):
        raise StreamError(f"line {lineno}: the time (field 1) is missing" if not fields[0] else
                          f"line {lineno}: the time (field 1) {fields[0]!r} is not a finite number")
    pressures = np.array(values[1:n_sensors + 1], dtype=float)
    if len(fields) == n_sensors + 1:
        return values[0], pressures
    omega = values[-1]
    if not (np.isfinite(omega) and abs(omega) <= MAX_GYRO_RAD_S):
        raise StreamError(f"line {lineno}: the gyro rate (field {len(fields)}) {fields[-1]!r} is not a finite number "
                          f"of rad/s within +-{MAX_GYRO_RAD_S:g}" if fields[-1] else
                          f"line {lineno}: the gyro rate (field {len(fields)}) is missing")
    return values[0], pressures, float(omega)


def csv_samples(lines, n_sensors, unit="line"):
    """Samples and rejected lines of a CSV stream, in order, as they arrive.

    Parameters
    ----------
    lines : iterable of str or bytes
        The stream's lines (:func:`stream_lines`, a list...); an item that is
        a :class:`Rejected` (a line too long to read) is passed through.
    n_sensors : int
        Number of pressures N per sample.
    unit : str
        What a line is called in messages (``"line"``, ``"datagram"``).

    Yields
    ------
    Sample or Rejected
        A sample, or a line that is not one with the reason (the rules of
        :func:`parse_sample`; a field that is not a number on any line but
        the first content line).
    """
    first, n_fields = True, None
    for lineno, line in enumerate(lines, start=1):
        if isinstance(line, Rejected):
            yield line
            continue
        try:
            sample = parse_sample(line, lineno, n_sensors, n_fields)
            if sample is None:
                continue
            text = _decode(line, lineno).strip().lstrip(_BOM)
            if isinstance(sample, str):
                if first:
                    first, n_fields = False, len(text.split(","))
                    continue
                for k, f in enumerate(text.split(",")):
                    if _number(_unquote(f)) is None:
                        raise StreamError(f"line {lineno}, field {k + 1}: {_unquote(f)!r} is not a number "
                                          "(only the first line may be a header)")
        except StreamError as exc:
            reason = str(exc).split(": ", 1)[1] if ": " in str(exc) else str(exc)
            where = str(exc).split(": ", 1)[0].replace("line", unit, 1)
            yield Rejected(where, reason)
            continue
        if first:
            first, n_fields = False, len(text.split(","))
        yield Sample(sample[0], sample[1], sample[2] if len(sample) == 3 else None, f"{unit} {lineno}")


def read_samples(lines, n_sensors):
    """Samples of a CSV stream, in order, stopping at the first bad line.

    Parameters
    ----------
    lines : iterable of str or bytes
        The stream's lines.
    n_sensors : int
        Number of pressures N per sample.

    Yields
    ------
    lineno : int
        1-based line number of the sample.
    t : float
        Sample time [s].
    pressures : numpy.ndarray, shape (N,)
        Gauge pressures [Pa], NaN where missing (a gyro column is dropped;
        :func:`csv_samples` keeps it).

    Raises
    ------
    StreamError
        For the first line :func:`csv_samples` rejects, naming it.
    """
    for item in csv_samples(lines, n_sensors):
        if isinstance(item, Rejected):
            raise StreamError(item.message)
        yield int(item.where.split()[-1]), item.t, item.pressures


def _bounded_lines(f):
    """Lines of a binary file; a line longer than MAX_LINE_BYTES becomes a Rejected (and is skipped to its end)."""
    lineno = 0
    while True:
        line = f.readline(MAX_LINE_BYTES + 1)
        if not line:
            return
        lineno += 1
        if len(line) > MAX_LINE_BYTES and not line.endswith(b"\n"):
            while line and not line.endswith(b"\n"):
                line = f.readline(MAX_LINE_BYTES)
            yield Rejected(f"line {lineno}", f"longer than {MAX_LINE_BYTES} bytes: not a sample line")
            continue
        yield line


def stream_lines(name):
    """The lines of a CSV ``--input``, as bytes: a file, or standard input for ``"-"``.

    Parameters
    ----------
    name : str
        A file name or ``"-"``.

    Yields
    ------
    bytes or Rejected
        One line each, as read (decoded by :func:`parse_sample`); a line
        longer than :data:`MAX_LINE_BYTES` as a :class:`Rejected`.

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
            yield from iter(stdin.readline, "")
            return
        yield from _bounded_lines(buffer)
        return
    with open(name, "rb") as f:
        yield from _bounded_lines(f)
