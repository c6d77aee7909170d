"""Panel-method bodies through the whole chain: scenario, sensors, library, POD, filter, CLI."""

import json
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline import load_scenario
from lateralline.bodies import circle, make_body, panel_body
from lateralline.cli import app
from lateralline.errors import ConfigError
from lateralline.flow.potential import basis_fields, surface_complex_velocity
from lateralline.offline import build_layout, build_library, build_pod
from lateralline.scenario import scenario_to_toml
from lateralline.sensors import SensorLayout
from lateralline.studies import run_estimation_study

runner = CliRunner()


def test_free_functions_delegate_to_any_body():
    body = panel_body("NACA0012", 100, chord=0.2)
    z = np.array([0.15 + 0.02j, -0.2 + 0.0j])
    np.testing.assert_array_equal(basis_fields(body, z), body.field_basis(z))
    w = surface_complex_velocity(body, np.array([1.0, 3.0]), 0.3, np.array([0.0, 0.1]))
    assert w.shape == (2, 2) and np.all(np.isfinite(w))


def test_arc_fraction_sensors():
    body = panel_body("NACA0012", 200, chord=0.2)
    layout = SensorLayout.from_arc_fractions(body, [0.25, 0.5, 0.75])
    np.testing.assert_allclose(layout.theta, np.radians([90.0, 180.0, 270.0]), atol=1e-4)
    assert layout.z[1] == pytest.approx(-0.1 + 0j, abs=1e-9)  # the leading edge
    # on a circle, arc-length fraction = polar angle / 360 deg
    disc = circle()
    np.testing.assert_allclose(SensorLayout.from_arc_fractions(disc, [0.1, 0.6]).theta, np.radians([36.0, 216.0]), atol=1e-9)
    with pytest.raises(ConfigError, match=r"in \[0, 1\)"):
        SensorLayout.from_arc_fractions(body, [0.2, 1.2])


def test_scenario_contour_file_relative_to_scenario(tmp_path):
    (tmp_path / "shapes").mkdir()
    th = np.linspace(0, 2 * np.pi, 81)
    (tmp_path / "shapes" / "egg.csv").write_text("x,y\n" + "".join(f"{np.cos(t):.6f},{0.6 * np.sin(t) * (1 + 0.1 * np.cos(t)):.6f}\n" for t in th))
    (tmp_path / "egg.toml").write_text(
        '[body]\nkind = "contour"\ncontour = "shapes/egg.csv"\nchord_m = 0.1\nn_panels = 64\ncirculation_m2_s = 0.002\n'
        "[field]\nnx = 41\nny = 21\n"
    )
    sc = load_scenario(tmp_path / "egg.toml")
    body = make_body(sc.body)
    assert not body.kutta and body.length == pytest.approx(0.1) and body.name == "egg"
    assert sc.field.x_max_m == pytest.approx(0.2)  # blunt body: +-2 L like the circle
    assert load_scenario(tmp_path / "egg.toml").body.contour == str((tmp_path / "shapes" / "egg.csv").resolve())
    snaps = build_library(sc, body, build_layout(sc, body))
    pod = build_pod(sc, snaps)
    # a fixed circulation is not proportional to Q: a third (u, v) mode appears
    assert pod.n_available == 3
    with pytest.raises(ConfigError, match="needs body.contour"):
        load_scenario("naca0012", ["body.contour="])


def test_naca_library_spans_two_modes():
    sc = load_scenario("naca0012", ["field.nx=41", "field.ny=21"])
    body = make_body(sc.body)
    assert body.kutta and body.name == "NACA 0012" and body.length == pytest.approx(0.192)
    snaps = build_library(sc, body, build_layout(sc, body))
    assert snaps.n_snapshots == 231 and snaps.attrs["body"] == "NACA 0012"
    pod = build_pod(sc, snaps)
    assert pod.n_available == 2  # Kutta flow: linear in (Q cos alpha, Q sin alpha)


@pytest.mark.parametrize("scenario", ["naca0012", "fish"])
def test_estimation_runs_on_contour_bodies(scenario):
    st = run_estimation_study(load_scenario(scenario, ["motion.duration_s=3", "field.nx=71", "field.ny=36"]))
    assert st.run.ebar_projection.max() < 1e-9  # two components modes are exact
    # README (10 s, default grid, seed 0): about 1.3 %
    assert st.run.median_ebar(1.0) < 5.0


def test_cp_command(tmp_path):
    res = runner.invoke(app, ["cp", "NACA0012", "--alpha", "5", "--panels", "160", "--json", "--out", str(tmp_path)])
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    assert len(s["x"]) == len(s["y"]) == len(s["cp"]) == 161
    assert min(s["x"]) == pytest.approx(0.0) and max(s["x"]) == pytest.approx(1.0)
    assert s["cl"] == pytest.approx(0.6029, rel=0.005)  # XFOIL, tests/data/xfoil/naca0012_closed_a5.txt
    assert (tmp_path / "cp.png").stat().st_size > 0 and (tmp_path / "summary.json").is_file()
    text = runner.invoke(app, ["cp", "circle", "--panels", "64"]).output.splitlines()
    assert text[0].startswith("circle: 64 panels") and len(text) == 2 + 65


@pytest.mark.parametrize(
    "args, pattern",
    [
        (["cp", "NACA00x1"], "neither a file"),
        (["cp", "naca0012", "--panels", "3"], "at least 8 panels"),
        (["cp", "NACA2012"], "no position of maximum camber"),
        (["cp", "naca0012", "--alpha", "nan"], "finite angle"),
    ],
)
def test_cp_errors_are_one_line(args, pattern):
    res = runner.invoke(app, args)
    assert res.exit_code == 3
    lines = res.output.strip().splitlines()
    assert len(lines) == 1 and re.search(pattern, lines[0]), res.output


def test_config_show_contour_round_trip(tmp_path):
    sc = load_scenario("fish", ["body.n_panels=120"])
    path = tmp_path / "f.toml"
    path.write_text(scenario_to_toml(sc))
    back = load_scenario(path)
    assert back.body.kind == "contour" and back.body.contour == "fish" and back.body.n_panels == 120
    assert back.sensors.arc_fractions == sc.sensors.arc_fractions
