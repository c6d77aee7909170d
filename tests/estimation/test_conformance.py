"""Every registered filter passes the conformance kit (lateralline.testing.check_filter), and the kit catches a broken one."""

import numpy as np
import pytest

from lateralline.errors import ConfigError
from lateralline.estimation import FILTERS, KalmanFilter, Static, run_filter
from lateralline.testing import check_filter, linear_gaussian_problem, reference_kalman


@pytest.mark.parametrize("kind", sorted(FILTERS))
def test_every_registered_filter_conforms(kind):
    found = check_filter(FILTERS[kind])
    assert found["weight_sum_error"] < 1e-9
    # the Gaussian filters are exact on a linear-Gaussian model (the flat reference prior aside), the grids close
    assert found["mean_error_sd"] < (0.01 if kind in ("kalman", "ekf", "ukf") else 0.2), found


class _Inflating(KalmanFilter):
    """A Kalman filter whose prediction inflates the covariance even over dt = 0."""

    def predict(self, dt, control=None):
        super().predict(dt, control)
        self.cov_ = 1.05 * self.cov_


class _Overconfident(KalmanFilter):
    """A Kalman filter that forgets the transition noise."""

    def predict(self, dt, control=None):
        super().predict(0.0, control)


class _Forgetful(KalmanFilter):
    """A Kalman filter whose reset keeps the posterior of the previous run."""

    def reset(self, prior=None):
        if not hasattr(self, "mean_"):
            super().reset(prior)


@pytest.mark.parametrize(
    "cls, message",
    [
        (_Inflating, "dt = 0"),
        (_Overconfident, "differs from the Kalman filter"),
        (_Forgetful, "a second run after reset"),
    ],
)
def test_the_kit_fails_a_broken_filter(cls, message):
    with pytest.raises(AssertionError, match=message):
        check_filter(cls)


def test_the_reference_is_the_closed_form_posterior_of_one_sample():
    """One sample from a flat prior: mean and covariance of weighted least squares."""
    p = linear_gaussian_problem(n_samples=1)
    rows, sigma = p["model"].rows, p["model"].sigma
    mean, cov = reference_kalman(rows, sigma, [0.4, 0.3], p["readings"], 0.1)
    h = rows[:, 1:] / sigma[:, None]
    expected = np.linalg.lstsq(h, (p["readings"][0] - rows[:, 0]) / sigma, rcond=None)[0]
    np.testing.assert_allclose(mean[0], expected, rtol=1e-12)
    np.testing.assert_allclose(cov[0], np.linalg.inv(h.T @ h), rtol=1e-12)


def test_independent_samples_each_start_from_the_prior():
    """Static prior N(m0, P0), one sample each: the Gaussian update of the prior by that sample alone."""
    p = linear_gaussian_problem(n_samples=5)
    model = p["model"]
    m0, p0 = np.array([0.1, -0.1]), np.diag([0.5, 0.8])
    kf = KalmanFilter(model, p["lower"], p["upper"], Static(2))
    out = run_filter(kf, [model.observe(r) for r in p["readings"]], None, prior=(m0, p0), independent=True)
    h, r = model.rows[:, 1:], np.diag(model.sigma**2)
    for k, z in enumerate(p["readings"]):
        gain = p0 @ h.T @ np.linalg.inv(h @ p0 @ h.T + r)
        np.testing.assert_allclose(out["mean"][k], m0 + gain @ (z - model.rows[:, 0] - h @ m0), rtol=1e-10)
        np.testing.assert_allclose(out["cov"][k], p0 - gain @ h @ p0, rtol=1e-10)


def test_sample_times_and_a_uniform_interval_agree_and_a_wrong_count_is_refused():
    p = linear_gaussian_problem(n_samples=6)
    z = [p["model"].observe(r) for r in p["readings"]]
    kf = KalmanFilter(p["model"], p["lower"], p["upper"], p["transition"])
    uniform = run_filter(kf, z, 0.25, record=("mean",))["mean"]
    timed = run_filter(kf, z, 0.25 * np.arange(6), record=("mean",))["mean"]
    np.testing.assert_allclose(timed, uniform, rtol=1e-12)
    with pytest.raises(ConfigError, match="one time per sample"):
        run_filter(kf, z, np.arange(5.0))
