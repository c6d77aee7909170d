"""The Kalman filter and fitted dynamics on linear sensors (as the wake study uses them), and the study on the Nek5000 data.

Independent references: the closed-form Gaussian posterior (information
form, written out here), the grid Bayes filter on the same linear problem,
an exactly linear rotation for the least-squares dynamics.
"""

import numpy as np
import pytest

from lateralline.estimation import GridBayesFilter, KalmanFilter, LinearDynamics, Static
from lateralline.sensors import LinearSensors

RNG = np.random.default_rng(11)


def problem(differences):
    rows = np.column_stack([RNG.normal(size=4), RNG.normal(size=(4, 2))])
    sigma = np.array([0.3, 0.5, 0.4, 0.6])
    return LinearSensors(rows, sigma, differences=differences), rows, sigma


@pytest.mark.parametrize("differences", [False, True])
def test_kalman_update_equals_the_closed_form_posterior(differences):
    model, rows, sigma = problem(differences)
    m0, p0 = np.array([0.2, -0.1]), np.array([[1.0, 0.3], [0.3, 0.5]])
    readings = rows @ np.array([1.0, 0.7, -0.4]) + sigma * RNG.normal(size=4)
    kf = KalmanFilter(model, np.full(2, -5.0), np.full(2, 5.0), Static(2))
    kf.reset((m0, p0))
    est = kf.update(model.observe(readings))
    # closed form: with differences, the N-1 independent contrasts r_0 - r_i carry all the information
    t = np.eye(4) if not differences else np.column_stack([np.ones(3), -np.eye(3)])
    h, b = t @ rows[:, 1:], t @ rows[:, 0]
    r = t @ np.diag(sigma**2) @ t.T
    info = np.linalg.inv(p0) + h.T @ np.linalg.solve(r, h)
    cov = np.linalg.inv(info)
    mean = cov @ (np.linalg.solve(p0, m0) + h.T @ np.linalg.solve(r, t @ readings - b))
    np.testing.assert_allclose(est.mean, mean, rtol=1e-10)
    np.testing.assert_allclose(est.cov, cov, rtol=1e-10)


def test_kalman_equals_the_grid_filter_on_the_same_linear_problem():
    model, rows, sigma = problem(True)
    readings = rows @ np.array([1.0, 0.3, -0.2]) + sigma * RNG.normal(size=4)
    grid = GridBayesFilter(model, np.array([-4.0, -4.0]), np.array([4.0, 4.0]), np.array([401, 401]), Static(2))
    g = grid.update(model.observe(readings))
    kf = KalmanFilter(model, np.full(2, -4.0), np.full(2, 4.0), Static(2))
    kf.reset((np.zeros(2), np.eye(2) * 1e8))
    k = kf.update(model.observe(readings))
    np.testing.assert_allclose(g.mean, k.mean, atol=2e-3)
    np.testing.assert_allclose(g.cov, k.cov, atol=2e-3, rtol=2e-2)


def test_fitted_dynamics_recover_an_exact_rotation():
    ang = 0.3
    rot = np.array([[np.cos(ang), -np.sin(ang)], [np.sin(ang), np.cos(ang)]])
    c = [np.array([1.0, 0.0])]
    for _ in range(40):
        c.append(rot @ c[-1] + np.array([0.1, -0.2]))
    d = LinearDynamics.fit(np.array(c), 0.2)
    np.testing.assert_allclose(d.matrix, rot, atol=1e-10)
    np.testing.assert_allclose(d.offset, [0.1, -0.2], atol=1e-10)
    assert np.abs(d.cov).max() < 1e-20


@pytest.mark.requires("nek5000")
def test_wake_study_tracks_the_shedding_phase():
    from lateralline.studies.wake import run_wake_study

    st = run_wake_study(n_probes=(4,), sigmas=(0.05,), train=80, test=60, picture=(0, 0))
    rows = {r[0]: r for r in st.table()}
    assert rows["fitted"][4] < 5.0  # median phase error [deg] with the fitted dynamics
    assert rows["random walk"][4] > 2 * rows["fitted"][4]  # a random walk only diffuses
    assert rows["fitted"][3] < rows["random walk"][3]
