"""The live view in the browser: a small HTTP server that streams every estimate to a self-contained page.

:class:`LiveView` serves, on one address (127.0.0.1 by default):

``/``
    The page (``live_page.html`` beside this module: HTML, CSS and
    JavaScript in one file, no external resource, and a content security
    policy that lets it connect to this server only).  It plots alpha and Q
    with their credible bands, the health flag and the N readings over the
    last 30 s (``?window=SECONDS`` changes it), and the flow speed around the
    body, which it reconstructs from each sample's POD coefficients (eq. 2.3)
    with the modes of ``/setup.json``.
``/setup.json``
    :func:`~lateralline.viz.live_frames.view_setup` of the model.
``/events``
    Server-Sent Events: ``event: sample`` with one
    :func:`~lateralline.viz.live_frames.sample_frame` each, the last
    :data:`HISTORY` samples first, so that a page opened late (or reloaded)
    starts with the recent past.

The estimator's thread only encodes a frame and puts it in a queue per
connected page (at most :data:`BACKLOG` waiting; a page that falls further
behind loses its oldest frames, never the estimator's time); one thread per
page writes them out.  Standard library only (``http.server``).
"""

from __future__ import annotations

import collections
import json
import queue
import threading
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from importlib import resources
from urllib.parse import urlsplit

from ..errors import ConfigError
from .live_frames import sample_frame, shown_pressures, view_setup

__all__ = ["BACKLOG", "HISTORY", "LiveView", "open_live_outputs"]

#: samples replayed to a page when it connects
HISTORY = 2000
#: frames waiting per page before its oldest are dropped
BACKLOG = 4096
#: seconds between keep-alive comments on an idle event stream
KEEPALIVE_S = 10.0
_CSP = ("default-src 'none'; script-src 'unsafe-inline'; style-src 'unsafe-inline'; connect-src 'self'; "
        "img-src 'self' data:; base-uri 'none'; form-action 'none'")


class _Server(ThreadingHTTPServer):
    daemon_threads = True
    allow_reuse_address = True

    def __init__(self, address, view):
        self.view = view
        if ":" in address[0]:
            import socket

            self.address_family = socket.AF_INET6
        super().__init__(address, _Handler)


class _Handler(BaseHTTPRequestHandler):
    server_version = "lateralline-live"

    def log_message(self, format, *args):  # noqa: A002 - the base class's name
        pass  # no line on stderr per request: stderr is the estimator's

    def _send(self, body, content_type, status=200):
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("Content-Security-Policy", _CSP)
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self):  # noqa: N802 - the base class's name
        view = self.server.view
        path = urlsplit(self.path).path
        if path in ("/", "/index.html"):
            self._send(view.page, "text/html; charset=utf-8")
        elif path == "/setup.json":
            self._send(view.setup_bytes, "application/json")
        elif path == "/events":
            self._events(view)
        elif path == "/favicon.ico":
            self._send(b"", "image/x-icon", 204)
        else:
            self._send(b"not found\n", "text/plain; charset=utf-8", 404)

    def _events(self, view):
        self.send_response(200)
        self.send_header("Content-Type", "text/event-stream")
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Accel-Buffering", "no")
        self.end_headers()
        inbox = view._connect()
        try:
            self.wfile.write(b"retry: 1000\nevent: hello\ndata: {}\n\n")
            self.wfile.flush()
            while True:
                try:
                    item = inbox.get(timeout=KEEPALIVE_S)
                except queue.Empty:
                    item = b": keep-alive\n\n"
                if item is None:
                    self.wfile.write(b"event: end\ndata: {}\n\n")
                    self.wfile.flush()
                    return
                self.wfile.write(item)
                self.wfile.flush()
        except (BrokenPipeError, ConnectionResetError, ConnectionAbortedError, TimeoutError):
            pass  # the page was closed
        finally:
            view._disconnect(inbox)


class LiveView:
    """Serve the live page of one robot's model and stream estimates to it.

    Parameters
    ----------
    model : OfflineModel
        The model the estimates come from (its field modes, sensors, body).
    host : str
        Address to listen on; 127.0.0.1 (this computer only) by default.
        ``0.0.0.0`` exposes the page to the network, without authentication.
    port : int
        Port; 0 lets the system choose one (see :attr:`url`).
    body : Body, optional
        Body for the outline (default: the scenario's).

    Attributes
    ----------
    url : str
        The page's address, e.g. ``http://127.0.0.1:8850/``.
    n_published : int
        Samples published so far.

    Raises
    ------
    ConfigError
        If the address cannot be listened on (in use, not this computer's).

    Examples
    --------
    >>> view = LiveView(model, port=0)             # doctest: +SKIP
    >>> for sample in samples:                     # doctest: +SKIP
    ...     view.write(sample, estimator.update(sample.t, sample.pressures))
    >>> view.close()                               # doctest: +SKIP
    """

    def __init__(self, model, host="127.0.0.1", port=8850, body=None):
        self.model = model
        self.setup_bytes = json.dumps(view_setup(model, body), separators=(",", ":")).encode()
        self.page = resources.files(__package__).joinpath("live_page.html").read_bytes()
        self._lock = threading.Lock()
        self._inboxes = []
        self._history = collections.deque(maxlen=HISTORY)
        self.n_published = 0
        try:
            self._server = _Server((host, int(port)), self)
        except OSError as exc:
            raise ConfigError(f"the live view cannot listen on {host}:{port}: {exc.strerror or exc}") from None
        bound_host, bound_port = self._server.server_address[:2]
        shown = f"[{bound_host}]" if ":" in bound_host else bound_host
        self.url = f"http://{shown}:{bound_port}/"
        self.port = bound_port
        self._thread = threading.Thread(target=self._server.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="lateralline-live-view", daemon=True)
        self._thread.start()

    def _connect(self):
        inbox = queue.Queue(maxsize=BACKLOG)
        with self._lock:
            for item in list(self._history)[-BACKLOG:]:
                inbox.put_nowait(item)
            self._inboxes.append(inbox)
        return inbox

    def _disconnect(self, inbox):
        with self._lock:
            if inbox in self._inboxes:
                self._inboxes.remove(inbox)

    @property
    def n_pages(self):
        """Pages connected to the event stream now."""
        with self._lock:
            return len(self._inboxes)

    def publish(self, frame):
        """Send one frame (a :func:`~lateralline.viz.live_frames.sample_frame`) to every page.

        Parameters
        ----------
        frame : dict
            JSON-ready sample.
        """
        item = b"event: sample\ndata: " + json.dumps(frame, separators=(",", ":")).encode() + b"\n\n"
        with self._lock:
            self._history.append(item)
            self.n_published += 1
            for inbox in self._inboxes:
                while True:
                    try:
                        inbox.put_nowait(item)
                        break
                    except queue.Full:  # a page that cannot keep up loses its oldest frames
                        try:
                            inbox.get_nowait()
                        except queue.Empty:
                            pass

    def write(self, sample, estimate):
        """Publish one sample and its estimate (an estimate sink: ``lateralline.io.sinks.EstimateSink``).

        Parameters
        ----------
        sample : lateralline.io.stream.Sample
            The input sample; its ``pressures`` (N,) [Pa] (NaN missing) are shown,
            after the model's tare (:func:`~lateralline.viz.live_frames.shown_pressures`).
        estimate : Estimate
            The estimator's result (its time is the sample's).
        """
        self.publish(sample_frame(self.n_published, shown_pressures(self.model, sample.pressures), estimate))

    def close(self):
        """Tell the pages the stream has ended, stop serving and free the port (idempotent)."""
        if self._server is None:
            return
        with self._lock:
            for inbox in self._inboxes:
                try:
                    inbox.put_nowait(None)
                except queue.Full:
                    inbox.get_nowait()
                    inbox.put_nowait(None)
        self._server.shutdown()
        self._server.server_close()
        self._thread.join(timeout=5)
        self._server = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def open_live_outputs(model, view=None, foxglove=None, body=None):
    """The live outputs of ``lateralline track --view/--foxglove``, started (each an estimate sink: ``write(sample, estimate)``, ``close()``).

    Parameters
    ----------
    model : OfflineModel
        The model the estimates come from.
    view : str, optional
        ``HOST:PORT`` of the browser page (:class:`LiveView`; port 8850 if omitted).
    foxglove : str, optional
        ``HOST:PORT`` of the Foxglove WebSocket server
        (:class:`~lateralline.viz.live_foxglove.FoxglovePublisher`; port 8765 if omitted).
    body : Body, optional
        Body for the outline (default: the scenario's).

    Returns
    -------
    list
        The started outputs, in that order (none for ``None`` arguments).

    Raises
    ------
    ConfigError
        For a bad address, one that cannot be listened on, or a missing
        ``foxglove-sdk``; nothing is left listening then.
    """
    from .live_frames import parse_address

    view_at = None if view is None else parse_address(view, "--view", 8850)  # both checked before either starts
    foxglove_at = None if foxglove is None else parse_address(foxglove, "--foxglove", 8765)
    outputs = []
    try:
        if view_at is not None:
            outputs.append(LiveView(model, *view_at, body=body))
        if foxglove_at is not None:
            from .live_foxglove import FoxglovePublisher

            outputs.append(FoxglovePublisher(model, *foxglove_at, body=body))
    except BaseException:
        for out in outputs:
            out.close()
        raise
    return outputs
