"""Live CSV streams from a serial port (pyserial) or a UDP socket, for :func:`lateralline.io.stream.open_stream`.

URLs:

``serial:///dev/ttyUSB0?baud=115200`` or ``serial:/dev/ttyUSB0``
    A serial device (pyserial, the ``robot`` extra); anything after
    ``serial:`` that is not a path is passed to
    :func:`serial.serial_for_url` (``serial:loop://``,
    ``serial:socket://host:port``).  Query: ``baud`` (default 115200),
    ``idle`` (seconds without data that end the stream; default: wait for
    ever).  Lines are CSV as in a file; a port that closes or fails ends the
    stream with an error naming it.
``udp://127.0.0.1:9870?idle=5``
    A UDP socket bound to that address; each datagram holds one CSV line
    (several lines in one datagram are split).  ``idle`` as above.

Both end normally on Ctrl-C or ``SIGTERM`` (the caller catches them) or
after ``idle`` seconds without data.
"""

from __future__ import annotations

import socket
from urllib.parse import parse_qs, urlsplit

from ..errors import StreamError
from .stream import MAX_LINE_BYTES, Rejected, csv_samples

__all__ = ["open_port", "parse_port_url"]

_QUERY = {"baud": int, "idle": float}


def parse_port_url(url):
    """Split a ``serial:`` or ``udp://`` URL into its kind, address and options.

    Parameters
    ----------
    url : str
        The ``--input`` value.

    Returns
    -------
    tuple
        ``(kind, address, options)``: ``"serial"`` with the device path or
        pyserial URL, or ``"udp"`` with ``(host, port)``; ``options`` holds
        ``baud`` (int) and ``idle`` ([s] or None).

    Raises
    ------
    StreamError
        For an unknown query key, a value that is not a positive number, or
        a UDP address without host or port.
    """
    kind, _, rest = url.partition(":")
    rest, _, query = rest.partition("?")
    options = {"baud": 115200, "idle": None}
    for key, values in parse_qs(query, keep_blank_values=True).items():
        if key not in _QUERY:
            raise StreamError(f"--input {url!r}: unknown option {key!r} (expected {', '.join(_QUERY)})")
        try:
            value = _QUERY[key](values[-1])
        except ValueError:
            value = None
        if value is None or not value > 0:
            raise StreamError(f"--input {url!r}: {key}={values[-1]!r} is not a positive number")
        options[key] = value
    if kind == "serial":
        address = rest[2:] if rest.startswith("///") else rest
        if not address:
            raise StreamError(f"--input {url!r}: no serial device (expected serial:///dev/ttyUSB0?baud=115200)")
        return "serial", address, options
    parts = urlsplit(f"udp:{rest}")
    try:
        port = parts.port
    except ValueError:
        port = None
    if not rest.startswith("//") or not parts.hostname or port is None:
        raise StreamError(f"--input {url!r}: expected udp://HOST:PORT, e.g. udp://127.0.0.1:9870")
    return "udp", (parts.hostname, port), options


def open_port(url, n_sensors):
    """Open a serial port or bind a UDP socket and return its samples.

    Parameters
    ----------
    url : str
        ``serial:...`` or ``udp://HOST:PORT`` (module docstring).
    n_sensors : int
        Number of pressures N per sample.

    Returns
    -------
    tuple
        ``(description, iterator of Sample or Rejected)``.

    Raises
    ------
    StreamError
        If the URL is malformed, pyserial is missing, or the port cannot be
        opened or bound (naming it and the reason).
    """
    kind, address, options = parse_port_url(url)
    if kind == "serial":
        port = _open_serial(address, options)
        return f"serial port {address!r}", csv_samples(_serial_lines(port, address, options["idle"]), n_sensors)
    sock = socket.socket(socket.AF_INET6 if ":" in address[0] else socket.AF_INET, socket.SOCK_DGRAM)
    try:
        sock.bind(address)
    except (OSError, OverflowError) as exc:
        sock.close()
        raise StreamError(f"--input {url!r}: cannot bind UDP {address[0]}:{address[1]}: {getattr(exc, 'strerror', None) or exc}") from None
    return f"UDP {address[0]}:{address[1]}", csv_samples(_datagram_lines(sock, options["idle"]), n_sensors, unit="datagram")


def _open_serial(address, options):
    try:
        import serial
    except ImportError:
        raise StreamError("serial ports need pyserial: pip install 'lateralline[robot]'") from None
    try:
        if "://" in address:
            return serial.serial_for_url(address, baudrate=options["baud"], timeout=options["idle"])
        return serial.Serial(address, baudrate=options["baud"], timeout=options["idle"])
    except (serial.SerialException, OSError, ValueError) as exc:
        raise StreamError(f"cannot open serial port {address!r}: {_reason(exc)}") from None


def _reason(exc):
    text = str(getattr(exc, "strerror", None) or exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _serial_lines(port, address, idle):
    """Lines of a serial port until ``idle`` seconds pass without data; a closed or failing port raises."""
    import serial

    try:
        while True:
            try:
                line = port.readline(MAX_LINE_BYTES + 1)
            except (serial.SerialException, OSError) as exc:
                raise StreamError(f"serial port {address!r} closed or failed: {_reason(exc)}") from None
            if not line:
                if idle is not None:
                    return  # no data for `idle` seconds: the stream ended
                continue
            if not line.endswith(b"\n") and idle is not None and len(line) <= MAX_LINE_BYTES:
                yield line  # the last line, without its end, before the port fell silent
                return
            yield line if len(line) <= MAX_LINE_BYTES else Rejected("line", f"longer than {MAX_LINE_BYTES} bytes")
    finally:
        port.close()


def _datagram_lines(sock, idle):
    """The lines of each datagram until ``idle`` seconds pass without one."""
    sock.settimeout(idle)
    try:
        while True:
            try:
                data = sock.recv(65536)
            except TimeoutError:
                return
            except OSError as exc:
                raise StreamError(f"UDP socket failed: {_reason(exc)}") from None
            lines = data.splitlines(keepends=True) or [b""]
            yield from lines
    finally:
        sock.close()
