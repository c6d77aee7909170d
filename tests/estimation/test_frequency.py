"""The rate-augmented filter on a synthetic rotating wake whose frequency differs from the training one.

Independent reference: an exact rotation written out here (closed form), at a
frequency the model was not fitted to.
"""

import numpy as np
import pytest

from lateralline.errors import ConfigError
from lateralline.estimation import FrequencyTracker, LinearDynamics, RateAugmentedDynamics
from lateralline.studies.wake_frequency import zero_crossing_strouhal


def rotation(omega, t, amp=1.0):
    return amp * np.column_stack([np.cos(omega * t), np.sin(omega * t)])


def fitted(omega0=1.0, dt=0.1):
    return LinearDynamics.fit(rotation(omega0, dt * np.arange(200)), dt)


def test_generator_of_fitted_dynamics_is_the_training_rotation():
    dyn = RateAugmentedDynamics.from_linear(fitted(), np.full(2, 0.01), 0.0, 0.0)
    np.testing.assert_allclose(dyn.generator, [[0.0, -1.0], [1.0, 0.0]], atol=1e-6)
    assert dyn.leading_frequency() == pytest.approx(1.0, rel=1e-6)
    # exp(s L dt) is a rotation by s dt
    np.testing.assert_allclose(dyn.propagator(1.3, 0.5), [[np.cos(0.65), -np.sin(0.65)], [np.sin(0.65), np.cos(0.65)]], atol=1e-6)


@pytest.mark.parametrize("ratio", [0.9, 1.1])
def test_tracker_learns_an_untrained_frequency_and_the_fixed_one_does_not(ratio):
    dt, t = 0.1, 0.1 * np.arange(1500)
    truth = rotation(ratio, t)
    rows = np.array([[0.3, 1.0, 0.2], [-0.1, -0.4, 1.0], [0.2, 0.7, 0.7]])  # z = d + H c
    rng = np.random.default_rng(3)
    z = rows[:, 0] + truth @ rows[:, 1:].T + 0.1 * rng.normal(size=(t.size, 3))
    phase = {}
    for kind, q, var in (("frequency", 0.01, 0.1**2), ("fixed", 0.0, 0.0)):
        dyn = RateAugmentedDynamics.from_linear(fitted(), np.full(2, 0.002), q, 1e-4)
        kf = FrequencyTracker(dyn, rows, 0.1).reset(np.zeros(2), np.eye(2), 1.0, var, 1e-4)
        est = kf.run(z, dt)
        err = np.degrees(np.angle(np.exp(1j * (np.arctan2(est[:, 1], est[:, 0]) - ratio * t))))
        phase[kind] = np.median(np.abs(err[t > 4 * np.pi / ratio * 2]))
        if kind == "frequency":
            assert est[-300:, 2].mean() == pytest.approx(ratio, rel=0.005)
        else:
            assert np.all(est[:, 2] == 1.0)
    assert phase["frequency"] < 5.0
    assert phase["fixed"] > 3 * phase["frequency"]


def test_zero_crossings_of_a_sine_give_its_frequency():
    t = np.linspace(0.0, 50.0, 5001)
    assert zero_crossing_strouhal(t, np.sin(2 * np.pi * 0.178 * t + 0.3), diameter=2.0, speed=4.0) == pytest.approx(0.178 / 2.0, rel=1e-4)
    with pytest.raises(ConfigError, match="zero crossings"):
        zero_crossing_strouhal(t[:10], np.ones(10))


def test_bad_rows_and_readings_get_one_line():
    dyn = RateAugmentedDynamics.from_linear(fitted(), np.full(2, 0.01), 0.0, 0.0)
    with pytest.raises(ConfigError, match="rows need shape"):
        FrequencyTracker(dyn, np.ones((3, 2)), 0.1)
    kf = FrequencyTracker(dyn, np.ones((3, 3)), 0.1).reset(np.zeros(2), np.eye(2))
    with pytest.raises(ConfigError, match="expected 3 readings"):
        kf.update(np.ones(2))
    with pytest.raises(ConfigError, match="rate_std"):
        RateAugmentedDynamics(np.eye(2), np.ones(2), -1.0, 0.0)
