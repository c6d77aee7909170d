"""The live view in Foxglove: the estimates on the Foxglove WebSocket protocol (the ``foxglove-sdk`` package).

:class:`FoxglovePublisher` starts the SDK's WebSocket server (127.0.0.1:8765
by default; open it in Foxglove with *Open connection -> Foxglove WebSocket
-> ws://127.0.0.1:8765*) and publishes, per sample, on these topics:

``/lateralline/estimate`` (JSON, schema :data:`ESTIMATE_SCHEMA`)
    ``t_s``, ``alpha_deg`` and ``speed_m_s`` (MAP), ``alpha_median_deg``,
    ``alpha_low_deg`` and ``alpha_high_deg`` (the credible interval), the same
    for the speed (``speed_median_m_s``...), ``credibility``, ``health`` and ``health_ok`` (1 or 0, to
    plot), ``misfit``, ``coefficients``: a Plot panel plots
    ``/lateralline/estimate.alpha_deg`` and its band.
``/lateralline/pressures`` (JSON, schema :data:`PRESSURES_SCHEMA`)
    ``t_s`` and ``pressures_pa`` (the N readings after the tare of
    ``lateralline calibrate`` if the model has one, null where missing).
``/lateralline/field`` (``foxglove.Grid``)
    The reconstructed speed [m/s] as one float32 field ``speed`` on the
    field grid (NaN inside the body), in frame ``body`` [m], for the 3D panel.
``/lateralline/field_image`` (``foxglove.RawImage``, ``rgb8``)
    The same field through viridis on [0, the library's 99th percentile]
    with the body in grey, +y up, for the Image panel.
``/lateralline/body`` (``foxglove.SceneUpdate``)
    The body outline (a line strip) and the sensors (spheres), frame ``body``.

The field topics are reconstructed and sent only while a client subscribes
to them.  The SDK's own threads send the messages; :meth:`write` returns at
once.  Message timestamps are the sample times (when they are not negative);
the log time is the host's clock.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ConfigError
from .live_frames import sample_frame, shown_pressures, speed_field_of, speed_image, view_setup

__all__ = ["ESTIMATE_SCHEMA", "PRESSURES_SCHEMA", "FoxglovePublisher"]

_NUMBER = {"type": ["number", "null"]}
#: JSON schema of ``/lateralline/estimate``
ESTIMATE_SCHEMA = {
    "title": "lateralline.Estimate",
    "type": "object",
    "properties": {
        "t_s": {"type": "number", "description": "sample time [s]"},
        **{f"{q}{s}_{u}": {**_NUMBER, "description": f"{d} {w}"}
           for q, u, d in (("alpha", "deg", "angle of attack [deg]"), ("speed", "m_s", "flow speed [m/s]"))
           for s, w in (("", "(MAP)"), ("_median", "(posterior median)"), ("_low", "(credible interval, lower end)"),
                        ("_high", "(credible interval, upper end)"))},
        "credibility": {"type": "number", "description": "probability inside [low, high]"},
        "health": {"type": "string", "description": "ok, missing:<i>, inconsistent, fault:<i>, outside-envelope, reset:gap, no-data"},
        "health_ok": {"type": "integer", "description": "1 if health is ok, else 0"},
        "misfit": {**_NUMBER, "description": "chi-square of the best grid node"},
        "coefficients": {"type": "array", "items": _NUMBER, "description": "MAP POD coefficients"},
    },
    "required": ["t_s", "health"],
}
#: JSON schema of ``/lateralline/pressures``
PRESSURES_SCHEMA = {
    "title": "lateralline.Pressures",
    "type": "object",
    "properties": {
        "t_s": {"type": "number", "description": "sample time [s]"},
        "pressures_pa": {"type": "array", "items": _NUMBER, "description": "gauge pressure of sensors 1..N [Pa], null: missing"},
    },
    "required": ["t_s", "pressures_pa"],
}


def _rename(frame, estimate):
    """The estimate message of a :func:`sample_frame` (intervals as two fields, for Foxglove's plot paths)."""
    a_lo, a_hi = frame["alpha_interval_deg"]
    s_lo, s_hi = frame["speed_interval_m_s"]
    misfit = float(estimate.misfit)
    return {
        "t_s": frame["t_s"],
        "alpha_deg": frame["alpha_deg"], "alpha_median_deg": frame["alpha_median_deg"], "alpha_low_deg": a_lo, "alpha_high_deg": a_hi,
        "speed_m_s": frame["speed_m_s"], "speed_median_m_s": frame["speed_median_m_s"], "speed_low_m_s": s_lo, "speed_high_m_s": s_hi,
        "credibility": float(estimate.credibility), "health": frame["health"], "health_ok": int(frame["health"] == "ok"),
        "misfit": misfit if math.isfinite(misfit) else None, "coefficients": frame["coefficients"],
    }


class FoxglovePublisher:
    """Publish one robot's estimates on the Foxglove WebSocket protocol.

    Parameters
    ----------
    model : OfflineModel
        The model the estimates come from.
    host : str
        Address to listen on (127.0.0.1 by default: this computer only).
    port : int
        Port (8765 is Foxglove's default; 0 lets the system choose, see :attr:`port`).
    body : Body, optional
        Body for the outline (default: the scenario's).

    Attributes
    ----------
    url : str
        ``ws://HOST:PORT``, the address to open in Foxglove.
    port : int
        The port listened on.

    Raises
    ------
    ConfigError
        If ``foxglove-sdk`` is not installed or the address cannot be listened on.
    """

    def __init__(self, model, host="127.0.0.1", port=8765, body=None):
        try:
            import foxglove
            from foxglove import channels
        except ImportError:
            raise ConfigError("--foxglove needs the foxglove-sdk package: pip install 'lateralline[robot]'") from None
        self._fg = foxglove
        self.model = model
        self.setup = view_setup(model, body)
        self.vmax = self.setup["speed_max_m_s"]
        self._context = foxglove.Context()
        try:
            self._server = foxglove.start_server(name=f"lateralline {model.scenario.name}", host=host, port=int(port),
                                                 context=self._context)
        except Exception as exc:  # the SDK raises its own error type for a port in use
            raise ConfigError(f"--foxglove cannot listen on {host}:{port}: {str(exc).splitlines()[0] if str(exc) else exc}") from None
        self.port = self._server.port
        self.url = f"ws://{host}:{self.port}"
        ctx = self._context
        self._estimate = foxglove.Channel("/lateralline/estimate", schema=ESTIMATE_SCHEMA, context=ctx)
        self._pressures = foxglove.Channel("/lateralline/pressures", schema=PRESSURES_SCHEMA, context=ctx)
        self._grid = channels.GridChannel("/lateralline/field", context=ctx)
        self._image = channels.RawImageChannel("/lateralline/field_image", context=ctx)
        self._body = channels.SceneUpdateChannel("/lateralline/body", context=ctx)
        self._index = 0

    def _stamp(self, t):
        if not (math.isfinite(t) and t >= 0):
            return None
        sec = math.floor(t)
        return self._fg.messages.Timestamp(sec=int(sec), nsec=min(int(round((t - sec) * 1e9)), 999_999_999))

    def _grid_message(self, speed, stamp):
        m = self._fg.messages
        x, y = np.asarray(self.model.field_x, dtype=float), np.asarray(self.model.field_y, dtype=float)
        dx = (x[-1] - x[0]) / max(len(x) - 1, 1)
        dy = (y[-1] - y[0]) / max(len(y) - 1, 1)
        return m.Grid(
            timestamp=stamp, frame_id="body", column_count=len(x),
            pose=m.Pose(position=m.Vector3(x=float(x[0] - dx / 2), y=float(y[0] - dy / 2), z=0.0),
                        orientation=m.Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
            cell_size=m.Vector2(x=float(dx), y=float(dy)), row_stride=4 * len(x), cell_stride=4,
            fields=[m.PackedElementField(name="speed", offset=0, type=m.PackedElementFieldNumericType.Float32)],
            data=np.ascontiguousarray(speed, dtype="<f4").tobytes(),
        )

    def _body_message(self, stamp):
        m = self._fg.messages
        grey, white = m.Color(r=0.35, g=0.35, b=0.35, a=1.0), m.Color(r=1.0, g=1.0, b=1.0, a=1.0)
        d = 0.01 * float(np.ptp(np.asarray(self.model.field_x, dtype=float)))  # sensor spheres: 1 % of the field's width
        outline = m.LinePrimitive(type=m.LinePrimitiveLineType.LineStrip, thickness=2.0, scale_invariant=True, color=grey,
                                  points=[m.Point3(x=x, y=y, z=0.0) for x, y in self.setup["outline_xy_m"]])
        sensors = [m.SpherePrimitive(pose=m.Pose(position=m.Vector3(x=x, y=y, z=0.0), orientation=m.Quaternion(w=1.0)),
                                     size=m.Vector3(x=d, y=d, z=d), color=white) for x, y in self.setup["sensor_xy_m"]]
        return m.SceneUpdate(entities=[m.SceneEntity(timestamp=stamp, frame_id="body", id="body", lines=[outline], spheres=sensors)])

    def write(self, sample, estimate):
        """Publish one sample and its estimate (an estimate sink: ``lateralline.io.sinks.EstimateSink``).

        Parameters
        ----------
        sample : lateralline.io.stream.Sample
            The input sample; its ``pressures`` (N,) [Pa] (NaN missing) are published,
            after the model's tare (:func:`~lateralline.viz.live_frames.shown_pressures`).
        estimate : Estimate
            The estimator's result (its time is the sample's).
        """
        frame = sample_frame(self._index, shown_pressures(self.model, sample.pressures), estimate)
        self._index += 1
        stamp = self._stamp(float(estimate.time))
        self._estimate.log(_rename(frame, estimate))
        self._pressures.log({"t_s": frame["t_s"], "pressures_pa": frame["pressures_pa"]})
        coefficients = np.asarray(estimate.coefficients, dtype=float)
        if not np.all(np.isfinite(coefficients)):
            return
        if self._grid.has_sinks():
            self._grid.log(self._grid_message(speed_field_of(self.model, coefficients), stamp))
        if self._image.has_sinks():
            rgb = speed_image(self.model, coefficients, self.vmax)
            self._image.log(self._fg.messages.RawImage(timestamp=stamp, frame_id="body", width=rgb.shape[1], height=rgb.shape[0],
                                                       encoding="rgb8", step=3 * rgb.shape[1], data=rgb.tobytes()))
        if self._body.has_sinks():
            self._body.log(self._body_message(stamp))

    def close(self):
        """Stop the server and free the port (idempotent)."""
        if self._server is not None:
            self._server.stop()
            self._server = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
