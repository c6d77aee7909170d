"""Where live estimates go: the estimate-sink interface, JSON lines, and the growing output file.

Every per-sample estimate of ``lateralline track`` (and of any Python loop
over :class:`~lateralline.estimation.Estimator`) goes to one or more
*sinks*: objects with the two methods of :class:`EstimateSink`.  The
sinks shipped here and in :mod:`lateralline.io.bags`:

* :class:`JsonLinesSink`: one JSON object per sample, flushed at once (stdout
  or ``--output FILE``);
* :class:`lateralline.io.bags.McapSink`: ROS 2 messages in an MCAP file
  (``--output run.mcap``).

Live viewers (a browser page, a Foxglove WebSocket server) are sinks too:
they receive the same ``(sample, estimate)`` pairs.  :class:`Sinks` fans one
estimate out to several.

Output files grow under a *visible* temporary name, ``FILE.partial``
(:class:`GrowingFile`), flushed after every sample, so ``tail -F
FILE.partial`` follows a run.  When the stream ends -- normally, by Ctrl-C or
``SIGTERM``, or stopped by a bad line -- the file is flushed to disk and
renamed over ``FILE`` in one atomic step: a reader of ``FILE`` sees the
previous output or the complete new one, never a part, and everything
estimated before the stream stopped is kept.  A run killed outright
(``SIGKILL``, power loss) leaves ``FILE`` as it was and ``FILE.partial``
holding the samples written until then (the next run replaces it).  A run
that estimated nothing leaves ``FILE`` untouched and removes the partial
file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from .files import _fsync_dir

__all__ = ["EstimateSink", "Sinks", "JsonLinesSink", "GrowingFile", "estimate_record", "PARTIAL_SUFFIX"]

#: suffix of an output file while it is being written
PARTIAL_SUFFIX = ".partial"


@runtime_checkable
class EstimateSink(Protocol):
    """What receives the estimates of a live stream, one sample at a time.

    ``write`` is called once per estimated sample, in time order, as soon
    as the estimate exists; ``close`` once at the end, whether the stream
    ended normally, was interrupted or stopped on an error (a sink keeps
    what it was given: nothing written is lost).  A sink must not raise
    for a good estimate; an ``OSError`` (full disk, closed pipe) ends the
    run.
    """

    def write(self, sample, estimate) -> None:
        """Take one estimate.

        Parameters
        ----------
        sample : lateralline.io.stream.Sample
            The input sample: time [s], the N gauge pressures [Pa] of shape
            (N,) (NaN missing, after no calibration), the gyro rate [rad/s] or
            None, and where it came from (``"line 12"``).
        estimate : lateralline.estimation.Estimate
            The estimator's output for it.
        """

    def close(self) -> None:
        """End of the stream: flush and finish (rename an output file into place)."""


class Sinks:
    """Several sinks as one: each estimate to every sink, in order.

    Parameters
    ----------
    sinks : sequence of EstimateSink
        The sinks; ``close`` closes all of them, even if one fails.
    """

    def __init__(self, sinks):
        self.sinks = list(sinks)

    def write(self, sample, estimate):
        """Pass ``(sample, estimate)`` to every sink (see :meth:`EstimateSink.write`).

        Parameters
        ----------
        sample : lateralline.io.stream.Sample
            The input sample.
        estimate : lateralline.estimation.Estimate
            Its estimate.
        """
        for sink in self.sinks:
            sink.write(sample, estimate)

    def close(self):
        """Close every sink; the first error is raised after all were closed."""
        error = None
        for sink in self.sinks:
            try:
                sink.close()
            except Exception as exc:  # noqa: BLE001 - close the others first, then report
                error = error or exc
        if error is not None:
            raise error


def estimate_record(sample, estimate):
    """The JSON object of one estimate: :meth:`Estimate.to_dict`, plus the gyro rate if the stream has one.

    Parameters
    ----------
    sample : lateralline.io.stream.Sample
        The input sample.
    estimate : lateralline.estimation.Estimate
        Its estimate.

    Returns
    -------
    dict
        The keys of :meth:`~lateralline.estimation.Estimate.to_dict`, and
        ``gyro_rad_s`` when ``sample.gyro`` is not None.
    """
    record = estimate.to_dict()
    if getattr(sample, "gyro", None) is not None:
        record["gyro_rad_s"] = float(sample.gyro)
    return record


class GrowingFile:
    """A binary output file written under ``FILE.partial`` and renamed over ``FILE`` when finished.

    Parameters
    ----------
    path : str or pathlib.Path
        The final file.

    Attributes
    ----------
    path : pathlib.Path
        The final file.
    partial : pathlib.Path
        ``FILE.partial``, the file being written (flush it to make it visible).
    file : io.BufferedWriter
        The open ``partial`` file.
    """

    def __init__(self, path):
        self.path = Path(path)
        self.partial = self.path.with_name(self.path.name + PARTIAL_SUFFIX)
        self.file = open(self.partial, "wb")  # noqa: SIM115 - closed by finish()
        self.written = False

    def finish(self, keep=True):
        """Close; with ``keep`` and something written, sync and rename over ``path``, else remove the partial file.

        Parameters
        ----------
        keep : bool
            False discards what was written (the old ``path`` stays).

        Raises
        ------
        OSError
            As the file system raises it, naming ``path``.
        """
        if self.file.closed:
            return
        try:
            self.file.flush()
            if keep and self.written:
                os.fsync(self.file.fileno())
            self.file.close()
            if keep and self.written:
                os.replace(self.partial, self.path)
                _fsync_dir(self.path.parent if str(self.path.parent) else Path("."))
            else:
                self.partial.unlink(missing_ok=True)
        except OSError as exc:
            raise OSError(exc.errno, exc.strerror or str(exc), str(self.path)) from None


class JsonLinesSink:
    """One JSON object per sample (:func:`estimate_record`), flushed at once.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The output file (grown as ``FILE.partial``, see :class:`GrowingFile`).
    stream : text file, optional
        Instead of ``path``: write to this open text stream (standard output).
    """

    def __init__(self, path=None, stream=None):
        if (path is None) == (stream is None):
            raise ValueError("give exactly one of path and stream")
        self._file = GrowingFile(path) if path is not None else None
        self._stream = stream
        self.count = 0

    def write(self, sample, estimate):
        """Append the sample's JSON line and flush it (see :meth:`EstimateSink.write`).

        Parameters
        ----------
        sample : lateralline.io.stream.Sample
            The input sample.
        estimate : lateralline.estimation.Estimate
            Its estimate.
        """
        line = json.dumps(estimate_record(sample, estimate), default=_number) + "\n"
        if self._file is not None:
            self._file.file.write(line.encode("utf-8"))
            self._file.file.flush()
            self._file.written = True
        else:
            self._stream.write(line)
            self._stream.flush()
        self.count += 1

    def close(self):
        """Finish the file (renamed into place if any line was written); a stream is flushed only."""
        if self._file is not None:
            self._file.finish()
        else:
            self._stream.flush()


def _number(o):
    if isinstance(o, np.generic):
        return o.item()
    raise TypeError(f"{type(o).__name__} is not JSON serialisable")
