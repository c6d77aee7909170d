"""ROS bags and MCAP files: pressure samples in (ROS 1 bag, ROS 2 bag, MCAP), estimates out (MCAP), with ``rosbags`` and ``mcap``.

Input (:func:`bag_samples`, through :func:`lateralline.io.stream.open_stream`):

* one ``std_msgs/Float64MultiArray`` topic whose ``data`` holds the N
  pressures [Pa] of a sample; the message has no header, so the sample time
  is the bag's record (log) time;
* or N ``sensor_msgs/FluidPressure`` topics, one per sensor in the
  scenario's order; the messages with the same ``header.stamp`` form one
  sample (a sensor without a message at that stamp is a missing reading);
  ``fluid_pressure`` [Pa] may be absolute (the estimator uses differences, a
  common offset cancels; ``lateralline calibrate`` tares the rest);
* optionally a ``sensor_msgs/Imu`` topic: ``angular_velocity.z`` [rad/s] of
  the latest message at or before a sample's stamp is its gyro rate.

Output (:class:`McapSink`, ``track --output run.mcap``): an MCAP file (ROS 2
profile, ``cdr`` messages with their ``ros2msg`` schemas, readable by
Foxglove, ``ros2 bag`` and rosbags), one message per sample on each topic:

``/lateralline/estimate`` (``lateralline_msgs/msg/FlowEstimate``, :data:`FLOW_ESTIMATE_MSG`)
    stamp, alpha, its median and credible interval [rad], speed, its median
    and interval [m/s], credibility, the MAP and mean POD coefficients,
    health, misfit and dof, latency [s], gyro rate [rad/s] (NaN if none);
``/lateralline/coefficients`` (``std_msgs/msg/Float64MultiArray``)
    the MAP POD coefficients;
``/lateralline/health`` (``diagnostic_msgs/msg/DiagnosticArray``)
    one status ``lateralline``: level OK for ``ok``, WARN for ``missing:*``
    and ``reset:gap``, STALE for ``no-data``, ERROR otherwise; ``message`` the
    health string; ``values`` the faulty sensors (``sensor 3`` -> ``stuck``).

No standard ROS message holds an angle with a credible interval, hence the
one custom type; angles are in radians (REP 103).  The file is written
without chunks and flushed after every sample, under ``run.mcap.partial``
until the stream ends (:class:`~lateralline.io.sinks.GrowingFile`); a partial
file left by a killed run can be repaired with ``mcap recover``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..errors import StreamError
from .sinks import GrowingFile
from .stream import Rejected, Sample

__all__ = ["bag_samples", "McapSink", "FLOW_ESTIMATE_MSG", "FLOW_ESTIMATE_TYPE", "ros_time"]

FLUID = "sensor_msgs/msg/FluidPressure"
ARRAY = "std_msgs/msg/Float64MultiArray"
IMU = "sensor_msgs/msg/Imu"
FLOW_ESTIMATE_TYPE = "lateralline_msgs/msg/FlowEstimate"
#: the message definition of ``/lateralline/estimate``
FLOW_ESTIMATE_MSG = """\
std_msgs/Header header
float64 alpha
float64 alpha_median
float64[2] alpha_interval
float64 speed
float64 speed_median
float64[2] speed_interval
float64 credibility
float64[] coefficients
float64[] coefficients_mean
string health
float64 misfit
int32 dof
float64 latency
float64 gyro
"""


def _typestore():
    try:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    except ImportError:
        raise StreamError("bags and MCAP files need rosbags and mcap: pip install 'lateralline[robot]'") from None
    store = get_typestore(Stores.ROS2_HUMBLE)
    store.register(get_types_from_msg(FLOW_ESTIMATE_MSG, FLOW_ESTIMATE_TYPE))
    return store


def _short(exc):
    text = str(exc).strip().splitlines()
    return text[0] if text else type(exc).__name__


def _stamp(msg):
    return msg.header.stamp.sec + msg.header.stamp.nanosec / 1e9


def _connections(reader, path, topics, gyro_topic, n_sensors):
    """The pressure connections (one array topic or N fluid topics) and the gyro's, checked."""
    by_topic = {}
    for c in reader.connections:
        by_topic.setdefault(c.topic, c)
    available = ", ".join(f"{t} ({c.msgtype})" for t, c in sorted(by_topic.items())) or "none"
    if not topics:
        raise StreamError(f"bag {path!r}: give --topic (one {ARRAY} topic or {n_sensors} {FLUID} topics); it has: {available}")
    for t in list(topics) + ([gyro_topic] if gyro_topic else []):
        if t not in by_topic:
            raise StreamError(f"bag {path!r} has no topic {t!r}; it has: {available}")
    kinds = {by_topic[t].msgtype for t in topics}
    if len(topics) == 1 and kinds == {ARRAY}:
        kind = ARRAY
    elif kinds == {FLUID} and len(topics) == n_sensors:
        kind = FLUID
    elif kinds == {FLUID}:
        raise StreamError(f"bag {path!r}: {len(topics)} {FLUID} topics given, the model has {n_sensors} sensors (one topic each)")
    else:
        wrong = next(t for t in topics if by_topic[t].msgtype not in (ARRAY, FLUID) or len(topics) > 1)
        raise StreamError(f"bag {path!r}: topic {wrong!r} is {by_topic[wrong].msgtype}; expected one {ARRAY} topic "
                          f"or {n_sensors} {FLUID} topics")
    if gyro_topic and by_topic[gyro_topic].msgtype != IMU:
        raise StreamError(f"bag {path!r}: --gyro-topic {gyro_topic!r} is {by_topic[gyro_topic].msgtype}; expected {IMU}")
    return kind, [c for c in reader.connections if c.topic in topics or c.topic == gyro_topic]


def bag_samples(path, n_sensors, topics, gyro_topic=None):
    """Samples of a ROS 1 bag, a ROS 2 bag or an MCAP file (the module docstring says which topics).

    Parameters
    ----------
    path : str
        The bag: a ``.bag`` file, a ROS 2 bag directory or one of its
        ``.db3``/``.mcap`` files, or an MCAP file.
    n_sensors : int
        Number of pressures N per sample.
    topics : sequence of str
        One ``std_msgs/Float64MultiArray`` topic or N ``sensor_msgs/FluidPressure`` topics.
    gyro_topic : str, optional
        A ``sensor_msgs/Imu`` topic.

    Yields
    ------
    Sample or Rejected
        In time order; a message with the wrong number of values is rejected.

    Raises
    ------
    StreamError
        If the bag cannot be read (missing, truncated, corrupt), a topic is
        missing or of the wrong type, or the extra is not installed.
    """
    store = _typestore()
    from rosbags.highlevel import AnyReader

    reader = AnyReader([Path(path)], default_typestore=store)
    count, opened = 0, False
    try:
        try:
            reader.open()
            opened = True
        except Exception as exc:  # noqa: BLE001 - rosbags raises many kinds for a damaged file
            raise StreamError(f"cannot read bag {path!r} (truncated or not a bag?): {_short(exc)}") from None
        kind, connections = _connections(reader, path, topics, gyro_topic, n_sensors)
        order = {t: i for i, t in enumerate(topics)}
        pending, latest, gyro = {}, np.full(len(topics), -np.inf), []
        messages = reader.messages(connections=connections)
        while True:
            try:
                item = next(messages, None)
                if item is None:
                    break
                conn, log_ns, raw = item
                msg = reader.deserialize(raw, conn.msgtype)
            except StreamError:
                raise
            except Exception as exc:  # noqa: BLE001
                raise StreamError(f"bag {path!r} is truncated or corrupt after {count} messages: {_short(exc)}") from None
            count += 1
            if conn.topic == gyro_topic:
                gyro.append((_stamp(msg), float(msg.angular_velocity.z)))
                continue
            if kind == ARRAY:
                data = np.asarray(msg.data, dtype=float).ravel()
                t = log_ns / 1e9
                if data.size != n_sensors:
                    yield Rejected(f"message {count} on {conn.topic!r} (t = {t!r} s)",
                                   f"{data.size} values, but the model has {n_sensors} sensors")
                    continue
                yield _with_gyro(t, data, gyro, f"message {count} (t = {t!r} s)")
                continue
            t = _stamp(msg)
            values, seen = pending.setdefault(t, (np.full(n_sensors, np.nan), np.zeros(n_sensors, bool)))
            values[order[conn.topic]], seen[order[conn.topic]] = float(msg.fluid_pressure), True
            latest[order[conn.topic]] = max(latest[order[conn.topic]], t)
            while pending:  # the earliest stamp is a sample once every sensor has it or has moved past it
                first = min(pending)
                if not np.all(pending[first][1] | (latest > first)):
                    break
                yield _with_gyro(first, pending.pop(first)[0], gyro, f"stamp {first!r} s")
        for stamp in sorted(pending):
            yield _with_gyro(stamp, pending[stamp][0], gyro, f"stamp {stamp!r} s")
    finally:
        if opened:
            reader.close()


def _with_gyro(t, pressures, gyro, where):
    """A sample with the gyro rate of the latest Imu message at or before ``t`` (zero-order hold)."""
    while len(gyro) > 1 and gyro[1][0] <= t:
        gyro.pop(0)
    rate = gyro[0][1] if gyro and gyro[0][0] <= t else None
    if rate is not None and not np.isfinite(rate):
        return Rejected(where, f"the gyro rate {rate!r} is not a finite number of rad/s")
    return Sample(t, pressures, rate, where)


def ros_time(t):
    """``(sec, nanosec)`` of a time in seconds, as ``builtin_interfaces/Time`` holds it.

    Parameters
    ----------
    t : float
        Time [s].

    Returns
    -------
    tuple of int
        Whole seconds (int32) and nanoseconds in [0, 1e9).

    Raises
    ------
    StreamError
        If ``t`` does not fit int32 seconds.
    """
    sec = math.floor(t)
    nanosec = int(round((t - sec) * 1e9))
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    if not -(2**31) <= sec < 2**31:
        raise StreamError(f"sample time {t!r} s does not fit a ROS time (int32 seconds) for the MCAP output")
    return int(sec), nanosec


_LEVELS = {"ok": 0, "missing": 1, "reset": 1, "no-data": 3}


class McapSink:
    """Estimates as ROS 2 messages in an MCAP file (topics and types in the module docstring).

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.mcap`` file (grown as ``FILE.partial``, renamed at the end).
    model : lateralline.estimation.LiveModel, optional
        Its scenario name is recorded in the file's metadata.
    """

    def __init__(self, path, model=None):
        self.store = _typestore()
        from mcap.writer import CompressionType, Writer

        self._file = GrowingFile(path)
        self._writer = Writer(self._file.file, use_chunking=False, compression=CompressionType.NONE)
        self._writer.start(profile="ros2", library="lateralline")
        name = getattr(getattr(model, "scenario", None), "name", "")
        self._writer.add_metadata("lateralline", {"scenario": str(name), "writer": "lateralline track"})
        self._channels = {}
        for topic, msgtype in (("/lateralline/estimate", FLOW_ESTIMATE_TYPE), ("/lateralline/coefficients", ARRAY),
                               ("/lateralline/health", "diagnostic_msgs/msg/DiagnosticArray")):
            text = self.store.generate_msgdef(msgtype, ros_version=2)[0]
            schema = self._writer.register_schema(msgtype, "ros2msg", text.encode())
            self._channels[topic] = (msgtype, self._writer.register_channel(topic, "cdr", schema))
        self._file.file.flush()
        self.count = 0

    def _messages(self, sample, est):
        T = self.store.types
        sec, nanosec = ros_time(est.time)
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id="body")
        gyro = np.nan if getattr(sample, "gyro", None) is None else float(sample.gyro)
        estimate = T[FLOW_ESTIMATE_TYPE](
            header=header, alpha=float(est.alpha), alpha_median=float(est.alpha_median),
            alpha_interval=np.asarray(est.alpha_interval, dtype=float), speed=float(est.speed),
            speed_median=float(est.speed_median), speed_interval=np.asarray(est.speed_interval, dtype=float),
            credibility=float(est.credibility), coefficients=np.asarray(est.coefficients, dtype=float),
            coefficients_mean=np.asarray(est.coefficients_mean, dtype=float), health=est.health,
            misfit=float(est.misfit), dof=int(est.dof), latency=float(est.latency_s), gyro=gyro,
        )
        dim = T["std_msgs/msg/MultiArrayDimension"](label="mode", size=len(est.coefficients), stride=len(est.coefficients))
        coefficients = T[ARRAY](layout=T["std_msgs/msg/MultiArrayLayout"](dim=[dim], data_offset=0),
                                data=np.asarray(est.coefficients, dtype=float))
        values = [T["diagnostic_msgs/msg/KeyValue"](key=f"sensor {k + 1}", value=v) for k, v in sorted((est.faults or {}).items())]
        status = T["diagnostic_msgs/msg/DiagnosticStatus"](
            level=_LEVELS.get(est.health.split(":")[0], 2), name="lateralline", message=est.health, hardware_id="", values=values)
        health = T["diagnostic_msgs/msg/DiagnosticArray"](header=header, status=[status])
        return {"/lateralline/estimate": estimate, "/lateralline/coefficients": coefficients, "/lateralline/health": health}

    def write(self, sample, estimate):
        """Write the sample's three messages and flush them (see :class:`~lateralline.io.sinks.EstimateSink`).

        Parameters
        ----------
        sample : lateralline.io.stream.Sample
            The input sample (its gyro rate is recorded).
        estimate : lateralline.estimation.Estimate
            Its estimate.
        """
        messages = self._messages(sample, estimate)
        sec, nanosec = ros_time(estimate.time)
        log_ns = max(0, sec * 1_000_000_000 + nanosec)
        for topic, msg in messages.items():
            msgtype, channel = self._channels[topic]
            self._writer.add_message(channel, log_time=log_ns, data=bytes(self.store.serialize_cdr(msg, msgtype)),
                                     publish_time=log_ns, sequence=self.count)
        self._file.file.flush()
        self._file.written = True
        self.count += 1

    def close(self):
        """Write the MCAP summary and footer, then rename the file into place (if a sample was written)."""
        if not self._file.file.closed:
            self._writer.finish()
        self._file.finish()
