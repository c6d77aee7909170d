"""Sensors, noise and the pairwise pressure-difference measurement model.

Independent references: the explicit pair order of eq. 2.8, closed-form
Bernoulli pressures on the foil (written out here from the circle-plane
solution with the Kutta condition), finite differences, numpy's
pseudo-inverse, and the sampling distribution of the standard deviation.
"""

import numpy as np
import pytest
from scipy import stats

from lateralline.bodies import circle, joukowski_foil
from lateralline.errors import ConfigError, GeometryError
from lateralline.pod import POD
from lateralline.sensors import NoiseModel, PressureDifferences, SensorLayout, difference_matrix, pair_indices

NOISE4 = NoiseModel.absolute(1.0, 4)

RHO = 1000.0
SENSORS_DEG = [160.0, 170.0, 190.0, 200.0]


@pytest.fixture(scope="module")
def lib(foil_library):
    return foil_library


@pytest.fixture(scope="module")
def comp(foil_pod):
    return foil_pod


@pytest.fixture(scope="module")
def layout(foil):
    return SensorLayout.from_angles(foil, SENSORS_DEG)


@pytest.fixture(scope="module")
def model(comp, layout):
    return PressureDifferences(comp, layout, 2, NOISE4)


def bernoulli_pressures(body, theta, q, alpha):
    """Quasi-steady gauge pressure at surface angles, from the closed-form surface speed."""
    zeta = body.center + body.radius * np.exp(1j * theta)
    speed = 2.0 * q * np.abs(np.sin(theta - alpha) + np.sin(alpha)) / np.abs(1.0 - body.a**2 / zeta**2)
    return 0.5 * RHO * (q**2 - speed**2)


# ------------------------------------------------------------ pair algebra
def test_pair_order():
    # eq. 2.8 order 12, 13, 14, 23, 24, 34 (zero-based here)
    np.testing.assert_array_equal(pair_indices(4), [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]])
    assert pair_indices(2).tolist() == [[0, 1]]
    assert pair_indices(5).shape == (10, 2)


def test_difference_matrix():
    p = np.array([3.0, -1.0, 7.5, 2.0])
    expected = [3 + 1, 3 - 7.5, 3 - 2, -1 - 7.5, -1 - 2, 7.5 - 2]
    np.testing.assert_allclose(difference_matrix(4) @ p, expected, rtol=0, atol=1e-15)
    b = difference_matrix(3)
    np.testing.assert_array_equal(b, [[1, -1, 0], [1, 0, -1], [0, 1, -1]])


def test_layout_from_angles(foil, layout):
    assert layout.n_sensors == 4 and layout.n_pairs == 6
    np.testing.assert_allclose(layout.theta, np.radians(SENSORS_DEG))
    zeta = foil.center + foil.radius * np.exp(1j * np.radians(SENSORS_DEG))
    np.testing.assert_allclose(layout.z, zeta + foil.a**2 / zeta, rtol=1e-14)
    # front sensors sit a few millimetres from the leading edge, symmetric about y = 0
    assert np.all(layout.z.real < -0.08)
    np.testing.assert_allclose(layout.z[::-1], np.conj(layout.z), atol=1e-15)


# ---------------------------------------------------------- model vs truth
@pytest.mark.parametrize("index", [0, 17, 115, 200, 230])
def test_predict_matches_closed_form_bernoulli(lib, comp, model, foil, index):
    q, alpha = lib.speed[index], lib.alpha[index]
    lam = comp.coefficients_[index, :2]
    p = bernoulli_pressures(foil, np.radians(SENSORS_DEG), q, alpha)
    d_exact = difference_matrix(4) @ p
    d_model = model.predict(lam)
    # two components modes represent potential flow exactly; rounding relative
    # to the dynamic pressure (up to 80 Pa)
    np.testing.assert_allclose(d_model, d_exact, rtol=0, atol=1e-9 * 0.5 * RHO * q**2)
    # the sensor speeds as well
    zeta = foil.center + foil.radius * np.exp(1j * np.radians(SENSORS_DEG))
    speed = 2 * q * np.abs(np.sin(np.radians(SENSORS_DEG) - alpha) + np.sin(alpha)) / np.abs(1 - foil.a**2 / zeta**2)
    np.testing.assert_allclose(model.sensor_speed_squared(lam), speed**2, rtol=1e-9)


def test_predict_batch_shape(lib, comp, model, foil):
    idx = np.arange(0, 231, 23)
    out = model.predict(comp.coefficients_[idx, :2])
    assert out.shape == (idx.size, 6)
    for row, k in zip(out, idx):
        p = bernoulli_pressures(foil, np.radians(SENSORS_DEG), lib.speed[k], lib.alpha[k])
        np.testing.assert_allclose(row, difference_matrix(4) @ p, atol=1e-9 * 80)  # rounding vs 80 Pa


def test_predict_symmetric_in_sign(model):
    rng = np.random.default_rng(10)
    lam = rng.normal(scale=50.0, size=(20, 2))
    # homogeneous quadratic forms without a mean: D(L) = D(-L), rounding only
    np.testing.assert_allclose(model.predict(-lam), model.predict(lam), rtol=1e-12, atol=1e-9)
    assert np.max(np.abs(model.predict(lam))) > 1.0  # not trivially zero


def test_predict_not_symmetric_with_mean(lib, layout):
    """With a subtracted mean the forms gain linear terms, so D(L) != D(-L)."""
    pod = POD("components", subtract_mean=True).fit(lib)
    m = PressureDifferences(pod, layout, 2, NOISE4)
    lam = pod.coefficients_[200, :2]
    assert np.max(np.abs(m.predict(lam) - m.predict(-lam))) > 1.0  # Pa
    # and still exact for a library snapshot
    p = bernoulli_pressures(joukowski_foil(), np.radians(SENSORS_DEG), lib.speed[200], lib.alpha[200])
    np.testing.assert_allclose(m.predict(lam), difference_matrix(4) @ p, atol=1e-9 * 80)


def test_jacobian_matches_finite_difference(model):
    rng = np.random.default_rng(11)
    for _ in range(5):
        lam = rng.normal(scale=60.0, size=2)
        jac = model.jacobian(lam)
        assert jac.shape == (6, 2)
        h = 1e-3
        fd = np.column_stack([(model.predict(lam + h * e) - model.predict(lam - h * e)) / (2 * h) for e in np.eye(2)])
        # D is quadratic, so the central difference is exact up to rounding
        # (~1e-16 * |D| / h with |D| ~ 100 Pa)
        np.testing.assert_allclose(jac, fd, rtol=1e-7, atol=1e-8)


def test_speed_formulation_model_at_probe(lib, layout, foil):
    """Speed formulation with all resolved modes: the sensor pressure differences of a snapshot.

    Modes with singular value below 1e-10 s_1 are dropped (their probe
    extension divides by rounding noise), so the probes are not reproduced
    exactly: the residual is the part of the surface speed that the field
    energy ranks below 1e-10; measured 0.27 Pa of 45 Pa dynamic pressure.
    """
    pod = POD("speed").fit(lib)
    m = PressureDifferences(pod, layout, pod.n_available, NOISE4)
    lam = pod.coefficients_[50]
    p = bernoulli_pressures(foil, np.radians(SENSORS_DEG), lib.speed[50], lib.alpha[50])
    np.testing.assert_allclose(m.predict(lam), difference_matrix(4) @ p, atol=1e-2 * 0.5 * RHO * lib.speed[50] ** 2)


# ------------------------------------------------------------------ noise
def test_noise_from_fraction():
    noise = NoiseModel.from_fraction(0.1, 0.3, 4)
    # 0.1 * 1/2 * 1000 * 0.3^2 = 4.5 Pa
    np.testing.assert_allclose(noise.sigma, [4.5] * 4, rtol=1e-14)
    np.testing.assert_allclose(NoiseModel.absolute(2.0, 3).sigma, [2.0, 2.0, 2.0])


def test_noise_sample_statistics():
    noise = NoiseModel(np.array([4.5, 1.0, 10.0]))
    rng = np.random.default_rng(12)
    n = 20000
    truth = np.array([10.0, -5.0, 0.0])
    draws = noise.sample(np.broadcast_to(truth, (n, 3)), rng)
    s = draws.std(axis=0, ddof=1)
    # (n-1) s^2 / sigma^2 ~ chi2(n-1): two-sided 99.99 % interval for s/sigma
    lo, hi = np.sqrt(stats.chi2.ppf([5e-5, 1 - 5e-5], n - 1) / (n - 1))
    assert np.all(s / noise.sigma > lo) and np.all(s / noise.sigma < hi)
    # the mean is the true pressure within 4.5 standard errors
    assert np.all(np.abs(draws.mean(axis=0) - truth) < 4.5 * noise.sigma / np.sqrt(n))
    # independent sensors: sample correlations within 4.5 / sqrt(n)
    c = np.corrcoef(draws.T)
    assert np.max(np.abs(c[np.triu_indices(3, 1)])) < 4.5 / np.sqrt(n)


def test_whitener_correlated_is_pinv_of_difference_covariance():
    sigma = np.array([1.0, 2.0, 3.0, 4.0])
    noise = NoiseModel(sigma)
    w = noise.whitener(correlated=True)
    b = difference_matrix(4)
    cov = b @ np.diag(sigma**2) @ b.T
    # only N - 1 = 3 differences are independent
    assert w.shape == (3, 6)
    np.testing.assert_allclose(w.T @ w, np.linalg.pinv(cov, rcond=1e-10), rtol=1e-10, atol=1e-12)
    # Mahalanobis norm of the differences of a pressure vector equals the
    # generalised-least-squares norm of the pressures modulo a common offset:
    # min_c sum ((p_i - c)/sigma_i)^2
    p = np.array([3.0, -1.0, 4.0, 1.5])
    wts = 1 / sigma**2
    c = np.sum(wts * p) / np.sum(wts)
    assert np.sum((w @ (b @ p)) ** 2) == pytest.approx(np.sum(wts * (p - c) ** 2), rel=1e-12)


def test_whitener_uncorrelated_is_eq_2_11():
    sigma = np.array([1.0, 2.0, 3.0, 4.0])
    w = NoiseModel(sigma).whitener(correlated=False)
    pairs = [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]
    expected = np.diag([1 / np.sqrt(sigma[i] ** 2 + sigma[j] ** 2) for i, j in pairs])
    np.testing.assert_allclose(w, expected, rtol=1e-14)


def test_whitener_missing_sensor_drops_pairs():
    sigma = np.array([1.0, 2.0, 3.0, 4.0])
    noise = NoiseModel(sigma)
    avail = np.array([True, False, True, True])
    touching = [0, 3, 4]  # pairs 12, 23, 24 touch sensor 2 (index 1)
    kept = [1, 2, 5]  # pairs 13, 14, 34
    for correlated in (True, False):
        w = noise.whitener(avail, correlated=correlated)
        np.testing.assert_array_equal(w[:, touching], 0.0)
    wu = noise.whitener(avail, correlated=False)
    np.testing.assert_allclose(np.diag(wu[:, kept]), [1 / np.sqrt(1 + 9), 1 / np.sqrt(1 + 16), 1 / np.sqrt(9 + 16)])
    # correlated: same as three sensors with the sensor removed from the start
    wc = noise.whitener(avail, correlated=True)
    w3 = NoiseModel(sigma[[0, 2, 3]]).whitener(correlated=True)
    assert wc.shape == (2, 6)
    np.testing.assert_allclose(wc[:, kept].T @ wc[:, kept], w3.T @ w3, rtol=1e-10, atol=1e-14)
    # nothing left
    assert NoiseModel(sigma).whitener(np.array([True, False, False, False])).shape == (0, 6)


# ----------------------------------------------------------- bad inputs
def test_from_coordinates(foil):
    z = foil.surface_point(np.radians(SENSORS_DEG))
    lay = SensorLayout.from_coordinates(foil, np.column_stack([z.real, z.imag]))
    np.testing.assert_allclose(np.exp(1j * lay.theta), np.exp(1j * np.radians(SENSORS_DEG)), atol=1e-9)
    with pytest.raises(GeometryError):
        SensorLayout.from_coordinates(foil, [[z[0].real, z[0].imag], [0.0, 0.0]])  # origin is inside the foil
    with pytest.raises(GeometryError):
        SensorLayout.from_coordinates(circle(), [[0.029, 0.0], [0.01, 0.01]])


def test_too_few_sensors(foil):
    with pytest.raises(ConfigError):
        SensorLayout.from_angles(foil, [160.0])
    with pytest.raises(ConfigError):
        SensorLayout.from_angles(foil, [])
    z = foil.surface_point(np.radians(160.0))
    with pytest.raises(ConfigError):
        SensorLayout.from_coordinates(foil, [[z.real, z.imag]])
    with pytest.raises(ConfigError):
        SensorLayout.from_coordinates(foil, [[1.0, 2.0, 3.0], [1.0, 2.0, 3.0]])
    with pytest.raises(ConfigError):
        SensorLayout.from_angles(foil, [160.0, np.nan])


def test_bad_noise():
    for bad in ([0.0, 1.0], [-1.0, 1.0], [np.nan, 1.0]):
        with pytest.raises(ConfigError):
            NoiseModel(np.array(bad))
    with pytest.raises(ConfigError):
        NoiseModel.from_fraction(0.0, 0.3, 4)
    with pytest.raises(ConfigError):
        NoiseModel.from_fraction(0.1, -0.3, 4)
