"""Study C (the OpenFOAM cylinder wake from surface pressure taps) against independent references.

References: the Strouhal number the CFD run recorded from its lift force over
a longer window (docs/data/cfd_cylinder_re100.json) and Williamson's
measured 0.165 (within the 3 % the file records); the cylinder's geometry for
the grid mask; and the filter's held-out error over seeds, which the
observability criterion does not see (it scores noise-free Gramians).
"""

import json
from pathlib import Path

import numpy as np
import pytest

from lateralline.errors import ConfigError
from lateralline.estimation import LinearDynamics
from lateralline.pod import POD
from lateralline.studies.wake_taps import (
    dynamics_strouhal,
    even_layout,
    load_openfoam_wake,
    run_wake_taps_study,
    wall_pressure_strouhal,
)

RECORD = json.loads((Path(__file__).resolve().parents[2] / "docs" / "data" / "cfd_cylinder_re100.json").read_text())


@pytest.fixture(scope="module")
def wake():
    return load_openfoam_wake()


def test_the_mask_is_the_cylinder_and_the_units_are_the_files(wake):
    snaps, meta = wake
    gx, gy = np.meshgrid(snaps.x, snaps.y)
    r = np.hypot(gx, gy)
    assert not snaps.mask[r < 0.5 - 1e-6].any() and snaps.mask[r > 0.5 + 1e-6].all()
    assert (meta["D"], meta["U"], meta["rho"], meta["Re"]) == (1.0, 1.0, 1.0, 100.0)
    np.testing.assert_allclose(np.abs(snaps.probe_z), 0.5, atol=1e-6)  # wall points on the cylinder
    np.testing.assert_allclose(np.abs(np.exp(1j * np.angle(snaps.probe_z)) - np.exp(1j * snaps.probe_theta)), 0.0, atol=1e-6)


def test_shedding_frequency_from_the_wall_pressure_and_the_fitted_dynamics(wake):
    snaps, meta = wake
    st_wall = wall_pressure_strouhal(snaps.times, snaps.probe_theta, snaps.probe_p)
    assert abs(st_wall - RECORD["strouhal"]) < 0.003  # the CFD's own value, from the lift over 9 periods
    assert abs(st_wall / RECORD["reference"]["strouhal"] - 1) < RECORD["reference"]["strouhal_tolerance"]  # Williamson 0.165
    pod = POD("joint", subtract_mean=True, method="snapshots").fit(snaps)
    dyn = LinearDynamics.fit(pod.coefficients_[:120, :4], float(np.median(np.diff(snaps.times))))  # the first 60 %
    assert abs(dynamics_strouhal(dyn) - RECORD["strouhal"]) < 0.002


def test_even_layout_is_symmetric_about_the_wake_axis():
    theta = np.arange(128) * 360.0 / 128
    for n in (2, 3, 4, 5):
        a = theta[even_layout(n, theta)]
        np.testing.assert_allclose(np.sort(np.mod(-a, 360.0)), np.sort(a), atol=360.0 / 128)
    np.testing.assert_allclose(theta[even_layout(2, theta)], [90.0, 270.0])


def test_observability_layout_tracks_better_than_even_on_held_out_data():
    study = run_wake_taps_study(n_taps=(2,), noise=(0.01,), seeds=(0, 1, 2, 3, 4))
    err = {k: np.array([r.coefficient_error for r in study.runs if r.kind == k]) for k in ("observability", "even")}
    assert study.settings["t_test"][0] > study.settings["t_train"][1]  # tested after the training period
    assert (err["observability"] < err["even"]).sum() >= 4
    assert err["observability"].mean() < 0.7 * err["even"].mean()


@pytest.mark.parametrize("bad", [{"train_fraction": 0.99}, {"n_taps": (1,)}, {"criterion": "best"}, {"n_modes": 0}])
def test_bad_settings_are_one_clear_error(bad):
    with pytest.raises(ConfigError):
        run_wake_taps_study(**{"n_taps": (2,), "noise": (0.01,), "seeds": (0,), **bad})
