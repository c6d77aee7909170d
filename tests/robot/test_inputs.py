"""Every --input kind of `track` end to end through the CLI against the same recorded stream (issue 22, item 1).

References: the CSV path's estimates of the same samples; bags are written by
rosbags' own writers (ROS 1, ROS 2 sqlite3 and MCAP storage) and a plain MCAP
file by the mcap package's writer, then read back by `track`.  Serial ports
are a pseudo-terminal pair, UDP the loopback address.
"""

import array
import errno
import fcntl
import os
import socket
import sys
import termios
import threading
import time
import tty
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from robot_helpers import csv_text, jsonl, one_line_error, robot_extra, track  # noqa: E402

FLUID, ARRAY, IMU = "sensor_msgs/msg/FluidPressure", "std_msgs/msg/Float64MultiArray", "sensor_msgs/msg/Imu"


def _alpha_agrees(rows, reference, atol):
    assert len(rows) == len(reference)
    np.testing.assert_allclose([r["alpha_deg"] for r in rows], [r["alpha_deg"] for r in reference], rtol=0, atol=atol)
    np.testing.assert_allclose([r["t_s"] for r in rows], [r["t_s"] for r in reference], rtol=0, atol=1e-9)


# ------------------------------------------------------------------ CSV with a gyro column
def test_csv_gyro_column_is_read_validated_and_carried(robot_model, recorded, reference):
    times, pressures = recorded
    omega = 0.1 * np.sin(times)
    res, rows = track([robot_model], csv_text(times, pressures, gyro=omega))
    assert res.exit_code == 0, res.output
    assert [r["coefficients"] for r in rows] == [r["coefficients"] for r in reference]  # identical: the gyro is carried only
    np.testing.assert_array_equal([r["gyro_rad_s"] for r in rows], omega)
    assert "gyro_rad_s" not in reference[0]
    lines = csv_text(times[:4], pressures[:4], gyro=omega[:4]).splitlines()
    for bad, pattern in ((lines[3].rsplit(",", 1)[0] + ", x", r"^error: line 4, field 6: 'x' is not a number"),
                         (lines[3].rsplit(",", 1)[0] + ", 1e6", r"^error: line 4: the gyro rate \(field 6\) '1e6' .* within \+-100"),
                         (lines[3].rsplit(",", 1)[0], r"^error: line 4: 5 fields, .* gyro column, .* \(6 fields, as the first line\)")):
        res, rows = track([robot_model], "\n".join(lines[:3] + [bad]) + "\n")
        one_line_error(res, pattern)
        assert len(rows) == 2  # the two samples before the bad line were estimated and written


# ------------------------------------------------------------------ --on-error, and issue 25: nothing estimated is lost
def _long_stream(recorded, n=2000):
    times, pressures = recorded
    t = np.arange(n) * 0.05
    return t, pressures[np.arange(n) % len(pressures)]


def test_on_error_warn_keeps_a_2000_sample_stream_with_20_bad_lines_going(robot_model, recorded):
    t, p = _long_stream(recorded)
    lines = csv_text(t, p, header=False).splitlines()
    bad = ["0.1, 1, 2", "x, 1, 2, 3, 4", "{t}, 1, 2, 3, abc", "{prev}, 1, 2, 3, 4", ", 1, 2, 3, 4",
           "1e12, 1, 2, 3, 4", "inf, 1, 2, 3, 4", "{t}, 1, 2, 3, 4, 5, 6", "\udcff\udcfe", "t, p1, p2, p3, p4"]
    spoilt = list(range(50, 2000, 100))  # 20 of the 2 000 lines, each kind twice
    for n, k in enumerate(spoilt):
        lines[k] = bad[n % len(bad)].format(t=t[k], prev=t[k - 1])
    data = ("\n".join(lines) + "\n").encode("utf-8", "surrogateescape")  # the bytes 0xff 0xfe: not UTF-8
    res, rows = track([robot_model, "--on-error", "warn"], data)
    assert res.exit_code == 0, res.output
    assert len(rows) == 1980
    warnings = [w for w in res.stderr.splitlines() if w.startswith("warning: ")]
    assert len(warnings) == 20 and all(w.endswith("(skipped)") for w in warnings), res.stderr
    assert [int(w.split()[2].rstrip(":,")) for w in warnings] == [k + 1 for k in spoilt]  # each names its line
    assert "1980 samples, 20 bad lines skipped" in res.stderr
    np.testing.assert_array_equal([r["t_s"] for r in rows], np.delete(t, spoilt))


def test_a_stop_keeps_every_estimate_before_it(robot_model, recorded, tmp_path):
    # issue 25: one duplicated timestamp at line 2002 of a stream: the 2 001 estimates before it survive in --output
    t, p = _long_stream(recorded, 2100)
    lines = csv_text(t, p, header=False).splitlines()
    lines[2001] = lines[2000]
    out = tmp_path / "run.jsonl"
    res, _ = track([robot_model, "--input", "-", "--output", out], "\n".join(lines) + "\n")
    msg = one_line_error(res, r"^error: line 2002: sample time 100\.0 s is not after the previous sample's 100\.0 s; "
                              r"the 2001 estimates before it are in '.*run\.jsonl'$")
    rows = jsonl(out)
    assert len(rows) == 2001 and rows[-1]["t_s"] == t[2000] and "2001" in msg
    assert not (tmp_path / "run.jsonl.partial").exists()


def test_on_error_is_checked(robot_model):
    res, _ = track([robot_model, "--on-error", "ignore"], "0, 1, 2, 3, 4\n")
    one_line_error(res, r"--on-error 'ignore': expected 'stop' or 'warn'")


# ------------------------------------------------------------------ serial port (a pseudo-terminal pair)
def _pty():
    master, slave = os.openpty()
    tty.setraw(slave)
    return master, slave, os.ttyname(slave)


def _queued(slave):
    buf = array.array("i", [0])
    fcntl.ioctl(slave, termios.FIONREAD, buf)
    return buf[0]


def _feed(fd, slave, text, then=None):
    """Write ``text`` into the pty once the reader has opened the port (pyserial's open empties the input queue)."""
    def run():
        os.write(fd, b"# sync\n")  # a comment line: drained by the open (or read) -- after it, nothing written is lost
        deadline = time.monotonic() + 120  # a deadline for the helper thread, not a timed assertion
        while _queued(slave) and time.monotonic() < deadline:
            time.sleep(0.01)
        os.write(fd, text.encode())
        if then is not None:
            then()
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def _wait_lines(path, n, timeout=120.0):
    deadline = time.monotonic() + timeout  # a deadline for the helper thread, not a timed assertion
    while time.monotonic() < deadline:
        if path.exists() and path.read_bytes().count(b"\n") >= n:
            return
        time.sleep(0.02)


def test_serial_port(robot_model, recorded, reference, tmp_path):
    robot_extra()
    master, slave, name = _pty()
    try:
        feeder = _feed(master, slave, csv_text(*recorded))
        res, rows = track([robot_model, "--input", f"serial://{name}?baud=115200&idle=2"])
        feeder.join()
        assert res.exit_code == 0, res.output
        assert [r["coefficients"] for r in rows] == [r["coefficients"] for r in reference]  # identical
        # a malformed line on the port: one line naming it, the estimates before it kept
        feeder = _feed(master, slave, csv_text(recorded[0][:5], recorded[1][:5]) + "0.3, 1, 2\n")
        out = tmp_path / "serial.jsonl"
        res, _ = track([robot_model, "--input", f"serial://{name}?idle=2", "--output", out])
        feeder.join()
        one_line_error(res, r"^error: line 7: 3 fields, but the model has 4 sensors.*; the 5 estimates before it are in")
        assert len(jsonl(out)) == 5
    finally:
        os.close(slave)
    # the port closes while track reads it (the robot unplugged): one line, the 10 estimates before it kept
    master, slave, name = _pty()
    out = tmp_path / "closed.jsonl"

    def close_after_ten():
        _wait_lines(out.with_name(out.name + ".partial"), 10)
        os.close(slave)
        os.close(master)

    feeder = _feed(master, slave, "".join(csv_text(*recorded).splitlines(keepends=True)[:11]), then=close_after_ten)
    res, _ = track([robot_model, "--input", f"serial://{name}", "--output", out])
    feeder.join()
    one_line_error(res, rf"^error: serial port '{name}' closed or failed: .*; the 10 estimates before it are in")
    assert [r["coefficients"] for r in jsonl(out)] == [r["coefficients"] for r in reference[:10]]


def test_serial_urls_are_checked(robot_model):
    robot_extra()
    for url, pattern in (("serial:///dev/lateralline-no-such-port", r"^error: cannot open serial port '/dev/lateralline-no-such-port': "),
                         ("serial:///dev/ttyX?baud=fast", r"baud='fast' is not a positive number"),
                         ("serial:///dev/ttyX?parity=N", r"unknown option 'parity'"),
                         ("serial:", r"no serial device")):
        res, _ = track([robot_model, "--input", url])
        one_line_error(res, pattern)


# ------------------------------------------------------------------ UDP on the loopback address
def _free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _send_when_bound(port, datagrams):
    def run():
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline:  # wait until track has bound the port
            try:
                probe.bind(("127.0.0.1", port))
                probe.close()
                probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                time.sleep(0.02)
            except OSError as exc:
                assert exc.errno == errno.EADDRINUSE
                break
        for d in datagrams:
            probe.sendto(d.encode(), ("127.0.0.1", port))
        probe.close()
    thread = threading.Thread(target=run, daemon=True)
    thread.start()
    return thread


def test_udp(robot_model, recorded, reference, tmp_path):
    port = _free_udp_port()
    sender = _send_when_bound(port, csv_text(*recorded).splitlines())
    res, rows = track([robot_model, "--input", f"udp://127.0.0.1:{port}?idle=2"])
    sender.join()
    assert res.exit_code == 0, res.output
    assert [r["coefficients"] for r in rows] == [r["coefficients"] for r in reference]  # identical
    # a malformed datagram: named, the estimates before it kept
    port = _free_udp_port()
    sender = _send_when_bound(port, csv_text(*recorded).splitlines()[:4] + ["0.2, 1, 2, 3, nope"])
    out = tmp_path / "udp.jsonl"
    res, _ = track([robot_model, "--input", f"udp://127.0.0.1:{port}?idle=2", "--output", out])
    sender.join()
    one_line_error(res, r"^error: datagram 5, field 5: 'nope' is not a number .*; the 3 estimates before it are in")
    assert len(jsonl(out)) == 3
    # a port already in use, and malformed addresses
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as busy:
        busy.bind(("127.0.0.1", 0))
        res, _ = track([robot_model, "--input", f"udp://127.0.0.1:{busy.getsockname()[1]}"])
        one_line_error(res, r"^error: --input 'udp://127\.0\.0\.1:\d+': cannot bind UDP 127\.0\.0\.1:\d+: Address already in use")
    for url in ("udp://127.0.0.1", "udp:127.0.0.1:9", "udp://:9870", "udp://127.0.0.1:99999"):
        one_line_error(track([robot_model, "--input", url])[0], r"expected udp://HOST:PORT")


# ------------------------------------------------------------------ ROS bags and MCAP files
def _store():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_HUMBLE)


def _messages(store, times, pressures, gyro=None):
    """(topic, msgtype, log time [ns], message) of the stream: FluidPressure per sensor, one Float64MultiArray, Imu."""
    T = store.types
    out = []
    for k, (t, p) in enumerate(zip(times, pressures)):
        ns = int(round(t * 1e9))
        header = T["std_msgs/msg/Header"](stamp=T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9), frame_id="body")
        if gyro is not None:
            v = T["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=float(gyro[k]))
            q = T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
            cov = np.zeros(9)
            out.append(("/imu", IMU, ns, T[IMU](header=header, orientation=q, orientation_covariance=cov, angular_velocity=v,
                                                angular_velocity_covariance=cov, linear_acceleration=v, linear_acceleration_covariance=cov)))
        for i, x in enumerate(p):
            out.append((f"/p{i + 1}", FLUID, ns, T[FLUID](header=header, fluid_pressure=float(x), variance=0.0)))
        layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
        out.append(("/pressures", ARRAY, ns, T[ARRAY](layout=layout, data=np.asarray(p, dtype=float))))
    return out


def _write_bag(kind, path, messages, store):
    if kind == "mcap":  # a plain MCAP file, written by the mcap package (CDR by rosbags' serialiser)
        from mcap.writer import Writer

        with open(path, "wb") as f:
            w = Writer(f)
            w.start(profile="ros2", library="test")
            channels = {}
            for topic, msgtype, ns, msg in messages:
                if topic not in channels:
                    schema = w.register_schema(msgtype, "ros2msg", store.generate_msgdef(msgtype, ros_version=2)[0].encode())
                    channels[topic] = w.register_channel(topic, "cdr", schema)
                w.add_message(channels[topic], log_time=ns, data=bytes(store.serialize_cdr(msg, msgtype)), publish_time=ns)
            w.finish()
        return path
    if kind == "ros1":
        from rosbags.rosbag1 import Writer

        writer, serialise = Writer(path), store.serialize_ros1
    else:
        from rosbags.rosbag2 import StoragePlugin, Writer

        plugin = StoragePlugin.MCAP if kind == "ros2-mcap" else StoragePlugin.SQLITE3
        writer, serialise = Writer(path, version=9, storage_plugin=plugin), store.serialize_cdr
    with writer as w:
        conns = {}
        for topic, msgtype, ns, msg in messages:
            if topic not in conns:
                conns[topic] = w.add_connection(topic, msgtype, typestore=store)
            w.write(conns[topic], ns, bytes(serialise(msg, msgtype)))
    return path


BAGS = {"ros1": "run.bag", "ros2-sqlite3": "run_sqlite", "ros2-mcap": "run_mcap", "mcap": "run.mcap"}


@pytest.mark.parametrize("kind", list(BAGS))
def test_bags(kind, robot_model, recorded, reference, tmp_path):
    robot_extra()
    store = _store()
    times, pressures = recorded
    omega = 0.05 * np.cos(times)
    bag = _write_bag(kind, tmp_path / BAGS[kind], _messages(store, times, pressures, omega), store)
    # one FluidPressure topic per sensor, the header stamp as the time (nanoseconds round the times: 1e-6 deg)
    res, rows = track([robot_model, "--input", bag, "--topics", "/p1,/p2,/p3,/p4", "--gyro-topic", "/imu"])
    assert res.exit_code == 0, res.output
    _alpha_agrees(rows, reference, 1e-6)
    np.testing.assert_array_equal([r["gyro_rad_s"] for r in rows], omega)
    # one Float64MultiArray topic (no header: the record time), repeated --topic for the per-sensor form too
    res, rows = track([robot_model, "--input", bag, "--topic", "/pressures"])
    assert res.exit_code == 0, res.output
    _alpha_agrees(rows, reference, 1e-6)
    res, rows = track([robot_model, "--input", bag, *[a for i in range(4) for a in ("--topic", f"/p{i + 1}")]])
    _alpha_agrees(rows, reference, 1e-6)
    # wrong topic type, missing topic, wrong number of topics, no topic: one line each
    one_line_error(track([robot_model, "--input", bag, "--topic", "/imu"])[0],
                   rf"topic '/imu' is {IMU}; expected one {ARRAY} topic or 4 {FLUID} topics")
    one_line_error(track([robot_model, "--input", bag, "--topic", "/p9"])[0], r"has no topic '/p9'; it has: /imu \(")
    one_line_error(track([robot_model, "--input", bag, "--topics", "/p1,/p2"])[0], r"2 sensor_msgs/msg/FluidPressure topics given, the model has 4")
    one_line_error(track([robot_model, "--input", bag, "--topic", "/pressures", "--gyro-topic", "/p1"])[0],
                   rf"--gyro-topic '/p1' is {FLUID}; expected {IMU}")
    one_line_error(track([robot_model, "--input", bag])[0], r"give --topic")


def test_bad_messages_and_truncated_bags(robot_model, recorded, reference, tmp_path):
    robot_extra()
    store = _store()
    times, pressures = recorded
    msgs = _messages(store, times, pressures)
    T = store.types
    layout = T["std_msgs/msg/MultiArrayLayout"](dim=[], data_offset=0)
    spoilt = [m for m in msgs if m[0] == "/pressures"]
    spoilt[7] = ("/pressures", ARRAY, spoilt[7][2], T[ARRAY](layout=layout, data=np.ones(3)))  # a message with 3 values
    bag = _write_bag("mcap", tmp_path / "spoilt.mcap", spoilt, store)
    out = tmp_path / "bag.jsonl"
    res, _ = track([robot_model, "--input", bag, "--topic", "/pressures", "--output", out])
    one_line_error(res, r"^error: message 8 on '/pressures' \(t = 0\.35 s\): 3 values, but the model has 4 sensors; "
                        r"the 7 estimates before it are in")
    _alpha_agrees(jsonl(out), reference[:7], 1e-6)
    res, rows = track([robot_model, "--input", bag, "--topic", "/pressures", "--on-error", "warn"])
    assert res.exit_code == 0 and len(rows) == 60 and res.stderr.count("warning: message 8") == 1, res.output
    # truncated files: a ROS 1 bag cut in half, a ROS 2 sqlite3 bag's database cut, an MCAP file cut
    for kind in ("ros1", "ros2-sqlite3", "mcap"):
        path = _write_bag(kind, tmp_path / f"cut-{BAGS[kind]}", msgs, store)
        data = path / f"{path.name}.db3" if path.is_dir() else path
        data.write_bytes(data.read_bytes()[: data.stat().st_size // 2])
        out = tmp_path / f"cut-{kind}.jsonl"
        res, _ = track([robot_model, "--input", path, "--topic", "/pressures", "--output", out])
        line = one_line_error(res, rf"bag '.*cut-{BAGS[kind]}'")
        assert "truncated" in line or "corrupt" in line or "cannot read" in line, line
        kept = jsonl(out) if out.exists() else []
        assert f"the {len(kept)} estimates before it" in line if kept else "estimates before it" not in line
        _alpha_agrees(kept, reference[: len(kept)], 1e-6)
