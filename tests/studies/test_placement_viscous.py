"""Placement on the viscous Joukowski library: the data's own records and symmetry, and the leave-one-out check's limit.

References: the library's list of non-converged cases (its metadata), the
default foil's geometry, the mirror symmetry of the flow at alpha = 0 (which
makes the thesis' I2 infinite at every symmetric layout, as in potential flow),
and the noise-free limit of the estimate (the projection on the modes).
"""

import re

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.bodies import joukowski_foil
from lateralline.errors import ConfigError
from lateralline.placement import sweep_symmetric
from lateralline.pod import POD
from lateralline.studies.placement_viscous import (
    leave_one_out_errors,
    load_viscous_library,
    run_viscous_placement_study,
    viscous_sensitivities,
)


@pytest.fixture(scope="module")
def library():
    return load_viscous_library()


def test_only_converged_cases_and_every_dropped_one_is_in_the_record(library):
    lib, meta, dropped = library
    record = {(float(q), float(a)) for q, a in (re.match(r"Q([\d.]+)_a([-+\d.]+)", k).groups() for k in meta["not_converged"])}
    mine = {(float(q), float(a)) for q, a in (re.match(r"Q([\d.]+) a([-+\d.]+)", k).groups() for k in dropped)}
    assert mine == record and lib.n_snapshots + len(dropped) == 55
    assert not {(round(q, 3), round(np.degrees(a), 3)) for q, a in zip(lib.speed, lib.alpha)} & record


def test_wall_points_are_the_default_foils_circle_plane_angles(library):
    from lateralline.io.arrays import read_npz
    from lateralline.studies.placement_viscous import VISCOUS_LIBRARY_FILE

    d = read_npz(VISCOUS_LIBRARY_FILE)
    z = joukowski_foil().surface_point(d["surface_theta"].astype(float))
    np.testing.assert_allclose(np.abs(z - (d["surface_x"] + 1j * d["surface_y"])), 0.0, atol=1e-6)  # metres
    np.testing.assert_allclose(np.degrees(library[0].probe_theta), np.arange(360.0), atol=1e-4)


def test_the_second_mode_is_the_antisymmetric_one_and_symmetric_layouts_observe_both(library):
    lib = library[0]
    pod = POD("joint").fit(lib)
    lam = pod.coefficients_[:, :2]
    alpha = np.degrees(lib.alpha)
    at = {(round(q, 3), round(a, 3)): c for q, a, c in zip(lib.speed, alpha, lam)}
    nominal = at[(0.3, 0.0)]
    # the computed alpha = 0 flow is mirror symmetric to the mesh's accuracy; alpha < 0 cases are mirror images of alpha > 0
    assert abs(nominal[1]) < 1e-3 * abs(nominal[0])
    for q in (0.3, 0.35, 0.4):
        np.testing.assert_allclose(at[(q, -8.0)] * [1, -1], at[(q, 8.0)], rtol=0.02)
    gamma = np.arange(120.0, 181.0, 2.0)
    sens = viscous_sensitivities(pod, np.unique(np.mod(np.concatenate([gamma, 360 - gamma]), 360)), nominal, lam, 0.01, 4.5)
    sweep = sweep_symmetric(sens["nominal"], gamma, 3.0)
    assert np.isfinite(sweep.maps["log_trace_inv"][sweep.feasible]).all()  # three differences observe two coefficients


def test_noise_free_model_readings_recover_the_projection(library):
    lib = library[0]
    ebar, floor = leave_one_out_errors(lib, [[160, 170, 190, 200]], 2, 1e-6, [0], samples=2, readings="model")
    assert ebar[0, 0] == pytest.approx(floor, rel=1e-4)
    noisy, _ = leave_one_out_errors(lib, [[160, 170, 190, 200]], 2, 4.5, [0], samples=4, readings="model")
    assert noisy[0, 0] > 1.2 * floor


@pytest.mark.parametrize("bad", [{"n_modes": 4}, {"mc_seeds": 0}])
def test_bad_settings_fail_before_anything_runs(bad):
    with pytest.raises(ConfigError):
        run_viscous_placement_study(load_scenario("joukowski"), **bad)
    with pytest.raises(ConfigError, match="Joukowski foil"):
        run_viscous_placement_study(load_scenario("circle"))
    with pytest.raises(ConfigError, match="nominal"):
        run_viscous_placement_study(load_scenario("joukowski", ["placement.nominal_alpha_deg=2"]))
