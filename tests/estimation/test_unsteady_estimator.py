"""filter.model = "unsteady" in the filters: exact quasi-steady limit, refusals, and the gap closed on a held-out truth.

The held-out truth is the unsteady panel method on a motion (+-5 deg at 0.3 Hz, k = 0.6; training +-3 deg at 0.6 Hz and +-7 deg at 0.25 Hz) whose frequency and
amplitude are in neither training motion; the reference for the quasi-steady limit is the quasi-steady filter.
"""

from dataclasses import replace

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.errors import ConfigError
from lateralline.estimation import Estimator
from lateralline.flow import TrueFlow
from lateralline.offline import build_model
from lateralline.sensors.unsteady import UnsteadyTapModel, build_tap_model
from lateralline.studies.truth import make_truth
from lateralline.studies.unsteady_estimator import estimator_pair, run_case


@pytest.fixture(scope="module")
def model():
    sc = load_scenario("joukowski", ["field.nx=41", "field.ny=21", "mapping.restarts=1", "motion.duration_s=4",
                                     "truth.panels=100", "truth.steps_per_sample=2", "filter.grid_points=101"])
    return build_model(sc)


def _unsteady(model, taps):
    sc = model.scenario
    return replace(model, scenario=replace(sc, filter=replace(sc.filter, model="unsteady")), unsteady=taps)


def test_without_rotation_the_estimates_are_the_quasi_steady_ones(model):
    rng = np.random.default_rng(3)
    taps = UnsteadyTapModel(rng.normal(size=3), rng.normal(size=(4, 2)), 0.192, 0.048, 0.3, 1000.0)
    qs, un = Estimator(model), Estimator(_unsteady(model, taps))
    truth = TrueFlow(model.body, model.snapshots.points()[:3], model.layout.theta)
    for k in range(10):
        p = model.noise.sample(truth.sensor_pressure(0.3, np.radians(2.0), 1000.0), rng)
        a, b = qs.update(0.05 * k, p), un.update(0.05 * k, p, control=0.0)
        assert a.alpha == b.alpha and a.speed == b.speed
        np.testing.assert_array_equal(a.coefficients, b.coefficients)


def test_refusals_are_one_line(model):
    with pytest.raises(ConfigError, match="tap model") as err:
        _unsteady(model, None).make_filter()
    assert "\n" not in str(err.value)
    sc = model.scenario
    for bad in ([], [[0.0, 0.1]], [[3.0, -0.2]]):
        bad_sc = replace(sc, filter=replace(sc.filter, unsteady_training=bad))
        with pytest.raises(ConfigError, match="unsteady_training") as err:
            build_tap_model(bad_sc, model.body, model.layout.z)
        assert "\n" not in str(err.value)


def test_the_unsteady_estimator_closes_the_gap_on_a_held_out_motion(model):
    sc = model.scenario
    base = replace(model, scenario=replace(sc, filter=replace(sc.filter, unsteady_training=[[3.0, 0.6], [7.0, 0.25]])))
    models = estimator_pair(base)
    motion = replace(sc.motion, amplitude_deg=5.0, frequency_hz=0.3, duration_s=1.0 + 1.0 / 0.3)
    cases = {k: replace(m, scenario=replace(m.scenario, motion=motion, truth=replace(m.scenario.truth, kind="unsteady_panel")))
             for k, m in models.items()}
    truth = make_truth(cases["unsteady"])
    qs, un = (run_case(cases[k], truth, seeds=[0]) for k in ("quasi-steady", "unsteady"))
    # measured: quasi-steady 1.76 deg RMS, amplitude 0.654, lag +24.1 deg; unsteady 0.32 deg, 0.992, +0.4 deg
    assert qs["phase_lag_deg"][0] > 15.0 and qs["alpha_rmse_deg"][0] > 1.2
    assert abs(un["phase_lag_deg"][0]) < 3.0
    assert un["alpha_rmse_deg"][0] < 0.25 * qs["alpha_rmse_deg"][0]
    assert 0.95 < un["amplitude_ratio"][0] < 1.05
