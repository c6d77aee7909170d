"""Moving-mesh URANS of a pitching body (lateralline.cfd.motion, lateralline.cfd.urans).

The OpenFOAM test runs a tiny case (the ``quick`` gmsh mesh, a few dozen time
steps, seconds) and checks the kinematics against closed forms: the mesh turned
by the prescribed angle about the pivot, the wall moving with the rigid-body
velocity, the far-field velocity in body axes at the prescribed angle of
attack. It skips without OpenFOAM, gmsh or foamlib.
"""

from __future__ import annotations

import numpy as np
import pytest

from lateralline.cfd.motion import URANS, PitchMotion, harmonic_fit, motion_from_table
from lateralline.cfd.run import missing_requirements
from lateralline.errors import ConfigError

MISSING = missing_requirements()
needs_cfd = pytest.mark.skipif(bool(MISSING), reason="needs " + "; ".join(MISSING))


def test_thesis_reduced_frequency_is_0_40():
    m = PitchMotion(5.0, 0.2)
    assert m.reduced_frequency(0.3, 0.192) == pytest.approx(np.pi * 0.2 * 0.192 / 0.3)
    assert m.reduced_frequency(0.3, 0.192) == pytest.approx(0.402, abs=1e-3)
    assert m.alpha_deg([1.25])[0] == pytest.approx(5.0)  # a quarter period
    assert m.rate_deg_s([0.0])[0] == pytest.approx(5.0 * 2 * np.pi * 0.2)


def test_harmonic_fit_recovers_amplitude_and_phase():
    t = np.linspace(0.0, 15.0, 3001)
    y = 0.3 + 0.68 * np.sin(2 * np.pi * 0.2 * t + np.radians(14.0)) + 0.05 * np.sin(4 * np.pi * 0.2 * t)
    f = harmonic_fit(t, y, 0.2)
    assert f["amplitude"] == pytest.approx(0.68, rel=1e-9)
    assert f["phase_deg"] == pytest.approx(14.0, abs=1e-7)
    assert f["mean"] == pytest.approx(0.3, abs=1e-9)
    assert f["second_amplitude"] == pytest.approx(0.05, rel=1e-7)
    assert f["periods"] == 3


@pytest.mark.parametrize("kw, word", [(dict(amplitude_deg=90.0, frequency_hz=0.2), "amplitude_deg"),
                                      (dict(amplitude_deg=5.0, frequency_hz=0.0), "frequency_hz"),
                                      (dict(amplitude_deg=5.0, frequency_hz=0.2, pivot=(0.0, np.nan)), "pivot")])
def test_bad_motion_is_one_line(kw, word):
    with pytest.raises(ConfigError) as e:
        PitchMotion(**kw)
    assert word in str(e.value) and "\n" not in str(e.value)


def test_motion_from_a_table_and_bad_solver():
    m = motion_from_table({"amplitude_deg": 8.0, "frequency_hz": 0.15, "pivot_x_m": 0.01})
    assert (m.amplitude_deg, m.frequency_hz, m.offset_deg, m.pivot) == (8.0, 0.15, 0.0, (0.01, 0.0))
    with pytest.raises(ConfigError, match="frequency_hz"):
        motion_from_table({"amplitude_deg": 8.0})
    with pytest.raises(ConfigError, match="multiple of"):
        URANS(steps_per_period=150, samples_per_period=100)
    with pytest.raises(ConfigError, match="kOmegaSST"):
        URANS(turbulence="kEpsilon")


@needs_cfd
def test_tiny_pitching_case_moves_as_a_rigid_body(tmp_path):
    from foamlib import FoamFieldFile

    from lateralline.cfd.case import Flow
    from lateralline.cfd.geometry import joukowski_outline
    from lateralline.cfd.mesh import gmsh_mesh, resolution
    from lateralline.cfd.urans import read_urans, run_urans
    from lateralline.io.openfoam import read_polymesh, time_directories

    xy, _, _ = joukowski_outline(0.192, 0.038, n=200)
    mesh = tmp_path / "mesh"
    gmsh_mesh(mesh, xy, 0.192, True, resolution("quick", "rans"))
    pivot = (0.5 * (xy[:, 0].min() + xy[:, 0].max()), 0.0)
    motion = PitchMotion(10.0, 1.0, 0.0, pivot)  # T = 1 s
    solver = URANS(steps_per_period=192, samples_per_period=16, periods=0.125)  # 24 steps to T/8
    flow = Flow(0.3, 0.0)
    state = run_urans(tmp_path / "case", flow, motion, solver, mesh, steady_iterations=60)
    assert state["finished"] and state["end_time"] == pytest.approx(0.125) and state["wall_time"] >= 0
    case = tmp_path / "case"
    t, tdir = time_directories(case)[-1]
    assert t == pytest.approx(0.125)
    theta = -np.radians(motion.alpha_deg(t) - motion.offset_deg)  # the mesh's rotation, counter-clockwise
    p0 = read_polymesh(case)["points"][:, :2] - pivot
    pt = np.asarray(_points(tdir / "polyMesh" / "points"), dtype=float)[:, :2]
    c, s = np.cos(theta), np.sin(theta)
    rot = np.column_stack([c * p0[:, 0] - s * p0[:, 1], s * p0[:, 0] + c * p0[:, 1]]) + pivot
    assert np.max(np.abs(pt - rot)) < 1e-9 * 25.0  # the whole O-grid turned by -(alpha - offset) about the pivot
    # the wall moves with the rigid-body velocity Omega z x (r - pivot) at the body's new position
    m0 = read_polymesh(case)
    info = m0["patches"]["body"]
    faces = np.arange(int(info["startFace"]), int(info["startFace"]) + int(info["nFaces"]))
    r0 = m0["face_centres"][faces, :2] - pivot
    r = np.column_stack([c * r0[:, 0] - s * r0[:, 1], s * r0[:, 0] + c * r0[:, 1]])
    omega = -np.radians(motion.rate_deg_s(t))
    expect = omega * np.column_stack([-r[:, 1], r[:, 0]])
    uw = np.asarray(FoamFieldFile(tdir / "U")["boundaryField"]["body"]["value"], dtype=float)[:, :2]
    scale = np.max(np.hypot(*expect.T))
    assert scale > 0.05  # a real motion: ~0.1 m/s at the ends of the foil
    assert np.max(np.hypot(*(uw - expect).T)) < 0.03 * scale
    # the body-frame velocity far upstream: the free stream seen at alpha(t)
    r = read_urans(case, motion, np.array([[-1.0, 0.0]]), field_rate_hz=8.0)
    a = np.radians(motion.alpha_deg(r["field_t"]))
    assert r["field_t"][-1] == pytest.approx(0.125)
    assert r["field_v"][-1, 0] == pytest.approx(0.3 * np.sin(a[-1]), abs=0.004)
    assert r["field_u"][-1, 0] == pytest.approx(0.3 * np.cos(a[-1]), abs=0.004)
    assert r["wall_p"].shape == (len(r["wall_t"]), len(r["wall_x"]))
    assert len(r["force_t"]) == 24
    again = run_urans(case, flow, motion, solver, mesh)  # finished: nothing is run again
    assert again["wall_time"] == state["wall_time"]
    # continued from T/16 with half the time step: the same lift at T/8 to within the time-step error
    half = URANS(steps_per_period=384, samples_per_period=16, periods=0.125)
    b = run_urans(tmp_path / "half", flow, motion, half, mesh, branch_from=(case, 0.0625))
    assert b["finished"] and b["branched_from"][1] == 0.0625
    from lateralline.cfd.analysis import read_force_coeffs

    c1, c2 = read_force_coeffs(case), read_force_coeffs(tmp_path / "half")
    assert c2["time"][0] == pytest.approx(0.0625 + 1 / 384) and len(c2["time"]) == 24
    assert c2["Cl"][-1] == pytest.approx(c1["Cl"][-1], rel=0.05, abs=0.01)
    assert abs(c2["Cl"][-1]) > 0.1  # a lift to compare: alpha(T/8) = 7.1 deg


def _points(path):
    from foamlib import FoamFile

    return FoamFile(path)[None]


@needs_cfd
def test_cli_runs_the_scenarios_motion_and_writes_a_readable_file(tmp_path):
    import os
    import subprocess
    import sys
    from pathlib import Path

    from lateralline.io.urans import read_urans_run

    exe = str(Path(sys.executable).with_name("lateralline"))
    out = tmp_path / "run"
    args = [exe, "cfd", "joukowski", "--motion", "--quick", "--periods", "0.02", "--steps-per-period", "1000",
            "--out", str(out), "--set", "motion.amplitude_deg=8"]
    r = subprocess.run(args, capture_output=True, text=True, timeout=600, env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stderr[-2000:]
    assert "URANS of joukowski pitching +-8 deg at 0.2 Hz (k = 0.402)" in r.stderr
    run = read_urans_run(out / "urans.npz")
    assert run.meta["motion"]["amplitude_deg"] == 8.0 and run.meta["time_step_s"] == pytest.approx(5e-3)
    assert run.force_t[0] == pytest.approx(0.05) and len(run.force_t) == 11  # the second half of a trial run is kept
    assert run.wall_p.shape[1] == len(run.wall_x) > 20
    assert run.u.shape[1:] == (len(run.y), len(run.x)) and run.field_t[-1] == pytest.approx(0.1)
    # the stagnation point near the nose: the largest wall pressure is close to 0.5 rho Q^2
    assert np.max(run.wall_p[-1]) == pytest.approx(0.5 * 1000.0 * 0.3**2, rel=0.1)
    bad = subprocess.run([*args[:-2], "--turbulence", "kEpsilon"], capture_output=True, text=True, timeout=600)
    assert bad.returncode == 3 and "kEpsilon" in bad.stderr and len([ln for ln in bad.stderr.splitlines() if ln.startswith("error")]) == 1
