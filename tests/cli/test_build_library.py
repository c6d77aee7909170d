"""`lateralline build` from a viscous library (issue 25, class 8): the CFD-trained estimator in the model file, run by `track`.

The recording is read from the CFD cases at Q = 0.35 m/s, which the library given to `build` leaves out (a truth
is never an interpolation of the training data); the reference is the true angle of the rotation.
"""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline.bodies import make_body
from lateralline.cli import app
from lateralline.flow import ViscousTruth, subset, wall_projection
from lateralline.io import load_model, save_snapshots
from lateralline.io.viscous import library_path, read_truth_library
from lateralline.offline import build_layout, load_scenario
from lateralline.sensors import QuadraticTaps

runner = CliRunner()
Q0 = 0.35  # the held-out speed [m/s]
CHEAP = ["--set", "field.nx=41", "--set", "field.ny=21", "--set", "mapping.restarts=2"]


@pytest.fixture(scope="module")
def held_out(tmp_path_factory):
    """A library.nc without the Q0 cases (our netCDF layout, as `lateralline cfd` writes) and a recording at Q0."""
    d = tmp_path_factory.mktemp("lib")
    lib = read_truth_library(library_path("library:joukowski_viscous"))
    save_snapshots(subset(lib, np.flatnonzero(np.abs(lib.speed - Q0) > 1e-6)), d / "library.nc")
    sc = load_scenario("joukowski", [f"motion.speed_m_s={Q0}"])
    layout = build_layout(sc, make_body(sc.body))
    theta, _ = wall_projection(lib.probe_z, lib.probe_theta, layout.z)
    truth = ViscousTruth(subset(lib, np.flatnonzero(np.abs(lib.speed - Q0) < 1e-6)), theta)
    t = np.arange(201) / 20.0
    alpha = np.radians(5.0 * np.sin(2 * np.pi * 0.2 * t))  # the chapter-4 rotation
    sigma = 0.1 * 0.5 * 1000.0 * Q0**2
    p = np.array([truth.sensor_pressure(Q0, a) for a in alpha]) + np.random.default_rng(0).normal(0.0, sigma, (t.size, 4))
    lines = ["t,p1,p2,p3,p4"] + [",".join(repr(float(x)) for x in (ti, *pi)) for ti, pi in zip(t, p)]
    (d / "rec.csv").write_text("\n".join(lines) + "\n")
    return d, np.degrees(alpha)


def _track(model, rec, alpha_deg):
    r = runner.invoke(app, ["track", str(model), "--input", str(rec)])
    assert r.exit_code == 0, r.output
    rows = [json.loads(line) for line in r.stdout.splitlines()]
    est = np.array([x["alpha_deg"] for x in rows])
    lo, hi = np.array([x["alpha_interval_deg"] for x in rows]).T
    sel = slice(20, None)  # after the first second
    return np.sqrt(np.mean((est - alpha_deg)[sel] ** 2)), np.mean(((alpha_deg >= lo) & (alpha_deg <= hi))[sel])


def test_build_from_a_sweep_library_beats_the_potential_model_on_held_out_cfd(held_out):
    d, alpha = held_out
    speed = ["--set", f"motion.speed_m_s={Q0}"]
    r = runner.invoke(app, ["build", "joukowski", *speed, "--set", f"library.file={d / 'library.nc'}", "--out", str(d / "cfd.nc")])
    assert r.exit_code == 0, r.output
    assert "joint POD" in r.stdout
    model = load_model(d / "cfd.nc")
    assert isinstance(model.measurement, QuadraticTaps) and model.scenario.pod.formulation == "joint"
    r = runner.invoke(app, ["build", "joukowski", *speed, *CHEAP, "--out", str(d / "potential.nc")])
    assert r.exit_code == 0, r.output
    rmse_cfd, cover_cfd = _track(d / "cfd.nc", d / "rec.csv", alpha)
    rmse_pot, cover_pot = _track(d / "potential.nc", d / "rec.csv", alpha)
    # measured: CFD-trained 0.29 deg and 87 % coverage; potential-trained 0.55 deg and 52 %
    assert rmse_cfd < 0.4 and rmse_cfd < 0.7 * rmse_pot
    assert cover_cfd > 0.75 > cover_pot


def test_build_from_a_shipped_library_by_name_then_track(tmp_path, held_out):
    d, _ = held_out
    r = runner.invoke(app, ["build", "joukowski", "--set", "library.file=library:joukowski_viscous", "--out", str(tmp_path / "m.nc")])
    assert r.exit_code == 0, r.output
    r = runner.invoke(app, ["track", str(tmp_path / "m.nc"), "--input", str(d / "rec.csv")])
    assert r.exit_code == 0, r.output
    assert len(r.stdout.splitlines()) == 201


def test_model_file_keeps_the_fitted_tap_forms_and_refuses_a_changed_one(tmp_path):
    import h5py

    r = runner.invoke(app, ["build", "joukowski", "--set", "library.file=library:joukowski_viscous", "--out", str(tmp_path / "m.nc")])
    assert r.exit_code == 0, r.output
    model = load_model(tmp_path / "m.nc")
    assert model.measurement.forms.shape == (4, 3, 3)  # one (1 + O) x (1 + O) form per tap, 2 modes
    with h5py.File(tmp_path / "m.nc", "r+") as f:
        f["tap_forms"][0, 0, 0] += 1.0
    r = runner.invoke(app, ["track", str(tmp_path / "m.nc"), "--input", "-"], input="0,1,2,3,4\n")
    assert r.exit_code != 0 and "tap_forms" in r.output and "checksum" in r.output
    assert len(r.stderr.strip().splitlines()) == 1


def test_build_refuses_a_kalman_filter_on_quadratic_taps_in_one_line(tmp_path):
    r = runner.invoke(app, ["build", "joukowski", "--set", "library.file=library:joukowski_viscous", "--set", "filter.kind=kalman",
                            "--out", str(tmp_path / "m.nc")])
    assert r.exit_code != 0 and not (tmp_path / "m.nc").exists()
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "quadratic" in lines[0] and "filter.kind" in lines[0]


def test_build_from_scattered_cfd_points_as_an_openfoam_import_gives(tmp_path, held_out):
    """Cell-centre data (what `lateralline import CASE --patch` writes) are interpolated onto the scenario's field grid."""
    d, alpha = held_out
    lib = read_truth_library(library_path("library:joukowski_viscous"))
    lib = subset(lib, np.flatnonzero(np.abs(lib.speed - Q0) > 1e-6))
    # every other grid point as a point cloud: the targets of the field grid below are not data points
    pts = lib.points()[::2]
    from lateralline.flow import SnapshotSet

    cloud = SnapshotSet(speed=lib.speed, alpha=lib.alpha, field_points=pts, u=lib.u[:, ::2], v=lib.v[:, ::2], p=lib.p[:, ::2],
                        probe_theta=lib.probe_theta, probe_p=lib.probe_p, probe_z=lib.probe_z, attrs={"no_slip": True})
    save_snapshots(cloud, tmp_path / "cells.nc")
    grid = ["--set", "field.nx=31", "--set", "field.ny=15", "--set", "field.x_min_m=-0.12", "--set", "field.x_max_m=0.12",
            "--set", "field.y_min_m=-0.05", "--set", "field.y_max_m=0.05"]
    r = runner.invoke(app, ["build", "joukowski", "--set", f"motion.speed_m_s={Q0}", *grid, "--set",
                            f"library.file={tmp_path / 'cells.nc'}", "--out", str(tmp_path / "m.nc")])
    assert r.exit_code == 0, r.output
    rmse, cover = _track(tmp_path / "m.nc", d / "rec.csv", alpha)
    assert rmse < 0.4 and cover > 0.75  # as from the gridded library (0.29 deg, 87 %)
