"""The command line: scenarios, overrides, JSON summaries, errors, files."""

import json
import re
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline import load_scenario
from lateralline.cli import app
from lateralline.errors import ConfigError
from lateralline.scenario import scenario_to_toml

runner = CliRunner()
README = Path(__file__).resolve().parents[2] / "README.md"


def invoke(*args):
    return runner.invoke(app, list(args))


def test_config_show_round_trips(tmp_path):
    res = invoke("config", "show", "circle", "--set", "sensors.noise_fraction=0.05", "--set", "pod.n_modes=3")
    assert res.exit_code == 0, res.output
    path = tmp_path / "s.toml"
    path.write_text(res.output)
    sc = load_scenario(path)
    assert sc.body.kind == "circle" and sc.sensors.noise_fraction == 0.05 and sc.pod.n_modes == 3
    # the circle's derived field grid is +-2 D by +-D
    assert sc.field.x_max_m == pytest.approx(2 * 0.058) and sc.field.y_min_m == pytest.approx(-0.058)
    # filter.kind was not given: the model chose it, and the line says so (a TOML comment: the file loads the same)
    note = "  # filter.kind not set: the particle filter at 3 modes (the grid is not real-time there)"
    assert sc.filter.kind == "particle" and note in res.output
    assert scenario_to_toml(sc).replace('name = "s"', 'name = "circle"') == res.output.replace(note, "")
    explicit = invoke("config", "show", "circle", "--set", "pod.n_modes=3", "--set", "filter.kind=grid")
    assert 'kind = "grid"\n' in explicit.output and "not set" not in explicit.output  # the user's choice wins


def test_override_types_and_unknown_keys():
    sc = load_scenario("joukowski", ["sensors.angles_deg=[150, 170, 190, 210]", "pod.formulation=speed"])
    assert sc.sensors.angles_deg == [150, 170, 190, 210] and sc.pod.formulation == "speed"
    with pytest.raises(ConfigError, match=r"filter\.grid_pointz.*grid_points"):
        load_scenario("joukowski", ["filter.grid_pointz=3"])
    with pytest.raises(ConfigError, match="must be a number"):
        load_scenario("joukowski", ["body.chord_m=abc"])
    with pytest.raises(ConfigError, match="unknown scenario section"):
        load_scenario("joukowski", ["bodyy.chord_m=1"])


def test_estimate_joukowski_meets_thesis_level(tmp_path):
    res = invoke("estimate", "joukowski", "--json", "--out", str(tmp_path))
    assert res.exit_code == 0, res.output
    summary = json.loads(res.output)
    t = np.array(summary["times_s"])
    ebar = np.array(summary["ebar_percent"])
    assert len(t) == len(ebar) == len(summary["alpha_true_deg"]) == 201
    # alpha(t) = 5 deg sin(2 pi 0.2 t): at t = 1.25 s the peak
    assert summary["alpha_true_deg"][25] == pytest.approx(5.0)
    # thesis level: about 1 % (README: 0.94 % for seed 0)
    assert np.median(ebar[t >= 1.0]) <= 1.0
    assert summary["update_ms"] > 0
    # Fig. 5.4 tracking test: alpha from the mapping of the MAP coefficients, against the true sinusoid
    a_est = np.array(summary["alpha_est_deg"])
    a_true = np.array(summary["alpha_true_deg"])
    rmse = np.sqrt(np.mean((a_est - a_true)[t >= 1.0] ** 2))
    assert rmse < 0.4 and summary["alpha_rmse_after_1s_deg"] == pytest.approx(rmse)  # README: 0.21 deg, amplitude 5 deg
    ci = np.array(summary["alpha_interval_deg"])
    covered = (a_true >= ci[:, 0]) & (a_true <= ci[:, 1])
    assert covered[t >= 1.0].mean() > 0.8  # 95 % intervals; README: 91 % coverage
    assert np.all(np.abs(np.array(summary["speed_est"])[t >= 1.0] - 0.3) < 0.02)
    for name in ("estimate.nc", "fields.png", "timeseries.png", "alpha_tracking.png", "scenario.toml", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0
    assert not list(tmp_path.glob("*.part"))


def test_estimate_circle():
    res = invoke("estimate", "circle", "--json")
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    # information-limited (README: Cramer-Rao RMS bound 1.4 % on the speed by mid-run); seed 0 gives 1.72 %
    assert s["median_ebar_after_1s_percent"] < 2.0


def test_pod_json_formulations():
    res = invoke("pod", "joukowski", "--json", "--set", "field.nx=61", "--set", "field.ny=31")
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    # (u, v) snapshots of potential flow span exactly two dimensions: no further mode has energy
    assert s["formulation"] == "components" and s["n_modes"] == [1, 2]
    assert s["ebar_percent"][1] < 1e-9  # two components modes are exact
    speed = s["other_formulation"]["ebar_percent"]
    assert all(a > b for a, b in zip(speed[:4], speed[1:4]))
    assert sum(s["energy_fraction"][:2]) == pytest.approx(1.0, abs=1e-12)


@pytest.mark.parametrize(
    "args, pattern",
    [
        (["estimate", "joukowski", "--set", "filter.grid_pointz=3"], "unknown scenario key filter.grid_pointz"),
        (["estimate", "joukowski", "--set", "sensors.coordinates_m=[[0,0],[0.01,0]]"], r"sensor at \(0, 0\) m is inside the body"),
        (["estimate", "joukowski", "--set", "sensors.coordinates_m=[[-0.0935764345,0.0085827493],[-0.2,0]]"], "off the body surface"),
        (["estimate", "joukowski", "--set", "motion.speed_m_s=-0.3"], "motion.speed_m_s must be a positive speed up to 100 m/s, got -0.3"),
        (["pod", "joukowski", "--set", "library.speed_min_m_s=-0.1"], "library.speed_min_m_s must be a positive speed"),
        (["pod", "joukowski", "--set", "field.x_min_m=-0.01", "--set", "field.x_max_m=0.01",
          "--set", "field.y_min_m=-0.001", "--set", "field.y_max_m=0.001"], "no fluid points"),
        (["estimate", "nosuch"], "neither a built-in"),
        (["estimate", "joukowski", "--set", "pod.formulation=speed", "--set", "pod.n_modes=4", "--set", "filter.kind=grid"], r"151\^4 .* too large"),
        (["estimate", "joukowski", "--set", "pod.n_modes=3"], "2 modes with non-zero energy"),
        (["estimate", "joukowski", "--set", "motion.speed_m_s=0.6"], "outside the library range"),
        (["estimate", "joukowski", "--set", "motion.amplitude_deg=40"], r"sweeps alpha over \[-40, 40\] deg"),
        (["estimate", "joukowski", "--set", "sensors.angles_deg=[160,520]"], "same polar angle"),
        (["estimate", "joukowski", "--set", 'sensors.angles_deg=["a","b"]'], "list of numbers"),
        (["estimate", "joukowski", "--set", 'sensors.coordinates_m=["a"]'], r"list of \[x, y\] number pairs"),
        (["estimate", "joukowski", "--set", "run.seed=-1"], "run.seed must be a non-negative integer"),
        (["estimate", "joukowski", "--set", "motion.duration_s=inf"], "must be a finite number"),
        (["estimate", "joukowski", "--set", "library.alpha_min_deg=nan"], "must be a finite number"),
        (["pod", "joukowski", "--set", "pod.max_modes_report=0"], "at least 1"),
        (["control", "joukowski", "--set", "control.kp=100"], r"kp=100.*unstable closed loop .*largest pole magnitude"),
        (["control", "joukowski", "--set", "control.inertia_kg_m2=0"], "control.inertia_kg_m2 must be positive"),
        (["control", "joukowski", "--set", "control.inertia_kg_m2=-0.01"], "control.inertia_kg_m2 must be positive"),
        (["control", "joukowski", "--set", "control.alpha0_deg=30"], "control.alpha0_deg = 30 deg is outside the library"),
        (["control", "joukowski", "--set", "mapping.kind=svm"], "mapping.kind must be 'mlp' or 'interpolation'"),
        (["mapping", "joukowski", "--set", "mapping.compare_hidden=[10, 0]"], "mapping.compare_hidden"),
    ],
)
def test_bad_input_is_one_line_error(tmp_path, args, pattern):
    out = tmp_path / "out"
    res = runner.invoke(app, args + ["--out", str(out)] if args[0] != "config" else args)
    assert res.exit_code == 3
    text = res.output.strip()
    assert "Traceback" not in text and len(text.splitlines()) == 1
    assert re.search(pattern, text), text
    assert not out.exists() or not any(out.iterdir())


def test_control_converges_as_in_the_thesis(tmp_path):
    """Fig. 5.5: from 5 deg with 10 % noise, |alpha| <= 0.5 deg from t = 7 s to the end of a 20 s run."""
    res = invoke("control", "joukowski", "--json", "--out", str(tmp_path))
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    t = np.array(s["times_s"])
    a = np.array(s["alpha_true_deg"])
    assert t[-1] == pytest.approx(20.0) and len(t) == len(s["alpha_est_deg"]) == 401
    assert a[0] == pytest.approx(5.0)
    assert np.abs(a[t >= 7.0]).max() <= 0.5  # README: 0.15 deg
    assert s["within_tolerance"] and s["settling_time_s"] < 7.0
    torque = np.array(s["torque_n_m"])
    assert torque[0] == pytest.approx(-1.0 * np.radians(s["alpha_est_deg"][0]) - 0.02 * 0.05 * np.radians(s["alpha_est_deg"][0]))
    for name in ("control.nc", "closed_loop.png", "scenario.toml", "summary.json"):
        assert (tmp_path / name).stat().st_size > 0


def test_mapping_command_writes_a_loadable_mapping(tmp_path):
    from lateralline.bodies import make_body
    from lateralline.io import load_mapping
    from lateralline.offline import build_layout, build_library, build_pod

    args = ["--set", "mapping.compare_hidden=[2, 10]", "--set", "mapping.restarts=2", "--set", "mapping.test_points=100"]
    res = invoke("mapping", "joukowski", "--json", "--out", str(tmp_path), *args)
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    assert set(s["errors"]) == {"mlp-2", "mlp-10", "interpolation"}
    assert s["errors"]["mlp-10"]["off_library"]["alpha_deg"] < s["errors"]["mlp-2"]["off_library"]["alpha_deg"]
    assert s["errors"]["interpolation"]["off_library"]["alpha_deg"] < 1e-4
    sc = load_scenario(tmp_path / "scenario.toml")
    body = make_body(sc.body)
    snaps = build_library(sc, body, build_layout(sc, body))
    pod = build_pod(sc, snaps)
    m = load_mapping(tmp_path / "mapping.nc", pod=pod)
    a, q = m.predict(pod.coefficients_[:, :2])
    assert np.degrees(np.abs(a - snaps.alpha)).max() < 0.1 and np.abs(q - snaps.speed).max() < 1e-3
    # the saved mapping is used by `estimate`; with another body's POD it is refused
    short = ["--set", "motion.duration_s=1", "--set", f"mapping.file='{tmp_path / 'mapping.nc'}'"]
    res = invoke("estimate", "joukowski", "--json", *short)
    assert res.exit_code == 0, res.output
    assert json.loads(res.output)["alpha_est_deg"][-1] == pytest.approx(json.loads(res.output)["alpha_true_deg"][-1], abs=1.0)
    res = invoke("estimate", "joukowski", "--set", "body.chord_m=0.25", *short)
    assert res.exit_code == 3 and "different POD model" in res.output and len(res.output.strip().splitlines()) == 1
    res = invoke("control", "joukowski", "--set", "pod.formulation=speed", *short)
    assert res.exit_code == 3 and "'components' POD, the model is 'speed'" in res.output
