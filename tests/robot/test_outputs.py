"""`track --output`: tailed while it runs, old-or-complete after a kill at any point, MCAP messages (issue 22, item 2).

The kills are made at exact points: from outside while FILE.partial grows
(the estimates so far are flushed in it), and from inside the process just
before and just after the rename that finishes the file (``os.replace``
patched to raise SIGKILL), so the test does not depend on timing.
"""

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))
from robot_helpers import cli_command, cli_env, csv_text, jsonl, one_line_error, robot_extra, track  # noqa: E402

KILL_AT_RENAME = """
import os, signal, sys
from lateralline.io import sinks
from lateralline.cli.app import main

point = sys.argv.pop(1)
real = os.replace

def replace(src, dst):
    if point == "before":
        os.kill(os.getpid(), signal.SIGKILL)
    real(src, dst)
    if point == "after":
        os.kill(os.getpid(), signal.SIGKILL)

sinks.os.replace = replace
main()
"""


def _previous(path):
    path.write_text('{"t_s": -1.0, "previous": true}\n')
    return path.read_bytes()


def _wait_lines(path, n, proc, timeout=120.0):
    deadline = time.monotonic() + timeout  # gives up on a hung process; not a timed assertion
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists() and path.read_bytes().count(b"\n") >= n:
            return path.read_text()
        time.sleep(0.02)
    raise AssertionError(f"{path} did not reach {n} lines (exit {proc.poll()})")


def _start(args, script=None):
    argv = [sys.executable, "-c", script, *args] if script else [*cli_command(), *args]
    return subprocess.Popen(argv, stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=cli_env())


def test_output_is_tailed_while_track_runs_and_kept_on_sigterm(robot_model, recorded, reference, tmp_path):
    out = tmp_path / "run.jsonl"
    old = _previous(out)
    partial = tmp_path / "run.jsonl.partial"
    lines = csv_text(*recorded).splitlines(keepends=True)
    proc = _start(["track", str(robot_model), "--output", str(out)])
    proc.stdin.write("".join(lines[:6]).encode())  # header and five samples; the stream stays open
    proc.stdin.flush()
    grown = _wait_lines(partial, 5, proc)  # what `tail -F run.jsonl.partial` shows while track runs
    assert [json.loads(x)["coefficients"] for x in grown.splitlines()] == [r["coefficients"] for r in reference[:5]]
    assert out.read_bytes() == old  # the finished file is still the previous one
    proc.stdin.write("".join(lines[6:21]).encode())
    proc.stdin.flush()
    _wait_lines(partial, 20, proc)
    proc.send_signal(signal.SIGTERM)  # ends the live stream: the 20 estimates are kept, complete
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err.decode()
    assert [r["coefficients"] for r in jsonl(out)] == [r["coefficients"] for r in reference[:20]]
    assert not partial.exists() and "track: 20 samples" in err.decode()


def test_a_kill_at_any_point_leaves_the_previous_file_or_the_complete_one(robot_model, recorded, reference, tmp_path):
    out = tmp_path / "run.jsonl"
    partial = tmp_path / "run.jsonl.partial"
    text = csv_text(*recorded).encode()
    # SIGKILL while the file grows: the previous file stays; the partial file holds whole lines of the estimates so far
    old = _previous(out)
    proc = _start(["track", str(robot_model), "--output", str(out)])
    proc.stdin.write(text[: text.index(b"\n0.5,") + 1])  # header and ten samples, each line whole
    proc.stdin.flush()
    _wait_lines(partial, 10, proc)
    proc.kill()
    proc.wait(timeout=60)
    assert out.read_bytes() == old
    assert [json.loads(x)["coefficients"] for x in partial.read_text().splitlines()] == [r["coefficients"] for r in reference[:10]]
    # SIGKILL just before the rename: the previous file; just after it: the complete new one
    for point, expect in (("before", None), ("after", reference)):
        old = _previous(out)
        proc = _start([point, "track", str(robot_model), "--output", str(out)], script=KILL_AT_RENAME)
        proc.communicate(text, timeout=300)
        assert proc.returncode == -signal.SIGKILL
        if expect is None:
            assert out.read_bytes() == old
        else:
            assert [r["coefficients"] for r in jsonl(out)] == [r["coefficients"] for r in expect] and not partial.exists()
    # the next run after a killed one replaces the stale partial file and finishes normally
    res, _ = track([robot_model, "--output", out], text)
    assert res.exit_code == 0 and len(jsonl(out)) == 61 and not partial.exists()
    # a run that estimates nothing leaves the previous file as it was and no partial file
    old = _previous(out)
    one_line_error(track([robot_model, "--output", out], "t, p1, p2, p3, p4\n")[0], r"^error: no samples in the input")
    assert out.read_bytes() == old and not partial.exists()


def test_mcap_output(robot_model, recorded, reference, tmp_path):
    robot_extra()
    from mcap.reader import make_reader
    from rosbags.highlevel import AnyReader

    out = tmp_path / "run.mcap"
    omega = 0.02 * np.arange(61)
    res, _ = track([robot_model, "--output", out], csv_text(*recorded, gyro=omega))
    assert res.exit_code == 0, res.output
    assert not (tmp_path / "run.mcap.partial").exists()
    with open(out, "rb") as f:  # the mcap package's reader: the records, schemas and encodings
        reader = make_reader(f)
        summary = reader.get_summary()
        schemas = {s.name: s.encoding for s in summary.schemas.values()}
        channels = {c.topic: (summary.schemas[c.schema_id].name, c.message_encoding) for c in summary.channels.values()}
        assert reader.get_header().profile == "ros2"
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
    assert schemas == {"lateralline_msgs/msg/FlowEstimate": "ros2msg", "std_msgs/msg/Float64MultiArray": "ros2msg",
                       "diagnostic_msgs/msg/DiagnosticArray": "ros2msg"}
    assert channels == {"/lateralline/estimate": ("lateralline_msgs/msg/FlowEstimate", "cdr"),
                        "/lateralline/coefficients": ("std_msgs/msg/Float64MultiArray", "cdr"),
                        "/lateralline/health": ("diagnostic_msgs/msg/DiagnosticArray", "cdr")}
    assert summary.statistics.message_count == 3 * 61 and metadata["lateralline"]["scenario"] == "joukowski"
    with AnyReader([out]) as bag:  # rosbags' reader: the messages decode from their embedded definitions
        msgs = {}
        for conn, log_ns, raw in bag.messages():
            msgs.setdefault(conn.topic, []).append((log_ns, bag.deserialize(raw, conn.msgtype)))
    est = [m for _, m in msgs["/lateralline/estimate"]]
    np.testing.assert_allclose([np.degrees(m.alpha) for m in est], [r["alpha_deg"] for r in reference], rtol=0, atol=1e-12)
    np.testing.assert_allclose([np.degrees(m.alpha_interval) for m in est], [r["alpha_interval_deg"] for r in reference], atol=1e-12)
    np.testing.assert_allclose([m.speed for m in est], [r["speed_m_s"] for r in reference], rtol=0, atol=0)
    np.testing.assert_array_equal([m.gyro for m in est], omega)
    np.testing.assert_allclose([m.header.stamp.sec + m.header.stamp.nanosec / 1e9 for m in est], recorded[0], atol=1e-9)
    assert [log for log, _ in msgs["/lateralline/estimate"]] == [int(round(t * 1e9)) for t in recorded[0]]
    assert [m.health for m in est] == [r["health"] for r in reference]
    assert [list(m.data) for _, m in msgs["/lateralline/coefficients"]] == [r["coefficients"] for r in reference]
    status = [m.status[0] for _, m in msgs["/lateralline/health"]]
    assert [s.message for s in status] == [r["health"] for r in reference] and {s.level for s in status if s.message == "ok"} == {0}
    # the next run replaces its own MCAP file; a file that is not one is kept unless --force
    assert track([robot_model, "--output", out], csv_text(*recorded))[0].exit_code == 0
    other = tmp_path / "notes.mcap"
    other.write_text("my notes\n")
    one_line_error(track([robot_model, "--output", other], csv_text(*recorded))[0], r"--force")
    assert other.read_text() == "my notes\n"
