"""`lateralline track --foxglove`: a Foxglove WebSocket protocol client subscribes and receives the estimates and the field.

The client is the test's own (the ``websockets`` package speaking the
protocol's JSON control messages and binary message frames on 127.0.0.1),
and the protobuf payloads are decoded by the small wire-format reader below,
not by the SDK.  References: the JSON lines `track` prints and the POD's own
reconstruction of the field.  Skips with a message where ``foxglove-sdk`` or
``websockets`` is absent.
"""

import asyncio
import json
import struct
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline.cli import app

sys.path.insert(0, str(Path(__file__).parent))
from live_helpers import Track, csv_lines  # noqa: E402

runner = CliRunner()
#: the SDK's subprotocol, and the older name of the same protocol that earlier servers speak
SUBPROTOCOLS = ["foxglove.sdk.v1", "foxglove.websocket.v1"]
TOPICS = ("/lateralline/estimate", "/lateralline/pressures", "/lateralline/field", "/lateralline/field_image", "/lateralline/body")


def _varint(buf, i):
    out, shift = 0, 0
    while True:
        b = buf[i]
        i += 1
        out |= (b & 0x7F) << shift
        shift += 7
        if b < 0x80:
            return out, i


def protobuf_fields(buf):
    """Field number -> list of raw values of one protobuf message (varint int, fixed32/64 bytes, length-delimited bytes)."""
    out, i = {}, 0
    while i < len(buf):
        key, i = _varint(buf, i)
        number, wire = key >> 3, key & 7
        if wire == 0:
            value, i = _varint(buf, i)
        elif wire == 1:
            value, i = buf[i:i + 8], i + 8
        elif wire == 2:
            n, i = _varint(buf, i)
            value, i = buf[i:i + n], i + n
        elif wire == 5:
            value, i = buf[i:i + 4], i + 4
        else:
            raise AssertionError(f"wire type {wire}")
        out.setdefault(number, []).append(value)
    return out


def _u32(raw):
    return raw if isinstance(raw, int) else struct.unpack("<I", raw)[0]


async def _session(url, track, lines, n_samples):
    import websockets

    async with websockets.connect(url, subprotocols=SUBPROTOCOLS, max_size=None) as ws:
        assert ws.subprotocol in SUBPROTOCOLS
        channels, server = {}, None
        while len(channels) < len(TOPICS):
            msg = json.loads(await asyncio.wait_for(ws.recv(), 60))
            if msg["op"] == "serverInfo":
                server = msg
            elif msg["op"] == "advertise":
                channels.update({c["topic"]: c for c in msg["channels"]})
        subs = {k + 1: c["topic"] for k, c in enumerate(channels[t] for t in TOPICS)}
        await ws.send(json.dumps({"op": "subscribe", "subscriptions": [{"id": k, "channelId": channels[t]["id"]} for k, t in subs.items()]}))
        # the server handles a connection's requests in order: once it has answered a later one (here refused, the server
        # has no parameters), the subscription is in place and no sample is published before it
        await ws.send(json.dumps({"op": "getParameters", "parameterNames": [], "id": "sync"}))
        while True:
            msg = await asyncio.wait_for(ws.recv(), 60)
            if isinstance(msg, str) and json.loads(msg)["op"] == "status":
                break
        got = {t: [] for t in TOPICS}
        await asyncio.to_thread(track.send, lines)
        while min(len(m) for m in got.values()) < n_samples:  # every topic has one message per sample
            frame = await asyncio.wait_for(ws.recv(), 60)
            if isinstance(frame, bytes) and frame[0] == 0x01:  # message data: opcode, subscription id, log time [ns], payload
                sid, _ = struct.unpack("<IQ", frame[1:13])
                got[subs[sid]].append(frame[13:])
        return server, channels, got


def test_a_protocol_client_receives_the_estimates_and_the_field(live_study, live_model_file):
    pytest.importorskip("foxglove", reason="foxglove-sdk is not installed (pip install 'lateralline[robot]')")
    pytest.importorskip("websockets", reason="websockets is not installed (pip install 'lateralline[test]')")
    run, model = live_study.run, live_study.model
    lines = csv_lines(run.times[:30], run.pressures[:30])
    track = Track(live_model_file, "--foxglove", "127.0.0.1:0")
    try:
        url = track.stderr_line("track: Foxglove WebSocket at ").split(" at ")[1]
        assert url.startswith("ws://127.0.0.1:")
        server, channels, got = asyncio.run(_session(url, track, lines, 30))
        rows = track.results(30)
        assert track.finish() == 0
    finally:
        track.kill()
    assert server["name"] == "lateralline joukowski"
    # the channels and their schemas
    est = channels["/lateralline/estimate"]
    assert est["encoding"] == "json" and est["schemaEncoding"] == "jsonschema"
    schema = json.loads(est["schema"])
    assert {"alpha_deg", "alpha_low_deg", "alpha_high_deg", "speed_m_s", "speed_low_m_s", "speed_high_m_s", "health"} <= set(schema["properties"])
    assert channels["/lateralline/field"]["schemaName"] == "foxglove.Grid" and channels["/lateralline/field"]["encoding"] == "protobuf"
    assert channels["/lateralline/field_image"]["schemaName"] == "foxglove.RawImage"
    # alpha and Q as track printed them, sample for sample
    assert {t: len(m) for t, m in got.items()} == dict.fromkeys(TOPICS, 30)
    msgs = [json.loads(m) for m in got["/lateralline/estimate"]]
    np.testing.assert_array_equal([m["t_s"] for m in msgs], run.times[:30])
    np.testing.assert_allclose([m["alpha_deg"] for m in msgs], [r["alpha_deg"] for r in rows], rtol=0, atol=1e-12)
    np.testing.assert_allclose([[m["speed_low_m_s"], m["speed_high_m_s"]] for m in msgs], [r["speed_interval_m_s"] for r in rows])
    assert [m["health"] for m in msgs] == [r["health"] for r in rows]
    assert all(m["health_ok"] == (m["health"] == "ok") for m in msgs)
    pressures = [json.loads(m)["pressures_pa"] for m in got["/lateralline/pressures"]]
    np.testing.assert_array_equal(pressures, run.pressures[:30])
    # the last grid: the POD's speed field for the last MAP coefficients, on the model's grid
    grid = protobuf_fields(got["/lateralline/field"][-1])
    nx, ny = model.field_x.size, model.field_y.size
    assert _u32(grid[4][0]) == nx and _u32(grid[6][0]) == 4 * nx and _u32(grid[7][0]) == 4  # columns, row and cell strides
    field = protobuf_fields(grid[8][0])
    assert field[1][0] == b"speed" and field[3][0] == 7  # float32
    speed = np.frombuffer(grid[9][0], "<f4").reshape(ny, nx)
    mask = model.field_mask
    c = np.array(rows[-1]["coefficients"])
    np.testing.assert_allclose(speed[mask], model.pod.reconstruct_speed(c), rtol=1e-6)
    assert np.isnan(speed[~mask]).all()
    cell = protobuf_fields(grid[5][0])
    np.testing.assert_allclose(struct.unpack("<d", cell[1][0])[0], np.diff(model.field_x)[0], rtol=1e-12)
    # the picture: ny x nx RGB, +y up
    image = protobuf_fields(got["/lateralline/field_image"][-1])
    width, height, step = (_u32(image[k][0]) for k in (2, 3, 5))
    assert (width, height, step, image[4][0]) == (nx, ny, 3 * nx, b"rgb8")
    rgb = np.frombuffer(image[6][0], np.uint8).reshape(ny, nx, 3)
    assert (rgb[::-1][~mask] == (89, 89, 89)).all() and len({tuple(p) for p in rgb[::-1][mask]}) > 20


def test_without_the_sdk_the_option_is_refused_in_one_line(live_model_file, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "foxglove", None)  # as if foxglove-sdk were not installed
    out = tmp_path / "est.jsonl"
    res = runner.invoke(app, ["track", str(live_model_file), "--foxglove", "--output", str(out)], input="0,1,2,3,4\n")
    assert res.exit_code == 3 and res.stderr.count("\n") == 1, res.output
    assert "--foxglove needs the foxglove-sdk package: pip install 'lateralline[robot]'" in res.stderr
    assert not out.exists()
