"""The user's own robot: init -> build -> model file -> live estimation (issue 5)."""

import json
import pickle
import re
from dataclasses import fields, replace
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

import lateralline
from lateralline import load_scenario
from lateralline.cli import app
from lateralline.errors import ModelFileError, StreamError
from lateralline.estimation import Estimator
from lateralline.io import load_model, save_model
from lateralline.offline import build_model
from lateralline.scenario import SECTIONS, scenario_template
from lateralline.studies import run_estimation_study

runner = CliRunner()
SRC = Path(lateralline.__file__).parent
# a cheaper field grid and training than the defaults; everything the filter sees is as in the default study
SETTINGS = ["field.nx=41", "field.ny=21", "mapping.restarts=2", "motion.duration_s=3"]


@pytest.fixture(scope="module")
def scenario():
    return load_scenario("joukowski", SETTINGS)


@pytest.fixture(scope="module")
def model_path(scenario, tmp_path_factory):
    path = tmp_path_factory.mktemp("model") / "model.nc"
    save_model(build_model(scenario), path)
    return path


@pytest.fixture(scope="module")
def study(scenario):
    return run_estimation_study(scenario)


def _csv(times, pressures, header=True):
    lines = ["t, p1, p2, p3, p4"] if header else []
    for t, p in zip(times, pressures):
        lines.append(",".join([repr(float(t))] + ["" if np.isnan(x) else repr(float(x)) for x in p]))
    return "\n".join(lines) + "\n"


def _one_line_error(res, pattern):
    assert res.exit_code == 3, res.output
    text = res.stderr.strip().splitlines()
    assert len(text) == 1 and "Traceback" not in res.output, res.output
    assert re.search(pattern, text[0]), text[0]


# ------------------------------------------------------------ equivalence
def test_track_reproduces_the_batch_study_sample_for_sample(study, model_path, tmp_path, monkeypatch):
    run = study.run
    # constant work per sample (what keeps it up with the 20 Hz rate; its speed is measured by benchmarks/bench_track.py):
    # one filter prediction between samples and one update per sample, nothing replayed of the past
    calls = {"predict": 0, "update": 0}
    cls = type(study.model.make_filter())
    for name in calls:
        def counted(self, *args, _real=getattr(cls, name), _name=name, **kwargs):  # noqa: B008
            calls[_name] += 1
            return _real(self, *args, **kwargs)
        monkeypatch.setattr(cls, name, counted)
    res = runner.invoke(app, ["track", str(model_path)], input=_csv(run.times, run.pressures))
    monkeypatch.undo()
    assert res.exit_code == 0, res.output
    rows = [json.loads(line) for line in res.stdout.splitlines()]
    assert len(rows) == run.times.size == 61
    np.testing.assert_allclose([r["t_s"] for r in rows], run.times, rtol=0, atol=0)
    np.testing.assert_allclose([r["coefficients"] for r in rows], run.coeff_map, rtol=0, atol=1e-9)
    np.testing.assert_allclose([r["coefficients_mean"] for r in rows], run.coeff_mean, rtol=0, atol=1e-9)
    np.testing.assert_allclose([r["alpha_deg"] for r in rows], np.degrees(run.alpha_est), rtol=0, atol=1e-9)
    np.testing.assert_allclose([r["speed_m_s"] for r in rows], run.speed_est, rtol=0, atol=1e-9)
    np.testing.assert_allclose([r["alpha_interval_deg"] for r in rows], np.degrees(run.alpha_interval), rtol=0, atol=1e-9)
    np.testing.assert_allclose([r["speed_interval_m_s"] for r in rows], run.speed_interval, rtol=0, atol=1e-9)
    assert {r["health"] for r in rows} == {"ok"}
    # the true angle lies inside most 95 % intervals, as in the batch study
    lo, hi = np.array([r["alpha_interval_deg"] for r in rows]).T
    a = np.degrees(run.alpha_true)
    assert np.mean((a >= lo) & (a <= hi)) > 0.7
    # (plus the one update of a zero reading on a copy of the filter when the estimator is made: the set-up of issue 22)
    assert calls == {"predict": 60, "update": 61 + 1}
    assert re.search(r"61 samples; per-sample latency .* median [\d.]+ ms, 95th percentile [\d.]+ ms, max [\d.]+ ms", res.stderr)
    # --input FILE and --output FILE give the same lines
    src, dst = tmp_path / "p.csv", tmp_path / "e.jsonl"
    src.write_text(_csv(run.times, run.pressures))
    res = runner.invoke(app, ["track", str(model_path), "--input", str(src), "--output", str(dst)])
    assert res.exit_code == 0, res.output
    back = [json.loads(line) for line in dst.read_text().splitlines()]
    assert [r["coefficients"] for r in back] == [r["coefficients"] for r in rows]


def test_estimator_api_and_missing_readings(study, model_path, scenario):
    run = study.run
    est = Estimator(load_model(model_path, scenario))
    assert est.n_sensors == 4
    for k in range(5):
        e = est.update(run.times[k], run.pressures[k])
        np.testing.assert_allclose(e.coefficients, run.coeff_map[k], atol=1e-9)
    with pytest.raises(StreamError, match="not after the previous sample"):
        est.update(run.times[3], run.pressures[5])
    with pytest.raises(ModelFileError, match="has 4 sensors, got 3 pressures"):
        est.update(run.times[5], run.pressures[5][:3])
    # a missing reading is missing, not zero: it equals the filter fed NaN pairs, and differs from a zero reading
    p = run.pressures[5].copy()
    p[1] = np.nan
    before = est.filter.posterior_.copy()
    e_nan = est.update(run.times[5], p)
    assert e_nan.health == "missing:2" and e_nan.missing == (1,) and e_nan.dof == 2
    filt = est.model.make_filter()
    filt.reset(before)
    filt.predict(run.times[5] - run.times[4])
    z = np.array([p[i] - p[j] for i, j in lateralline.sensors.pair_indices(4)])
    np.testing.assert_allclose(filt.update(z).map, e_nan.coefficients, rtol=1e-12)  # reset renormalises: rounding
    replay = Estimator(est.model)  # the same first five samples, then a zero reading instead of the missing one
    for k in range(5):
        replay.update(run.times[k], run.pressures[k])
    e_zero = replay.update(run.times[5], np.where(np.isnan(p), 0.0, p))
    assert np.abs(e_zero.coefficients - e_nan.coefficients).max() > 1e-3
    # no reading at all: the prediction alone
    e_none = est.update(run.times[6], np.full(4, np.nan))
    assert e_none.health == "no-data" and np.isnan(e_none.misfit) and e_none.dof == 0
    d = e_none.to_dict()
    assert d["health"] == "no-data" and d["misfit"] is None and json.dumps(d)


def test_health_flags_outside_the_envelope(model_path):
    from lateralline.bodies import joukowski_foil
    from lateralline.flow import TrueFlow

    est = Estimator(load_model(model_path))
    flow = TrueFlow(joukowski_foil(0.192, 0.038), np.zeros(1, complex), est.model.layout.theta)
    ok = est.update(0.0, flow.sensor_pressure(0.3, np.radians(3.0)))
    assert ok.health == "ok" and ok.misfit < 20 and not ok.on_edge
    assert abs(np.degrees(ok.alpha) - 3.0) < 0.5 and abs(ok.speed - 0.3) < 0.01
    est.reset()
    fast = est.update(0.0, flow.sensor_pressure(0.8, 0.0))  # twice the library's fastest speed
    assert fast.health == "outside-envelope" and fast.on_edge
    est.reset()
    p = flow.sensor_pressure(0.3, 0.0)
    p[2] += 300.0  # a faulty sensor: no flow of the model explains the readings
    bad = est.update(0.0, p)
    assert bad.health == "outside-envelope" and bad.misfit > 100


def test_track_stream_handling(study, model_path):
    run = study.run
    t, p = run.times[:4], run.pressures[:4].copy()
    p[2, 3] = np.nan
    text = "# recorded on the bench\n\n" + _csv(t, p).replace("nan", "")
    res = runner.invoke(app, ["track", str(model_path)], input=text)
    assert res.exit_code == 0, res.output
    rows = [json.loads(line) for line in res.stdout.splitlines()]
    assert [r["health"] for r in rows] == ["ok", "ok", "missing:4", "ok"]
    est = Estimator(load_model(model_path))
    ref = [est.update(tk, pk).coefficients.tolist() for tk, pk in zip(t, p)]
    assert [r["coefficients"] for r in rows] == ref
    body = _csv(t, p, header=False).splitlines()
    cases = [
        ("\n".join(body[:2] + ["0.3, 1, 2, 3"]), r"^error: line 3: 4 fields, but the model has 4 sensors, so each line must be t, p1, \.\.\., p4 \(5 fields\)"),
        ("\n".join(body[:2] + ["0.3, 1, 2, 3, x"]), r"^error: line 3, field 5: 'x' is not a number"),
        ("\n".join(body[:2] + ["0.05, 1, 2, 3, 4"]), r"^error: line 3: sample time 0\.05 s is not after the previous sample's 0\.05 s"),
        ("\n".join(body[:2] + [", 1, 2, 3, 4"]), r"^error: line 3: the time \(field 1\) is missing"),
        ("\n".join(body[:2] + ["t, p1, p2, p3, p4"]), r"^error: line 3, field 1: 't' is not a number"),
    ]
    for stream, pattern in cases:
        res = runner.invoke(app, ["track", str(model_path)], input=stream + "\n")
        _one_line_error(res, pattern)
        assert len(res.stdout.splitlines()) == 2  # the samples before the bad line were estimated


# ------------------------------------------------------------ model files
def test_model_file_round_trip(model_path, scenario, study):
    m = load_model(model_path, scenario)
    assert m.version == lateralline.__version__ and m.created and m.scenario == scenario
    assert m.n_modes == 2 and m.n_sensors == 4 and m.measurement.forms_.shape == (6, 3, 3)
    np.testing.assert_array_equal(m.layout.theta, study.model.layout.theta)
    np.testing.assert_array_equal(m.measurement.sensor_modes_, study.model.pod.modes_at(study.model.layout.theta, 2))
    c = study.run.coeff_map[-1]
    np.testing.assert_allclose(m.speed_field(c), study.model.snapshots.to_image(study.model.pod.reconstruct_speed(c)), rtol=1e-14)
    a, q = m.mapping.predict(m.library_coefficients)
    assert np.degrees(np.abs(a - m.library_alpha)).max() < 0.5 and np.abs(q - m.library_speed).max() < 0.01


def test_truncated_model_file(model_path, tmp_path):
    path = tmp_path / "truncated.nc"
    path.write_bytes(model_path.read_bytes()[: model_path.stat().st_size // 2])
    with pytest.raises(ModelFileError, match="cannot be read as netCDF/HDF5 .*truncated"):
        load_model(path)
    with pytest.raises(ModelFileError, match="does not exist"):
        load_model(tmp_path / "nosuch.nc")
    res = runner.invoke(app, ["track", str(path)], input="0, 1, 2, 3, 4\n")
    _one_line_error(res, r"^error: model file .*truncated\.nc' cannot be read")
    assert res.stdout == ""


def _rehash(f, name):
    """The checksum the format documents: SHA-256 of name, shape and little-endian float64 bytes, NUL-separated."""
    import hashlib

    values = np.ascontiguousarray(f[name][...], dtype="<f8")
    h = hashlib.sha256()
    for part in (name.encode(), str(values.shape).encode(), values.tobytes()):
        h.update(part)
        h.update(b"\0")
    f[name].attrs["sha256"] = h.hexdigest()


def _scale_mode(f):
    f["sensor_modes"][0, 0, 1] *= 2.0
    _rehash(f, "sensor_modes")  # an edit that also updates the checksum is still caught by the consistency checks


HAND_EDITS = {
    "one value": (lambda f: f["noise_sigma"].__setitem__(0, 1.0), "array 'noise_sigma' does not match its checksum"),
    "scenario": (lambda f: f.attrs.__setitem__("scenario_toml", f.attrs["scenario_toml"].replace("chord_m = 0.192", "chord_m = 0.3")),
                 "stored scenario does not match its checksum"),
    "attribute": (lambda f: f.attrs.__setitem__("credibility", 0.5), "attributes do not match their checksum"),
    "format": (lambda f: f.attrs.__setitem__("format", "something-else"), r"not a lateralline model file \(format attribute 'something-else'"),
    "version": (lambda f: f.attrs.__setitem__("format_version", 99), "model format version 99; this lateralline reads version 1"),
    "rehashed": (_scale_mode, "measurement forms differ from those of the stored sensor modes"),
}


@pytest.mark.parametrize("edit", HAND_EDITS)
def test_hand_edited_model_files(model_path, tmp_path, edit):
    change, pattern = HAND_EDITS[edit]
    path = tmp_path / "edited.nc"
    path.write_bytes(model_path.read_bytes())
    with h5py.File(path, "r+") as f:
        change(f)
    with pytest.raises(ModelFileError, match=pattern):
        load_model(path)


def test_model_file_lacking_an_array(model_path, tmp_path):
    import xarray as xr

    with xr.open_dataset(model_path, engine="h5netcdf", decode_cf=False) as ds:
        ds.load().drop_vars("filter_upper").to_netcdf(tmp_path / "lacking.nc", engine="h5netcdf")
    with pytest.raises(ModelFileError, match="lacks the array 'filter_upper'"):
        load_model(tmp_path / "lacking.nc")


def test_model_from_another_scenario(model_path, scenario, study):
    other = load_scenario("joukowski", SETTINGS + ["body.chord_m=0.25", "sensors.noise_pa=3"])
    with pytest.raises(ModelFileError, match=r"built from a different scenario: body\.chord_m = 0\.192 in the model, 0\.25 in 'joukowski'; field\.x_min_m = .* \(and 3 more\)"):
        load_model(model_path, other)
    res = runner.invoke(app, ["track", str(model_path), "--scenario", "circle"], input="")
    _one_line_error(res, r"^error: model file .* was built from a different scenario: body\.kind = 'joukowski' in the model, 'circle' in 'circle'")
    # a six-sensor robot's stream into a four-sensor model
    six = "0.0, 1, 2, 3, 4, 5, 6\n"
    res = runner.invoke(app, ["track", str(model_path)], input=six)
    _one_line_error(res, r"^error: line 1: 7 fields, but the model has 4 sensors")


def test_loading_never_unpickles(model_path, monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a model file must never be unpickled")

    monkeypatch.setattr(pickle, "loads", refuse)
    monkeypatch.setattr(pickle, "load", refuse)
    monkeypatch.setattr(pickle, "Unpickler", refuse)
    monkeypatch.setattr(np, "load", refuse)
    est = Estimator(load_model(model_path))
    assert est.update(0.0, [1.0, 2.0, 3.0, 4.0]).health in ("ok", "outside-envelope")
    for path in SRC.rglob("*.py"):  # no module of the package unpickles or evaluates anything
        source = path.read_text()
        assert not re.search(r"import pickle|pickle\.|allow_pickle=True|\beval\(|\bexec\(", source), path
        assert all("allow_pickle=False" in call for call in re.findall(r"np\.load\([^)]*\)", source)), path


# ------------------------------------------------------------ init / build
def test_init_writes_every_key_and_loads_back(tmp_path):
    res = runner.invoke(app, ["init", str(tmp_path / "robot")])
    assert res.exit_code == 0, res.output
    path = tmp_path / "robot" / "scenario.toml"
    text = path.read_text()
    assert text == scenario_template()
    for sec, cls in SECTIONS.items():
        assert f"\n[{sec}]\n" in text
        for f in fields(cls):
            assert re.search(rf"\n# [^\n]*default: [^\n]+\n{f.name} = ", text), f"{sec}.{f.name}"
    assert "# foil chord [m]; for \"contour\", the body's length in x; default: 0.192\nchord_m = 0.192\n" in text
    assert replace(load_scenario(path), name="x") == replace(load_scenario("joukowski"), name="x")
    res = runner.invoke(app, ["init", str(tmp_path / "robot")])
    _one_line_error(res, "already exists")
    assert path.read_text() == text


def test_build_command(tmp_path):
    out = tmp_path / "m.nc"
    res = runner.invoke(app, ["build", "circle", "--out", str(out), "--json", "--set", "field.nx=31", "--set", "field.ny=17",
                              "--set", "mapping.kind=interpolation", "--set", "sensors.angles_deg=[150, 175, 185, 210]"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert s["n_sensors"] == 4 and s["n_modes"] == 2 and s["mapping"] == "interpolation" and s["bytes"] == out.stat().st_size
    m = load_model(out)
    assert m.scenario.body.kind == "circle" and np.degrees(m.layout.theta).round(6).tolist() == [150, 175, 185, 210]
    assert not list(tmp_path.glob("*.part"))
    _one_line_error(runner.invoke(app, ["build", "circle", "--out", str(tmp_path)]), "is a directory")
    _one_line_error(runner.invoke(app, ["build", "circle", "--out", str(out), "--set", "pod.n_modes=3"]), "2 modes with non-zero energy")
