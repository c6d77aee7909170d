"""Model adequacy and faults with memory in the live estimator (issue 25, class 7; docs/reliability.md has the full runs).

References: the true angle of the rotation, the viscous truth of the shipped CFD library (not what the potential
model was trained on), and linear algebra for the parity residual.
"""

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.estimation.adequacy import parity_residual
from lateralline.flow import TrueFlow
from lateralline.offline import build_model
from lateralline.studies.reliability import clean_readings, gyro_rates, inject_fault, run_fault_trial, viscous_readings

CHEAP = ["field.nx=41", "field.ny=21", "mapping.restarts=2"]
SIX = ["sensors.angles_deg=[150.0, 160.0, 170.0, 190.0, 200.0, 210.0]"]


@pytest.fixture(scope="module")
def model():
    return build_model(load_scenario("joukowski", CHEAP))


@pytest.fixture(scope="module")
def model6():
    return build_model(load_scenario("joukowski", CHEAP + SIX))


def test_parity_residual_is_zero_for_the_model_and_linear_in_an_offset(model6):
    m = model6
    exact = TrueFlow(m.body, np.zeros(1, complex), m.layout.theta, m.circulation)
    # readings the model produces itself: p_i - p_j = predicted differences; a common gauge offset is invisible
    k = np.argmin(np.abs(m.library_alpha - m.library_alpha[len(m.library_alpha) // 2]) + np.abs(m.library_speed - m.library_speed[len(m.library_speed) // 2]))
    p = exact.sensor_pressure(m.library_speed[k], m.library_alpha[k], m.scenario.fluid.density_kg_m3) + 7.0
    e, g, dof = parity_residual(m.measurement, p, m.library_coefficients[k])
    assert dof == 5 - 2 and g.shape == (6, 5)
    assert np.linalg.norm(e) < 0.05  # the 2-mode POD reproduces the library flow to well below the noise (sigma 4.5 Pa)
    b = np.zeros(6)
    b[2] = 10.0
    e2, _, _ = parity_residual(m.measurement, p + b, m.library_coefficients[k])
    np.testing.assert_allclose(e2 - e, 10.0 * g[2], atol=1e-9)  # linear in the offset, along the sensor's signature
    # the signature is orthogonal to what the coefficients can absorb (the whitened Jacobian)
    w = m.measurement.whitener(np.ones(m.measurement.n_outputs, bool))
    jac = w @ m.measurement.jacobian(m.library_coefficients[k])
    np.testing.assert_allclose(jac.T @ g.T, 0.0, atol=1e-9)


def test_no_mismatch_on_potential_truth_and_intervals_keep_coverage(model):
    times, alpha, clean = clean_readings(model, np.random.default_rng(3), 30.0)
    trial = run_fault_trial(model, times, alpha, clean, rates=gyro_rates(times, alpha), start_s=5.0)
    assert not trial.flagged.any()  # 601 clean samples, not one flag (docs: 0 in 2 001)
    assert 0.90 <= trial.coverage <= 1.0


def test_viscous_truth_is_flagged_model_mismatch_with_the_gyro_and_the_interval_widened(model):
    times, alpha, _ = clean_readings(model, np.random.default_rng(4), 20.0)
    visc = viscous_readings(model, times, alpha, np.random.default_rng(5))
    plain = run_fault_trial(model, times, alpha, visc, start_s=5.0)
    trial = run_fault_trial(model, times, alpha, visc, rates=gyro_rates(times, alpha), start_s=5.0)
    after = times >= 5.0
    share = np.mean([h == "model-mismatch" for h, a in zip(trial.health, after) if a])
    assert share >= 0.9
    # the potential model's alpha is a scale error (about 0.8 alpha): its own interval misses the truth
    assert plain.coverage < 0.7 and trial.coverage >= 0.9


def test_offset_of_three_sigma_flagged_by_four_sensors_and_named_by_six(model, model6):
    out = {}
    for name, m in (("4", model), ("6", model6)):
        times, alpha, clean = clean_readings(m, np.random.default_rng(6), 12.0)
        data = inject_fault(times, clean, "offset", 2, 3.0 * m.noise.sigma[2], 2.0, np.random.default_rng(7))
        out[name] = run_fault_trial(m, times, alpha, data, sensor=2, onset_s=2.0)
        after = times >= 2.0
        assert out[name].flagged[after][100:].mean() >= 0.9
    assert out["6"].named[times >= 2.0][100:].mean() >= 0.9
    assert not out["4"].named.any()  # one parity direction: every sensor's ratio is equal, none is named
