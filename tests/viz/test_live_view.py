"""`lateralline track --view`: the frames, the event stream, and the page in a real browser (headless Chromium).

References not from the view's code: the POD's own reconstruction of the
field (``POD.reconstruct_speed``, from the study's fitted modes, not the
model file's copy), matplotlib's viridis table, the JSON lines `track`
prints, and the pixels Chromium draws.  The browser test skips with a
message where Chromium or Playwright for Python is absent.
"""

import base64
import http.client
import json
import shutil
import socket
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline.cli import app
from lateralline.estimation import Estimator
from lateralline.viz import live_view
from lateralline.viz.live_frames import colour_map, parse_address, sample_frame, speed_field_of, view_setup
from lateralline.viz.live_view import LiveView

sys.path.insert(0, str(Path(__file__).parent))
from live_helpers import Track, csv_lines  # noqa: E402

runner = CliRunner()
CHROMIUM = shutil.which("chromium") or "/usr/bin/chromium"
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync"]


# ------------------------------------------------------------------ frames
@pytest.mark.parametrize("text, expected", [
    ("", ("127.0.0.1", 8850)), ("9000", ("127.0.0.1", 9000)), (":0", ("127.0.0.1", 0)), ("0.0.0.0:80", ("0.0.0.0", 80)),
    ("localhost", ("localhost", 8850)), ("[::1]:81", ("::1", 81)), ("[::1]", ("::1", 8850)),
])
def test_addresses(text, expected):
    assert parse_address(text, "--view", 8850) == expected


@pytest.mark.parametrize("text", ["host:port", "1.2.3.4:65536", "[::1", "[::1]x", "a:-1"])
def test_bad_addresses_are_refused_naming_the_option(text):
    with pytest.raises(ValueError, match=r"^--view "):
        parse_address(text, "--view", 8850)


def test_colour_map_is_matplotlibs_viridis():
    import matplotlib

    s = np.arange(256) / 255  # the table's own levels
    theirs = matplotlib.colormaps["viridis"](s)[:, :3] * 255
    assert np.abs(colour_map(0.5 * s, 0.5) - theirs).max() <= 0.5
    mid = colour_map(0.5 * (s[:-1] + 0.5 / 255), 0.5).astype(float)  # half-way between levels: between their colours
    assert np.all((mid >= np.minimum(theirs[:-1], theirs[1:]) - 0.5) & (mid <= np.maximum(theirs[:-1], theirs[1:]) + 0.5))
    assert tuple(colour_map(np.nan, 1.0)) == (89, 89, 89)  # the body
    assert tuple(colour_map(7.0, 1.0)) == tuple(colour_map(1.0, 1.0))  # clipped to the scale


def test_field_is_the_pods_reconstruction(live_study):
    model = live_study.model
    c = live_study.run.coeff_map[[0, 40, 120]]
    ours = speed_field_of(model, c)
    assert ours.shape == (3,) + model.field_mask.shape
    np.testing.assert_allclose(ours[:, model.field_mask], model.pod.reconstruct_speed(c), rtol=1e-12)
    assert np.isnan(ours[:, ~model.field_mask]).all()  # inside the body


def test_joint_fields_leave_the_pressure_channel_out(live_study):
    """A (u, v, p) model: the speed is |(u, v)| whatever the pressure rows hold."""
    from dataclasses import replace

    model = live_study.model
    sc = model.scenario
    joint = replace(model, scenario=replace(sc, pod=replace(sc.pod, formulation="joint")),
                    field_modes=np.vstack([model.field_modes, np.full((model.field_modes.shape[0] // 2, model.n_modes), 7.0)]),
                    field_mean=np.concatenate([model.field_mean, np.full(model.field_mean.size // 2, 3.0)]))
    c = live_study.run.coeff_map[5]
    np.testing.assert_allclose(speed_field_of(joint, c), speed_field_of(model, c), rtol=1e-12)


def test_a_body_that_cannot_be_made_leaves_the_outline_out(live_study):
    """A model file whose scenario names a contour file that is gone: the page shows the grid's solid points only."""
    from dataclasses import replace

    model = live_study.model
    sc = replace(model.scenario, body=replace(model.scenario.body, kind="contour", contour="/nonexistent/foil.dat"))
    setup = view_setup(replace(model, scenario=sc, body=None))  # as read from a file: no body object
    assert setup["outline_xy_m"] == [] and setup["n_sensors"] == 4


def test_setup_carries_the_modes_as_float32(live_study):
    model = live_study.model
    setup = view_setup(model)
    f = setup["field"]
    modes = np.frombuffer(base64.b64decode(f["modes"]), "<f4").reshape(-1, f["n_modes"])
    np.testing.assert_array_equal(modes, model.field_modes.astype(np.float32))
    mask = np.frombuffer(base64.b64decode(f["mask"]), np.uint8).reshape(model.field_mask.shape)
    assert f["n_points"] == mask.sum() == model.pod.field_points_.size
    outline = np.array(setup["outline_xy_m"])
    assert len(outline) >= 400 and np.allclose(outline[0], outline[-1], atol=1e-12) and setup["n_sensors"] == 4  # closed
    np.testing.assert_allclose(np.ptp(outline[:, 0]), 0.192, rtol=1e-3)  # the 19.2 cm chord
    # the colour scale covers the free streams of the library (0.2 .. 0.4 m/s) and is a round number
    assert 0.4 <= setup["speed_max_m_s"] <= 1.0 and (setup["speed_max_m_s"] * 20) % 1 == pytest.approx(0, abs=1e-9)


# ------------------------------------------------------------ event stream
def _events(conn, n):
    """The first ``n`` ``sample`` events of an open /events response."""
    out, event = [], None
    while len(out) < n:
        line = conn.fp.readline().decode()
        assert line, "the event stream ended"
        if line.startswith("event: "):
            event = line[7:].strip()
        elif line.startswith("data: ") and event == "sample":
            out.append(json.loads(line[6:]))
    return out


def test_event_stream_replays_the_past_then_streams(live_study):
    run = live_study.run
    est = Estimator(live_study.model)
    results = []
    with LiveView(live_study.model, port=0) as view:
        host, port = "127.0.0.1", view.port
        for t, p in zip(run.times[:5], run.pressures[:5]):
            results.append(est.update(t, p))
            view.write(SimpleNamespace(t=t, pressures=p), results[-1])
        conn = http.client.HTTPConnection(host, port, timeout=60)
        conn.request("GET", "/events")
        resp = conn.getresponse()
        assert resp.getheader("Content-Type") == "text/event-stream"
        first = _events(resp, 5)  # the history
        for t, p in zip(run.times[5:12], run.pressures[5:12]):
            results.append(est.update(t, p))
            view.write(SimpleNamespace(t=t, pressures=p), results[-1])
        frames = first + _events(resp, 7)
        np.testing.assert_allclose([f["alpha_deg"] for f in frames], [r.to_dict()["alpha_deg"] for r in results], rtol=0, atol=1e-12)
        np.testing.assert_allclose([f["speed_interval_m_s"] for f in frames], [r.to_dict()["speed_interval_m_s"] for r in results])
        assert [f["i"] for f in frames] == list(range(12)) and [f["health"] for f in frames] == [r.health for r in results]
        np.testing.assert_array_equal([f["pressures_pa"] for f in frames], run.pressures[:12])
        # the page and the set-up: self-contained, with a policy that lets it reach this server only
        page = http.client.HTTPConnection(host, port, timeout=60)
        page.request("GET", "/")
        r = page.getresponse()
        html = r.read().decode()
        assert "connect-src 'self'" in r.getheader("Content-Security-Policy") and "default-src 'none'" in r.getheader("Content-Security-Policy")
        assert "<canvas" in html and "http://" not in html and "https://" not in html and " src=" not in html
        page.request("GET", "/setup.json")
        assert json.loads(page.getresponse().read())["n_sensors"] == 4
        page.request("GET", "/nothing")
        assert page.getresponse().status == 404
    # closed: the page is told the stream ended, and the port is free again
    rest = resp.fp.read().decode()
    assert "event: end" in rest
    with socket.socket() as s:  # (with SO_REUSEADDR: the closed connections may linger in TIME_WAIT, a listener may not)
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", port))
        s.listen()


def test_a_page_that_falls_behind_loses_its_oldest_frames(live_study, monkeypatch):
    monkeypatch.setattr(live_view, "BACKLOG", 3)
    with LiveView(live_study.model, port=0) as view:
        inbox = view._connect()
        for i in range(10):
            view.publish({"i": i})
        assert [json.loads(inbox.get_nowait().split(b"data: ")[1])["i"] for _ in range(3)] == [7, 8, 9]
        assert view.n_published == 10
        late = view._connect()  # a page that connects now: the most recent of the history that fits its backlog
        assert [json.loads(late.get_nowait().split(b"data: ")[1])["i"] for _ in range(3)] == [7, 8, 9] and late.empty()


def test_frames_turn_missing_readings_into_null(live_study):
    run = live_study.run
    p = run.pressures[0].copy()
    p[2] = np.nan
    frame = sample_frame(0, p, Estimator(live_study.model).update(run.times[0], p))
    assert frame["pressures_pa"][2] is None and frame["health"] == "missing:3"
    json.dumps(frame, allow_nan=False)


# ------------------------------------------------------------ bad input
def test_bad_view_address_is_one_line_and_nothing_written(live_model_file, tmp_path):
    out = tmp_path / "est.jsonl"
    out.write_text('{"t_s": 0}\n')
    res = runner.invoke(app, ["track", str(live_model_file), "--view", "127.0.0.1:70000", "--output", str(out)], input="0,1,2,3,4\n")
    assert res.exit_code == 3 and res.stderr.count("\n") == 1, res.output
    assert "--view '127.0.0.1:70000': the port must be an integer from 0 to 65535" in res.stderr
    assert out.read_text() == '{"t_s": 0}\n'


def test_a_port_in_use_is_one_line(live_model_file):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        res = runner.invoke(app, ["track", str(live_model_file), "--view", f"127.0.0.1:{port}"], input="0,1,2,3,4\n")
    assert res.exit_code == 3 and res.stderr.count("\n") == 1, res.output
    assert f"the live view cannot listen on 127.0.0.1:{port}: Address already in use" in res.stderr


# ------------------------------------------------------------ in a browser
def _browser():
    sync_api = pytest.importorskip("playwright.sync_api", reason="Playwright for Python is not installed (pip install 'lateralline[robot]')")
    if not Path(CHROMIUM).exists():
        pytest.skip(f"headless Chromium is not installed ({CHROMIUM} missing: apt-get install chromium)")
    return sync_api


PIXELS = """(id) => {
  const c = document.getElementById(id), d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
  let h = 0; const colours = new Set();
  for (let i = 0; i < d.length; i += 4) { h = (h * 31 + d[i] * 65536 + d[i + 1] * 256 + d[i + 2]) % 2147483647; colours.add((d[i] << 16) | (d[i + 1] << 8) | d[i + 2]); }
  return [h, colours.size];
}"""
CANVASES = ("field", "alphaplot", "speedplot", "pressures", "healthbar")


def test_the_page_draws_and_updates_in_chromium(live_study, live_model_file):
    sync_api = _browser()
    run, pod, mask = live_study.run, live_study.model.pod, live_study.model.field_mask
    pressures = run.pressures.copy()
    pressures[50, 1] = np.nan  # a missing reading: the health flag shows it
    lines = csv_lines(run.times, pressures)
    track = Track(live_model_file, "--view", "127.0.0.1:0")
    try:
        url = track.stderr_line("track: live view at ").split(" at ")[1]
        track.send(lines[:21])  # the header and 20 samples
        rows = track.results(20)
        with sync_api.sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 900})
            requests, errors = [], []
            page.on("request", lambda r: requests.append(r.url))
            page.on("pageerror", lambda e: errors.append(str(e)))
            page.goto(url)
            page.wait_for_function("() => document.getElementById('count').textContent === '20'", timeout=60_000)
            before = {c: page.evaluate(PIXELS, c) for c in CANVASES}
            assert before["field"][1] > 50, before  # a colour map, not a blank canvas
            assert all(before[c][1] > 3 for c in CANVASES), before
            # the page's own reconstruction of the field is the POD's, for the MAP coefficients track printed
            field = np.array(page.evaluate("Array.from(window.lateralline.lastField)"))
            np.testing.assert_allclose(field, pod.reconstruct_speed(np.array(rows[-1]["coefficients"])), rtol=1e-5, atol=1e-6)
            assert field.size == mask.sum()
            track.send(lines[21:61])  # 40 more, the missing reading among them
            rows += track.results(40)
            page.wait_for_function("() => document.getElementById('count').textContent === '60'", timeout=60_000)
            after = {c: page.evaluate(PIXELS, c) for c in CANVASES}
            assert all(after[c][0] != before[c][0] for c in CANVASES), (before, after)
            assert page.text_content("#health") == rows[-1]["health"]
            assert page.text_content("#alpha") == f"{rows[-1]['alpha_deg']:.2f} °"
            healths = page.evaluate("window.lateralline.samples.map(s => s.health)")
            assert healths == [r["health"] for r in rows] and "missing:2" in healths
            assert track.finish() == 0
            page.wait_for_function("() => window.lateralline.ended", timeout=60_000)
            assert page.text_content("#status") == "ended"
            # the page's reconstruction for a `speed` POD (one channel: |mean + modes c|), on made-up modes
            rng = np.random.default_rng(3)
            modes, mean, c = rng.normal(size=(50, 3)), rng.normal(size=50), rng.normal(size=3)
            got = page.evaluate("""([modes, mean, c]) => {
                const s = window.lateralline;
                s.setup.field = {...s.setup.field, n_points: mean.length, n_modes: c.length, channels: 1};
                s.modes = Float32Array.from(modes); s.mean = Float32Array.from(mean);
                return Array.from(reconstruct(c));
            }""", [modes.ravel().tolist(), mean.tolist(), c.tolist()])
            np.testing.assert_allclose(got, np.abs(mean + modes @ c), rtol=1e-5, atol=1e-5)
            browser.close()
        assert not errors, errors
        origin = url.rstrip("/")
        assert requests and all(r.startswith(origin + "/") for r in requests), requests  # nothing from the network
        assert {r[len(origin):].split("?")[0] for r in requests} >= {"/", "/setup.json", "/events"}
    finally:
        track.kill()


@pytest.mark.parametrize("args, option", [(["--view", "--foxglove", "127.0.0.1:70000"], "--foxglove"),
                                          (["--foxglove", "--view", "127.0.0.1:70000"], "--view")])
def test_the_options_take_their_default_address_when_given_alone(live_model_file, args, option):
    """``--view`` followed by another option is the default address, not a value (the error names the other option)."""
    res = runner.invoke(app, ["track", str(live_model_file), *args], input="0,1,2,3,4\n")
    assert res.exit_code == 3 and res.stderr.count("\n") == 1, res.output
    assert res.stderr.startswith(f"error: {option} '127.0.0.1:70000': the port"), res.stderr


@pytest.mark.parametrize("args, expected", [
    (["m.nc", "--view"], ["m.nc", "--view", "127.0.0.1:8850"]),
    (["m.nc", "--view", "--input", "-"], ["m.nc", "--view", "127.0.0.1:8850", "--input", "-"]),
    (["m.nc", "--foxglove", "--view", ":0"], ["m.nc", "--foxglove", "127.0.0.1:8765", "--view", ":0"]),
    (["m.nc", "--view", "9000", "--force"], ["m.nc", "--view", "9000", "--force"]),
    (["m.nc", "--view=:9000"], ["m.nc", "--view=:9000"]),
    (["m.nc", "--input", "--view"], ["m.nc", "--input", "--view", "127.0.0.1:8850"]),
    (["m.nc", "--", "--view"], ["m.nc", "--", "--view"]),
])
def test_value_less_options_get_their_default(args, expected):
    from lateralline.cli.live import with_optional_values

    assert with_optional_values(args) == expected


def test_the_readings_shown_are_after_the_models_tare(live_study):
    """A calibrated model (its ``calibration`` subtracts per-sensor offsets): the page shows the readings the estimator uses."""
    offsets = np.array([101325.0, 101330.5, 101318.25, 101340.0])

    class Tare:  # the interface of lateralline calibrate's stored calibration
        def apply(self, p):
            return np.asarray(p) - offsets

    p = live_study.run.pressures[3]
    with LiveView(live_study.model, port=0) as view:
        view.model = SimpleNamespace(calibration=Tare())
        inbox = view._connect()
        view.write(SimpleNamespace(t=0.0, pressures=p + offsets), Estimator(live_study.model).update(0.0, p))
        frame = json.loads(inbox.get_nowait().split(b"data: ")[1])
    np.testing.assert_allclose(frame["pressures_pa"], p, rtol=0, atol=1e-9)
