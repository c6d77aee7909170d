"""Estimation and control against viscous truth: truth.file, the bad-input checks, the gap study."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline import load_scenario
from lateralline.bodies import make_body
from lateralline.cli import app
from lateralline.errors import GeometryError
from lateralline.flow import FieldGrid, generate_library, parameter_grid
from lateralline.io import save_snapshots
from lateralline.offline import build_layout
from lateralline.studies import GAP_ROWS, run_viscous_study, truth_library

VISCOUS = "truth.file='library:joukowski_viscous'"
runner = CliRunner()


def test_bad_truth_input_is_one_line_before_anything_runs(tmp_path, foil):
    # the library does not cover the motion: converged cases at 0.3 m/s span -8..8 deg
    res = runner.invoke(app, ["estimate", "joukowski", "--set", VISCOUS, "--set", "motion.amplitude_deg=10", "--out", str(tmp_path / "a")])
    assert res.exit_code != 0 and "sweeps alpha over [-10, 10] deg, outside the truth library's converged cases [-8, 8] deg" in res.output
    assert not (tmp_path / "a").exists()
    res = runner.invoke(app, ["control", "joukowski", "--set", VISCOUS, "--set", "motion.speed_m_s=0.2", "--set", "control.alpha0_deg=4"])
    assert res.exit_code != 0 and "[0, 0] deg" in res.output.replace("0.2 m/s", "")  # at 0.2 m/s only alpha = 0 converged
    # sensors off the library's wall: a longer foil than the library's
    res = runner.invoke(app, ["estimate", "joukowski", "--set", VISCOUS, "--set", "body.chord_m=0.25"])
    assert res.exit_code != 0 and "off the library's wall" in res.output and len(res.output.strip().splitlines()) == 1
    # a library without wall pressure (a potential-flow library saved in our netCDF layout)
    speed, alpha = parameter_grid(0.25, 0.35, 0.05, -10, 10, 5)
    snaps = generate_library(foil, FieldGrid(-0.192, 0.192, -0.096, 0.096, 21, 11), speed, alpha, np.radians(np.arange(0, 360, 5.0)))
    save_snapshots(snaps, tmp_path / "nop.nc")
    res = runner.invoke(app, ["estimate", "joukowski", "--set", f"truth.file='{tmp_path / 'nop.nc'}'"])
    assert res.exit_code != 0 and "has no wall pressure" in res.output and len(res.output.strip().splitlines()) == 1
    res = runner.invoke(app, ["estimate", "joukowski", "--set", "truth.file='library:nosuch'"])
    assert res.exit_code != 0 and "unknown shipped library" in res.output
    circle = load_scenario("circle", [VISCOUS])
    with pytest.raises(GeometryError, match="sensor 1 at .* mm off the library's wall"):
        truth_library(circle, layout=build_layout(circle, make_body(circle.body)))


def test_estimate_on_viscous_truth_from_the_command_line(tmp_path):
    res = runner.invoke(app, ["estimate", "joukowski", "--set", VISCOUS, "--set", "motion.duration_s=3", "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.output)
    # the potential-trained estimator on viscous wall pressure: alpha still tracked within 1.5 deg RMS, and the
    # field error is an order of magnitude above the potential world's (about 11 % against under 1 %)
    assert 0.1 < s["alpha_rmse_after_1s_deg"] < 1.5
    assert 5.0 < s["median_ebar_after_1s_percent"] < 20.0


def test_gap_study_cfd_training_beats_potential_training_on_alpha():
    sc = load_scenario("joukowski", [VISCOUS, "motion.duration_s=4", "control.duration_s=9"])
    st = run_viscous_study(sc, seeds=[0], quick=True)
    table = {r["row"]: r for r in st.table()}
    assert list(table) == list(GAP_ROWS)
    pot, gap, cfd = (table[r] for r in GAP_ROWS)
    # the potential world (as `lateralline estimate joukowski`): Ē about 1 %, alpha RMSE about 0.2 deg
    assert pot["median_ebar"][0] < 1.5 and pot["alpha_rmse_deg"][0] < 0.4
    # the model gap: Ē ten times larger on viscous truth; the CFD-trained estimator (alpha = +-4 deg held out) is
    # better on alpha and on the field
    assert gap["median_ebar"][0] > 5.0
    assert cfd["alpha_rmse_deg"][0] < gap["alpha_rmse_deg"][0]
    assert cfd["median_ebar"][0] < gap["median_ebar"][0]
    # every closed loop settles within 0.5 deg after 7 s (the set point 0 is the symmetric foil's symmetric flow)
    assert all(r["settled"] == 1 for r in table.values())
    # the leave-out table holds both interpolations
    assert {r["reference"] for r in st.leave_out} == {"none", "potential"}
