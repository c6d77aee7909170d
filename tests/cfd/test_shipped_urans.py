"""The shipped viscous unsteady runs and steady hold-outs (no OpenFOAM needed: the files are read as shipped).

Checks against what the files must satisfy independently of the code that wrote them: the lift from integrating
the shipped wall pressure equals the solver's lift (the viscous share of lift is small on a streamlined foil); the
hold-outs lie between the library's neighbours and are in no library; the runs hold >= 100 wall samples per period
over >= 3 periods in a limit cycle, with their metadata.
"""

from __future__ import annotations

import numpy as np
import pytest

from lateralline.io.arrays import read_npz
from lateralline.io.urans import read_steady_holdouts, read_urans_run, urans_runs
from lateralline.io.viscous import library_path

RHO, CHORD = 1000.0, 0.192


def _pressure_force(nodes, p):
    """Pressure force per span [N/m] on a counter-clockwise wall polygon, face i between nodes i and i + 1; p (..., m)."""
    d = np.roll(nodes, -1, axis=0) - nodes
    n = np.column_stack([d[:, 1], -d[:, 0]])  # outward normal times face length
    return -(np.asarray(p)[..., None] * n).sum(axis=-2)


def test_steady_holdouts_are_new_and_consistent():
    h = read_steady_holdouts()
    lib = read_npz(library_path("library:joukowski_viscous"))
    pairs = {(round(float(q), 6), round(float(a), 6)) for q, a in zip(lib["speed"], lib["alpha_deg"])}
    got = sorted(zip(h["speed"].tolist(), h["alpha_deg"].tolist()))
    assert got == [(0.275, 0.0), (0.3, 2.0), (0.3, 5.0), (0.3, 6.0), (0.325, 0.0)]
    assert not pairs & set(got)  # in no shipped library
    assert h["converged"].all()
    cl = {(round(float(q), 6), round(float(a), 6)): float(c) for q, a, c in zip(lib["speed"], lib["alpha_deg"], lib["cl"])}
    for _q, a, c in zip(h["speed"], h["alpha_deg"], h["cl"]):
        if a > 0:
            lo, hi = 4.0 * np.floor(a / 4), 4.0 * np.floor(a / 4) + 4
            assert cl[(0.3, lo)] < c < cl[(0.3, hi)]
        else:
            assert abs(c) < 0.01  # a symmetric foil at zero incidence
    a = np.radians(h["alpha_deg"])
    F = _pressure_force(h["wall_nodes"], h["wall_p"])
    lift = (-F[:, 0] * np.sin(a) + F[:, 1] * np.cos(a)) / (0.5 * RHO * h["speed"] ** 2 * CHORD)
    np.testing.assert_allclose(lift, h["cl"], rtol=0.01, atol=0.002)
    sensors = np.isin(np.round(np.degrees(h["surface_theta"]), 3), [160.0, 170.0, 190.0, 200.0])
    assert sensors.sum() == 4 and np.isfinite(h["surface_p"][:, sensors]).all()


def test_the_thesis_run_is_shipped():
    assert "thesis_sst" in urans_runs()


@pytest.mark.parametrize("name", urans_runs())
def test_shipped_urans_run(name):
    r = read_urans_run(name)
    m = r.meta
    for key in ("cells", "time_step_s", "turbulence", "wall_time_s", "openfoam_version", "residuals_initial_kept_window"):
        assert m.get(key) not in (None, ""), key
    f, period = m["motion"]["frequency_hz"], 1.0 / m["motion"]["frequency_hz"]
    span = r.wall_t[-1] - r.wall_t[0]
    branched = m["kept_to_s"] - m["kept_from_s"] < 3 * period - 1e-6
    assert span >= (1.0 if branched else 3.0) * period - 1e-6
    assert (len(r.wall_t) - 1) / span * period >= 100 - 1e-6
    assert np.all(np.isfinite(r.wall_p)) and r.wall_p.shape == (len(r.wall_t), len(r.wall_x))
    # lift from the shipped wall pressure, turned from the body frame into the wind axes, against the solver's lift
    theta = -np.radians(r.alpha_deg(r.wall_t) - m["motion"].get("offset_deg", 0.0))
    F = _pressure_force(r.wall_nodes, r.wall_p)
    fy = np.sin(theta) * F[:, 0] + np.cos(theta) * F[:, 1]
    cl_p = fy / (0.5 * RHO * m["speed_m_s"] ** 2 * CHORD)
    cl = np.interp(r.wall_t, r.force_t, r.cl)
    sel = r.wall_t >= r.force_t[0] + (0.05 if branched else 0.0)  # a branched run's first steps are a restart transient
    assert np.max(np.abs(cl_p - cl)[sel]) < 0.01 * np.max(np.abs(cl)) + 0.002
    if not branched:  # a limit cycle: the last two periods' lift amplitudes agree
        pp = m["cl_fit_per_period"]
        assert abs(pp[-1]["amplitude"] / pp[-2]["amplitude"] - 1) < 0.02
    if r.u.size:
        assert r.u.shape == (len(r.field_t), len(r.y), len(r.x))
        assert np.isnan(r.u[0]).any() and np.isfinite(r.u[0]).mean() > 0.8  # the body is masked
        assert np.allclose(np.diff(r.field_t), 1.0 / m["field_rate_hz"], atol=1e-9)
    assert f > 0
