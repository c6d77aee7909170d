"""Transition models with a known input and fitted dynamics.

References: the closed-form potential flow (the library's coefficients at
alpha + delta are the rotation of those at alpha), a simulated linear
system with known matrices, the Nek5000 cylinder wake's published POD
coefficients (shared data; skipped when absent), and the model file read
back.
"""

from dataclasses import replace

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.errors import ConfigError
from lateralline.estimation import Estimator, KalmanFilter, KnownRotation, LinearDynamics, RandomWalk
from lateralline.io import load_model, save_model
from lateralline.offline import build_model


@pytest.fixture(scope="module")
def foil():
    sc = load_scenario("joukowski", ["field.nx=41", "field.ny=21", "mapping.restarts=1", "motion.duration_s=4"])
    return build_model(sc)


def test_known_rotation_maps_the_library_onto_itself(foil):
    c, a, q = foil.library_coefficients, foil.library_alpha, foil.library_speed
    rot = KnownRotation.fit(c, a, q, np.zeros(2))
    step = np.radians(2.0)  # the library's angle spacing
    pairs = [(i, j) for i in range(a.size) for j in range(a.size)
             if np.isclose(q[i], q[j]) and np.isclose(a[j] - a[i], step)]
    assert len(pairs) > 100
    f = rot.step(1.0, control=step)  # 2 deg over one second
    i, j = np.array(pairs).T
    pred = c[i] @ f.matrix.T + f.offset
    # potential flow: the coefficients are exactly linear in Q (cos a, sin a); rounding of the POD only
    np.testing.assert_allclose(pred, c[j], rtol=0, atol=1e-9 * np.abs(c).max())
    # no turn: identity; and the rotation composes (R(d) R(d) = R(2d))
    np.testing.assert_allclose(rot.matrix(0.0), np.eye(2), atol=1e-14)
    np.testing.assert_allclose(rot.matrix(step) @ rot.matrix(step), rot.matrix(2 * step), atol=1e-12)


def test_known_rotation_refuses_coefficients_that_do_not_rotate():
    a = np.radians(np.linspace(-20, 20, 21))
    q = np.full(21, 0.3)
    c = np.stack([q, q * a**2], axis=1)  # even in alpha: no linear map of (cos, sin) gives it
    with pytest.raises(ConfigError, match="components"):
        KnownRotation.fit(c, a, q, np.zeros(2))


def simulate(a, b, cov, n, seed):
    rng = np.random.default_rng(seed)
    root = np.linalg.cholesky(cov)
    x = np.zeros((n, a.shape[0]))
    x[0] = rng.normal(size=a.shape[0])
    for k in range(1, n):
        x[k] = a @ x[k - 1] + b + root @ rng.normal(size=a.shape[0])
    return x


def test_linear_dynamics_fit_recovers_a_known_system():
    th = 0.3
    a = 0.98 * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    b = np.array([0.05, -0.02])
    cov = np.array([[0.01, 0.002], [0.002, 0.02]])
    x = simulate(a, b, cov, 20000, 11)
    dyn = LinearDynamics.fit(x, 0.1)
    # least squares on 20000 samples: the standard error of A is ~ sqrt(C / (n var x)) ~ 1e-3
    np.testing.assert_allclose(dyn.matrix, a, atol=5e-3)
    np.testing.assert_allclose(dyn.offset, b, atol=5e-3)
    np.testing.assert_allclose(dyn.cov, cov, rtol=0.05, atol=1e-3)
    two = dyn.step(0.2)
    np.testing.assert_allclose(two.matrix, dyn.matrix @ dyn.matrix, rtol=1e-12)
    np.testing.assert_allclose(two.offset, dyn.matrix @ dyn.offset + dyn.offset, rtol=1e-12)
    np.testing.assert_allclose(two.cov, dyn.matrix @ dyn.cov @ dyn.matrix.T + dyn.cov, rtol=1e-12)
    half = dyn.step(0.05)
    np.testing.assert_allclose(half.matrix @ half.matrix, dyn.matrix, atol=1e-10)
    np.testing.assert_allclose(half.matrix @ half.offset + half.offset, dyn.offset, atol=1e-10)
    with pytest.raises(ConfigError):
        LinearDynamics.fit(x[:3], 0.1)


class Probes:
    """Velocity-like probes: z = M a (an affine model standing in for the data helper's probes)."""

    def __init__(self, m, sigma):
        self.m, self.n_modes = m, m.shape[1]
        self.n_sensors = self.n_outputs = m.shape[0]
        self.sigma = sigma

    def predict(self, c):
        return np.asarray(c) @ self.m.T

    def jacobian(self, c):
        return self.m.copy()

    def whitener(self, available=None):
        ok = np.ones(self.n_outputs, bool) if available is None else np.asarray(available, bool)
        return np.diag(np.where(ok, 1.0 / self.sigma, 0.0))[ok]


@pytest.mark.requires("nek5000")
def test_fitted_dynamics_predict_the_wake_better_than_a_random_walk():
    """The Nek5000 wake: dynamics fitted on the first half of the limit cycle, tracked on the second half."""
    from lateralline.studies.wake import load_nek5000

    a = load_nek5000()["a"][1500:, :8]  # limit cycle, 8 modes, dt = 0.1
    fit, test = a[:750], a[750:]
    dyn = LinearDynamics.fit(fit, 0.1)
    # one-step prediction error on unseen samples: far below the step itself (what a random walk predicts)
    pred = test[:-1] @ dyn.matrix.T + dyn.offset
    assert np.sqrt(np.mean((pred - test[1:]) ** 2)) < 0.05 * np.sqrt(np.mean(np.diff(test, axis=0) ** 2))
    # tracking from 3 noisy probes (fewer than modes): the KF with the dynamics beats the random walk
    rng = np.random.default_rng(12)
    m = rng.normal(size=(3, 8))
    sigma = 0.05 * np.abs(test @ m.T).std(axis=0)
    probes = Probes(m, sigma)
    lo, hi = a.min(axis=0) * 1.2, a.max(axis=0) * 1.2
    walk = RandomWalk(np.sqrt(np.mean(np.diff(fit, axis=0) ** 2, axis=0) / 0.1))
    err = {}
    for name, trans in (("dynamics", dyn), ("walk", walk)):
        kf = KalmanFilter(probes, lo, hi, trans)
        e = []
        for k, truth in enumerate(test):
            if k:
                kf.predict(0.1)
            est = kf.update(truth @ m.T + sigma * rng.normal(size=3))
            e.append(est.mean - truth)
        err[name] = np.sqrt(np.mean(np.square(e[50:])))
    assert err["dynamics"] < 0.25 * err["walk"], err


def test_model_file_keeps_the_dynamics_and_the_estimator_uses_them(foil, tmp_path):
    rng = np.random.default_rng(13)
    c = foil.library_coefficients
    dyn = LinearDynamics(0.99 * np.eye(2), 0.01 * c.mean(axis=0), np.diag(foil.filter_diffusion**2 * 0.05), 0.05)
    sc = foil.scenario
    model = replace(foil, scenario=replace(sc, filter=replace(sc.filter, motion="linear", kind="ekf")), dynamics=dyn)
    path = tmp_path / "m.nc"
    save_model(model, path)
    back = load_model(path)
    for key in ("matrix", "offset", "cov"):
        np.testing.assert_array_equal(getattr(back.dynamics, key), getattr(dyn, key))
    assert back.dynamics.dt == dyn.dt
    est = Estimator(back)
    p = foil.noise.sample(np.zeros(4), rng)
    est.update(0.0, p)
    e = est.update(0.05, p)
    assert np.all(np.isfinite(e.coefficients)) and e.health in ("ok", "outside-envelope")
    # and without dynamics, 'linear' is refused with the reason
    with pytest.raises(ConfigError, match="time-resolved"):
        replace(model, dynamics=None).make_filter()


def test_every_filter_kind_runs_the_estimator_and_rotation_needs_components(foil):
    sc = foil.scenario
    rng = np.random.default_rng(14)
    ps = [foil.noise.sample(np.zeros(4), rng) for _ in range(3)]
    for kind in ("grid", "moving_grid", "particle", "ukf", "ekf"):
        for motion in ("random_walk", "rotation"):
            model = replace(foil, scenario=replace(sc, filter=replace(sc.filter, kind=kind, motion=motion, particles=200)))
            est = Estimator(model)
            for k, p in enumerate(ps):
                e = est.update(0.05 * k, p, control=0.1)
            assert np.all(np.isfinite(e.coefficients)) and np.isfinite(e.alpha_median) and e.alpha_interval[0] <= e.alpha_interval[1]
    with pytest.raises(ConfigError, match="linear in the coefficients"):
        replace(foil, scenario=replace(sc, filter=replace(sc.filter, kind="kalman"))).make_filter()
    with pytest.raises(ConfigError, match="components"):
        KnownRotation.fit(np.abs(foil.library_coefficients) ** 1.5, foil.library_alpha, foil.library_speed, np.zeros(2))
    with pytest.raises(ConfigError, match="filter.kind"):
        load_scenario("joukowski", ["filter.kind='dense'"])


def test_cli_runs_the_study_with_another_filter_and_refuses_an_unknown_kind():
    import json

    from typer.testing import CliRunner

    from lateralline.cli import app

    common = ["--set", "field.nx=41", "--set", "field.ny=21", "--set", "mapping.restarts=1", "--set", "motion.duration_s=2"]
    res = CliRunner().invoke(app, ["estimate", "joukowski", "--set", "filter.kind='ukf'", "--set", "filter.motion='rotation'",
                                   *common, "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert out["median_ebar_after_1s_percent"] < 5.0 and len(out["coeff_map"]) == 41
    bad = CliRunner().invoke(app, ["estimate", "joukowski", "--set", "filter.kind='dense'", *common])
    assert bad.exit_code != 0 and "filter.kind must be" in bad.output
