"""Grid Bayesian filter and motion models.

Independent references: conservation of probability mass, the variance of a
random walk (variances add under convolution), the analytic posterior of a
linear-Gaussian model (written out here with numpy's pseudo-inverse),
the Fisher information of the pressure model (posterior covariance ~ 1/n),
and the peak of a Gaussian.
"""

from types import SimpleNamespace

import numpy as np
import pytest

from lateralline.errors import ConfigError
from lateralline.estimation import GridBayesFilter, RandomWalk, Static
from lateralline.sensors import NoiseModel, PressureDifferences, SensorLayout, difference_matrix, pair_indices


# ===================================================================== motion
def grid_moments(density, axes):
    """Mass, mean and variance per axis of a density on a regular grid."""
    mass = density.sum()
    mesh = np.meshgrid(*axes, indexing="ij")
    mean = [np.sum(m * density) / mass for m in mesh]
    var = [np.sum((m - mu) ** 2 * density) / mass for m, mu in zip(mesh, mean)]
    return mass, np.array(mean), np.array(var)


def delta_on_grid(n=(121, 161)):  # edges >= 10 sigma from the centre for every case below
    d = np.zeros(n)
    d[n[0] // 2, n[1] // 2] = 1.0
    return d


SPACING = np.array([0.05, 0.2])


def propagate_delta(sigma_cells, dt=0.25):
    """Propagate a delta with per-axis increments of sigma_cells grid cells."""
    std = np.asarray(sigma_cells) * SPACING / np.sqrt(dt)  # coefficient units / sqrt(s)
    d = delta_on_grid()
    axes = [np.arange(k) * h for k, h in zip(d.shape, SPACING)]
    out = RandomWalk(std).propagate(d, SPACING, dt)
    _, mean0, _ = grid_moments(d, axes)
    mass, mean, var = grid_moments(out, axes)
    return out, mass, mean - mean0, var, (std * np.sqrt(dt)) ** 2


@pytest.mark.parametrize("sigma_cells", [(0.1, 0.3), (0.45, 0.25), (0.49, 0.05)])
def test_diffusion_subcell_variance_exact(sigma_cells):
    out, mass, shift, var, expected = propagate_delta(sigma_cells)
    # mass conserved, no drift, variance of a random walk (std sqrt(dt))^2;
    # a discrete kernel can carry exactly this variance below one cell (the
    # 3-point kernel [s^2/2, 1-s^2, s^2/2], or the discrete Gaussian), so
    # only rounding and a truncated tail far below 1e-9 are allowed
    assert mass == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(shift, 0.0, atol=1e-12)
    np.testing.assert_allclose(var, expected, rtol=1e-9)
    assert np.all(out >= 0)


@pytest.mark.parametrize("sigma_cells", [(0.5, 2.5), (0.6, 4.0), (0.75, 1.0), (1.0, 1.5), (2.5, 6.0)])
def test_diffusion_multicell_variance(sigma_cells):
    out, mass, shift, var, expected = propagate_delta(sigma_cells)
    assert mass == pytest.approx(1.0, abs=1e-12)
    np.testing.assert_allclose(shift, 0.0, atol=1e-12)
    # a random walk adds (std sqrt(dt))^2 of variance whatever the grid.  A
    # sampled Gaussian kernel misses this badly near half a cell (-14 % at
    # sigma = 0.5) and, truncated at 4 sigma, by ~1e-3 for wide kernels; an
    # exact-variance kernel truncated at a tail below 1e-12 is good to ~1e-9,
    # so 1e-8 is the tolerance
    np.testing.assert_allclose(var, expected, rtol=1e-8)


def test_diffusion_variance_monotonic_in_std():
    """More diffusion never gives a narrower prior (checked across the 0.5-cell switch)."""
    sig = np.linspace(0.3, 1.2, 91)  # steps of 0.01 cell
    var = [propagate_delta((s, 1.0))[3][0] for s in sig]
    assert np.all(np.diff(var) > 0)


def test_diffusion_conserves_mass_of_interior_density():
    rng = np.random.default_rng(20)
    d = np.zeros((200, 180))
    d[90:110, 80:100] = rng.uniform(size=(20, 20))  # 80 cells from every edge
    spacing = np.array([0.02, 0.04])
    for std in ([0.01, 0.02], [0.05, 0.1], [0.1, 0.0]):
        out = RandomWalk(np.array(std)).propagate(d, spacing, 0.5)
        # sigma <= 3.6 cells: the edges are > 20 sigma away, where a Gaussian
        # tail is ~1e-90, so no mass may be lost (rounding only)
        assert out.sum() == pytest.approx(d.sum(), rel=1e-12)
        assert np.all(out >= -1e-15)
    # zero diffusion or zero time: unchanged (and a copy)
    out = RandomWalk(np.array([0.0, 0.0])).propagate(d, spacing, 1.0)
    np.testing.assert_array_equal(out, d)
    assert out is not d
    np.testing.assert_array_equal(RandomWalk(np.array([1.0, 1.0])).propagate(d, spacing, 0.0), d)


def test_static_motion_copies():
    d = np.random.default_rng(21).uniform(size=(5, 6))
    out = Static().propagate(d, np.array([1.0, 1.0]), 3.0)
    np.testing.assert_array_equal(out, d)
    assert out is not d


def test_diffusion_rejects_bad_std():
    for bad in ([-1.0, 1.0], [np.nan, 1.0], [[1.0]]):
        with pytest.raises(ConfigError):
            RandomWalk(np.array(bad))


# ============================================================ linear toy model
class LinearModel:
    """A linear measurement model of pressure differences, D = H Lambda + b (what the filter uses of a model)."""

    def __init__(self, h, b, noise, correlated=True):
        self.h = np.asarray(h, float)
        self.b = np.asarray(b, float)
        self.noise, self.correlated = noise, correlated
        self.n_modes = self.h.shape[1]
        self.n_sensors = noise.sigma.size
        self.n_outputs = self.n_sensors * (self.n_sensors - 1) // 2

    def predict(self, nodes):
        return np.asarray(nodes) @ self.h.T + self.b

    def whitener(self, available=None):
        if available is not None and not np.any(available):
            return np.zeros((0, self.n_outputs))
        assert available is None or np.all(available)  # the toy tests use all or none
        return self.noise.whitener(None, self.correlated)


SIGMA3 = np.array([1.0, 1.5, 2.0])
H3 = 5.0 * np.array([[2.0, -1.0], [0.5, 3.0], [-1.0, 1.0]])  # posterior sd ~0.2 per measurement
B3 = np.array([0.3, -0.2, 0.1])


def analytic_posterior(model, sigma, z, correlated, prior_mean=None, prior_cov=None):
    """Gaussian posterior of Lambda for D = H L + b + B e, e ~ N(0, diag sigma^2)."""
    n = sigma.size
    bmat = difference_matrix(n)
    if correlated:
        p = np.linalg.pinv(bmat @ np.diag(sigma**2) @ bmat.T, rcond=1e-10)
    else:
        p = np.diag(1.0 / (bmat**2 @ sigma**2))
    prec = model.h.T @ p @ model.h
    rhs = model.h.T @ p @ (z - model.b)
    if prior_mean is not None:
        pinv = np.linalg.inv(prior_cov)
        prec = prec + pinv
        rhs = rhs + pinv @ prior_mean
    cov = np.linalg.inv(prec)
    return cov @ rhs, cov


def gaussian_on_nodes(nodes, mean, cov, shape):
    d = nodes - mean
    logp = -0.5 * np.einsum("gi,ij,gj->g", d, np.linalg.inv(cov), d)
    p = np.exp(logp - logp.max()).reshape(shape)
    return p / p.sum()


def toy_filter(correlated=True, n=(153, 137), lower=(-1.5, -2.0), upper=(2.3, 1.4)):
    model = LinearModel(H3, B3, NoiseModel(SIGMA3), correlated)
    return GridBayesFilter(model, np.array(lower), np.array(upper), n, Static(2)), model


@pytest.mark.parametrize("correlated", [True, False])
def test_linear_gaussian_posterior_is_analytic(correlated):
    filt, model = toy_filter(correlated)
    truth = np.array([0.4, -0.3])
    rng = np.random.default_rng(22)
    z = model.predict(truth) + difference_matrix(3) @ (SIGMA3 * rng.normal(size=3))
    est = filt.update(z)
    mean, cov = analytic_posterior(model, SIGMA3, z, correlated)
    # the grid holds the posterior to +-6 sd and the nodes (0.025 apart) are
    # more than 5 per sd: sampled Gaussian moments are then exact far below
    # 1e-8 (aliasing ~exp(-2 pi^2 25)); the 6-sd truncation costs ~1e-8 of the
    # variance, hence rtol 1e-6 on the covariance
    sd = np.sqrt(np.diag(cov))
    assert np.all(sd > 5 * filt.spacing_)
    assert np.all(mean - 6 * sd > [ax[0] for ax in filt.axes_]) and np.all(mean + 6 * sd < [ax[-1] for ax in filt.axes_])
    np.testing.assert_allclose(est.mean, mean, rtol=0, atol=1e-8)
    np.testing.assert_allclose(est.cov, cov, rtol=1e-6, atol=1e-10)
    # the whole density, node by node (rounding of exp of O(100))
    ref = gaussian_on_nodes(filt.nodes, mean, cov, filt.shape_)
    np.testing.assert_allclose(filt.posterior_, ref, rtol=0, atol=1e-12 * ref.max() + 1e-300)
    np.testing.assert_allclose(filt.posterior_.sum(), 1.0, rtol=1e-13)


def test_linear_gaussian_with_gaussian_prior():
    filt, model = toy_filter(True)
    pm, pc = np.array([-0.5, 0.2]), np.array([[0.09, 0.02], [0.02, 0.04]])
    filt.reset(gaussian_on_nodes(filt.nodes, pm, pc, filt.shape_))
    z = np.array([1.0, -0.5, -1.5])
    est = filt.update(z)
    mean, cov = analytic_posterior(model, SIGMA3, z, True, pm, pc)
    # as above: product of two Gaussians on a fine, wide grid
    np.testing.assert_allclose(est.mean, mean, atol=1e-8)
    np.testing.assert_allclose(est.cov, cov, rtol=1e-6)


def test_repeated_updates_add_information():
    """n identical-noise-level updates with a static motion: posterior precision n times one update's."""
    filt, model = toy_filter(True, n=(201, 161), lower=(-1.5, -1.0), upper=(1.5, 1.0))
    rng = np.random.default_rng(23)
    truth = np.array([0.2, 0.1])
    zs = [model.predict(truth) + difference_matrix(3) @ (SIGMA3 * rng.normal(size=3)) for _ in range(10)]
    for z in zs:
        filt.predict(0.1)
        est = filt.update(z)
    _, cov1 = analytic_posterior(model, SIGMA3, zs[0], True)
    # linear-Gaussian: exactly cov1 / 10, mean of the ten least-squares estimates
    np.testing.assert_allclose(est.cov, cov1 / 10, rtol=1e-5)
    means = [analytic_posterior(model, SIGMA3, z, True)[0] for z in zs]
    np.testing.assert_allclose(est.mean, np.mean(means, axis=0), atol=1e-8)


def test_update_none_leaves_prior():
    filt, model = toy_filter(True)
    prior = gaussian_on_nodes(filt.nodes, np.array([0.3, 0.1]), np.diag([0.04, 0.02]), filt.shape_)
    filt.reset(prior)
    est = filt.update(None)
    np.testing.assert_array_equal(filt.posterior_, filt.prior_)
    np.testing.assert_allclose(filt.posterior_, prior / prior.sum(), rtol=1e-14)
    np.testing.assert_allclose(est.mean, [0.3, 0.1], atol=1e-8)  # > 6 sd inside the grid, > 5 nodes per sd
    # all-missing measurement: also skipped
    filt.update(np.full(3, np.nan))
    np.testing.assert_allclose(filt.posterior_, prior / prior.sum(), rtol=1e-14)
    # after a real update and a diffusion prediction, update(None) keeps the new prior
    filt.motion = RandomWalk(np.array([0.1, 0.1]))
    filt.update(np.array([1.0, 0.0, -1.0]))
    filt.predict(0.5)
    new_prior = filt.prior_.copy()
    filt.update(None)
    np.testing.assert_array_equal(filt.posterior_, new_prior)


@pytest.mark.parametrize("correlated", [True, False])
def test_posterior_uniform_prior_before_any_update(correlated):
    filt, _ = toy_filter(correlated, n=(5, 7), lower=(-3.0, -2.0), upper=(3.0, 2.0))
    np.testing.assert_allclose(filt.posterior_, 1.0 / 35)
    est = filt.estimate()
    np.testing.assert_allclose(est.mean, [0.0, 0.0], atol=1e-14)  # centre of the symmetric grid
    # variance of a discrete uniform on 5 equally spaced nodes in [-3, 3]: 2 h^2 = 4.5
    assert est.cov[0, 0] == pytest.approx(4.5, rel=1e-12)


# ================================================================ MAP estimate
def gaussian_prior_filter(mean, cov, n=(41, 41)):
    filt, _ = toy_filter(True, n=n, lower=(-2.0, -2.0), upper=(2.0, 2.0))
    filt.reset(gaussian_on_nodes(filt.nodes, mean, cov, filt.shape_))
    return filt


def test_map_refinement_axis_aligned_gaussian():
    peak = np.array([0.337, -0.561])  # between nodes (spacing 0.1)
    filt = gaussian_prior_filter(peak, np.diag([0.09, 0.04]))
    est = filt.update(None)
    # log-density exactly quadratic: the parabola through three nodes finds the
    # peak up to rounding; 1 % of a cell is the stated requirement
    assert np.all(np.abs(est.map - peak) < 0.01 * filt.spacing_)
    np.testing.assert_allclose(est.map_node, [0.3, -0.6], atol=1e-12)


@pytest.mark.parametrize("rho", [0.5, -0.8])
def test_map_refinement_correlated_gaussian(rho):
    """The MAP of any Gaussian posterior is its mean (correlated coefficients are the rule:
    the foil's two-mode posterior has correlation ~ -0.8)."""
    peak = np.array([0.337, -0.561])
    s1, s2 = 0.3, 0.2
    cov = np.array([[s1**2, rho * s1 * s2], [rho * s1 * s2, s2**2]])
    filt = gaussian_prior_filter(peak, cov)
    est = filt.update(None)
    assert np.all(np.abs(est.map - peak) < 0.01 * filt.spacing_)


# ========================================================== real pressure model
SENSORS_DEG = [160.0, 170.0, 190.0, 200.0]


@pytest.fixture(scope="module")
def foil_model(foil, foil_library, foil_pod):
    speed, alpha, pod = foil_library.speed, foil_library.alpha, foil_pod
    layout = SensorLayout.from_angles(foil, SENSORS_DEG)
    noise = NoiseModel.from_fraction(0.1, 0.3, 4)
    model = PressureDifferences(pod, layout, 2, noise)
    k = int(np.flatnonzero(np.isclose(speed, 0.3) & np.isclose(np.degrees(alpha), 10.0))[0])
    return SimpleNamespace(pod=pod, layout=layout, model=model, truth=pod.coefficients_[k, :2].copy(),
                           noise=noise, foil=foil)


def test_filter_converges_to_truth(foil_model):
    fm = foil_model
    m, truth, noise = fm.model, fm.truth, fm.noise
    # Fisher information of one measurement at the truth: posterior cov ~ F^-1 / n
    jac = m.jacobian(truth)
    w = noise.whitener()
    cov1 = np.linalg.inv(jac.T @ w.T @ w @ jac)
    sd1 = np.sqrt(np.diag(cov1))
    # grid: +-5 sd of the 4-measurement posterior around the truth (the mirror
    # solution -Lambda of D(L) = D(-L) is far outside); 81 nodes keep the
    # spacing at half the 64-measurement sd
    half = 5 * sd1 / 2
    filt = GridBayesFilter(m, truth - half, truth + half, 81, Static(2))
    rng = np.random.default_rng(24)
    b = difference_matrix(4)
    results = {}
    for n in range(1, 65):
        z = m.predict(truth) + b @ noise.sample(np.zeros(4), rng)
        filt.predict(0.05)
        est = filt.update(z)
        if n in (4, 16, 64):
            results[n] = est
    for n, est in results.items():
        err = est.mean - truth
        maha = err @ np.linalg.solve(est.cov, err)
        # chi-square with 2 dof: 99.9 % quantile is 13.8
        assert maha < 13.8, (n, maha)
        # each coefficient within 4 posterior sd
        assert np.all(np.abs(err) < 4 * np.sqrt(np.diag(est.cov))), n
        # covariance ~ 1/n: the model is nearly linear over a posterior a few
        # per cent wide, so the Fisher prediction holds closely (measured within
        # 2.5 % for n = 4..64 with this seed); 10 % allowed
        np.testing.assert_allclose(np.diag(est.cov) * n, np.diag(cov1), rtol=0.10)
    # and it really shrinks: 16 times the data, ~16 times smaller variance
    ratio = np.trace(results[4].cov) / np.trace(results[64].cov)
    assert 16 / 1.5 < ratio < 16 * 1.5


def test_missing_sensor_equals_reduced_layout(foil_model):
    fm = foil_model
    rng = np.random.default_rng(25)
    p_noisy = fm.noise.sample(np.zeros(4), rng)
    z = fm.model.predict(fm.truth) + difference_matrix(4) @ p_noisy
    drop = 2
    pairs = pair_indices(4)
    touching = (pairs[:, 0] == drop) | (pairs[:, 1] == drop)
    z_nan = z.copy()
    z_nan[touching] = np.nan
    keep = [s for s in range(4) if s != drop]
    layout3 = SensorLayout.from_angles(fm.foil, np.array(SENSORS_DEG)[keep])
    noise3 = NoiseModel(fm.noise.sigma[keep])
    lo, hi = fm.truth - 0.5, fm.truth + 0.5
    for correlated in (True, False):
        model4 = PressureDifferences(fm.pod, fm.layout, 2, fm.noise, correlated=correlated)
        model3 = PressureDifferences(fm.pod, layout3, 2, noise3, correlated=correlated)
        f4 = GridBayesFilter(model4, lo, hi, 41, Static(2))
        f3 = GridBayesFilter(model3, lo, hi, 41, Static(2))
        e4 = f4.update(z_nan)
        e3 = f3.update(z[~touching])
        # same information, same posterior (rounding only)
        np.testing.assert_allclose(f4.posterior_, f3.posterior_, rtol=0, atol=1e-12 * f3.posterior_.max())
        np.testing.assert_allclose(e4.mean, e3.mean, atol=1e-12)
        # and it differs from using all four sensors
        full = GridBayesFilter(model4, lo, hi, 41, Static(2))
        full.update(z)
        assert np.max(np.abs(full.posterior_ - f3.posterior_)) > 1e-3 * f3.posterior_.max()


def test_single_missing_difference_is_rejected(foil_model):
    fm = foil_model
    filt = GridBayesFilter(fm.model, fm.truth - 0.5, fm.truth + 0.5, 11, Static(2))
    z = fm.model.predict(fm.truth)
    z[0] = np.nan  # pair 12 missing although sensors 1 and 2 report in other pairs
    with pytest.raises(ConfigError):
        filt.update(z)


# ================================================================ bad inputs
def test_filter_config_errors(foil_model):
    fm = foil_model
    m = fm.model
    lo, hi = np.array([0.0, -1.0]), np.array([1.0, 1.0])
    with pytest.raises(ConfigError):
        GridBayesFilter(m, np.array([0.0]), np.array([1.0]), 11, Static(2))  # wrong length
    with pytest.raises(ConfigError):
        GridBayesFilter(m, lo, np.array([1.0, -1.0]), 11, Static(2))  # upper == lower
    with pytest.raises(ConfigError):
        GridBayesFilter(m, hi, lo, 11, Static(2))  # upper < lower
    with pytest.raises(ConfigError):
        GridBayesFilter(m, lo, hi, 2, Static(2))
    with pytest.raises(ConfigError):
        GridBayesFilter(m, lo, hi, [11, 1], Static(2))
    with pytest.raises(ConfigError):
        PressureDifferences(fm.pod, fm.layout, 2, NoiseModel.absolute(1.0, 3))  # 3 sigmas, 4 sensors
    filt = GridBayesFilter(m, lo, hi, [11, 9], Static(2))
    assert filt.shape_ == (11, 9) and filt.nodes.shape == (99, 2)
    for bad in (np.zeros(5), np.zeros(7), np.zeros((2, 6))):
        with pytest.raises(ConfigError):
            filt.update(bad)
    with pytest.raises(ConfigError):
        filt.predict(-0.1)
    with pytest.raises(ConfigError):
        filt.reset(np.ones((9, 11)))
    with pytest.raises(ConfigError):
        filt.reset(-np.ones((11, 9)))
    with pytest.raises(ConfigError):
        filt.reset(np.zeros((11, 9)))
