"""The filters behind the one protocol, against independent references.

References: the closed-form Gaussian posterior of a linear problem (batch
information form, written out here), the dense grid filter on the same
linear problem, filterpy's UKF and EKF (test-only dependency, skipped if
missing), a plain full-grid point-mass update written here (the dense
filter before the windowing: the chapter-4 study must give the same MAP),
and the dense filter's Ē on the chapter-4 study over several seeds for the
approximate filters.  Stochastic tests use fixed seeds *and* tolerances
derived from the Monte Carlo error, tight enough that a planted bug (e.g.
the likelihood squared, or no roughening) fails them.
"""

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.errors import ConfigError
from lateralline.estimation import (
    ExtendedKalmanFilter,
    GridBayesFilter,
    KalmanFilter,
    MovingGridFilter,
    ParticleFilter,
    RandomWalk,
    Static,
    UnscentedKalmanFilter,
)
from lateralline.estimation.lattice import refine_peak
from lateralline.offline import build_model
from lateralline.sensors import NoiseModel, difference_matrix
from lateralline.studies.estimation import rotation_of, simulate_estimation


class AffineModel:
    """z = H Lambda + b, pairwise differences of 3 sensors (predict, jacobian, whitener: what the filters use)."""

    def __init__(self, h, b, sigma):
        self.h, self.b = np.asarray(h, float), np.asarray(b, float)
        self.noise = NoiseModel(np.asarray(sigma, float))
        self.n_modes, self.n_sensors, self.n_outputs = self.h.shape[1], 3, 3

    def predict(self, c):
        return np.asarray(c, float) @ self.h.T + self.b

    def jacobian(self, c):
        return self.h.copy()

    def whitener(self, available=None):
        return self.noise.whitener(None, True)


SIGMA = np.array([1.0, 1.5, 2.0])
H = 5.0 * np.array([[2.0, -1.0], [0.5, 3.0], [-1.0, 1.0]])
B = np.array([0.3, -0.2, 0.1])
LO, HI = np.array([-1.5, -2.0]), np.array([2.3, 1.4])


def batch_posterior(zs, prior_mean, prior_cov):
    """Static state, several measurements: information form with the differences' exact covariance."""
    bmat = difference_matrix(3)
    prec_z = np.linalg.pinv(bmat @ np.diag(SIGMA**2) @ bmat.T, rcond=1e-10)
    info = np.linalg.inv(prior_cov)
    vec = info @ prior_mean
    for z in zs:
        info = info + H.T @ prec_z @ H
        vec = vec + H.T @ prec_z @ (z - B)
    cov = np.linalg.inv(info)
    return cov @ vec, cov


def measurements(n, truth, seed):
    rng = np.random.default_rng(seed)
    return [H @ truth + B + difference_matrix(3) @ (SIGMA * rng.normal(size=3)) for _ in range(n)]


# ============================================================== Gaussian filters
@pytest.mark.parametrize("cls", [KalmanFilter, ExtendedKalmanFilter, UnscentedKalmanFilter])
def test_gaussian_filters_equal_the_closed_form_on_a_linear_problem(cls):
    model = AffineModel(H, B, SIGMA)
    filt = cls(model, LO, HI, Static(2))
    prior = (np.array([0.1, -0.2]), np.array([[0.5, 0.1], [0.1, 0.3]]))
    filt.reset(prior)
    zs = measurements(6, np.array([0.4, -0.3]), 1)
    for z in zs:
        filt.predict(0.1)
        est = filt.update(z)
    mean, cov = batch_posterior(zs, *prior)
    # linear-Gaussian: all three are exact (the UKF's sigma points integrate a linear map exactly); rounding only
    np.testing.assert_allclose(est.mean, mean, atol=1e-12)
    np.testing.assert_allclose(est.cov, cov, rtol=1e-9, atol=1e-15)
    assert est.dof == 2 and est.misfit >= 0


def test_kalman_filter_equals_the_dense_grid_with_a_random_walk():
    model = AffineModel(H, B, SIGMA)
    walk = RandomWalk(np.array([0.05, 0.08]))
    lo, hi = np.array([-1.0, -1.5]), np.array([1.5, 1.0])
    grid = GridBayesFilter(model, lo, hi, (301, 301), walk, support=0.0)
    kf = KalmanFilter(model, lo, hi, walk)
    m0, p0 = np.array([0.2, -0.1]), np.diag([0.02, 0.03])
    g = np.stack(np.meshgrid(*grid.axes_, indexing="ij"), -1)
    d = g - m0
    grid.reset(np.exp(-0.5 * np.einsum("...i,ij,...j->...", d, np.linalg.inv(p0), d)))
    kf.reset((m0, p0))
    for z in measurements(8, np.array([0.3, -0.2]), 2):
        grid.predict(0.2)
        kf.predict(0.2)
        eg, ek = grid.update(z), kf.update(z)
    # the grid (spacing 1/120 of a unit, > 7 nodes per posterior sd) holds the Gaussian to discretisation error
    sd = np.sqrt(np.diag(ek.cov))
    assert np.all(sd > 7 * grid.spacing_)
    np.testing.assert_allclose(eg.mean, ek.mean, atol=1e-3 * sd.min())
    np.testing.assert_allclose(eg.cov, ek.cov, rtol=2e-3)


def test_kalman_filter_refuses_a_quadratic_model(foil):
    with pytest.raises(ConfigError, match="linear in the coefficients"):
        KalmanFilter(foil.measurement, foil.filter_lower, foil.filter_upper, RandomWalk(foil.filter_diffusion))


@pytest.fixture(scope="module")
def foil():
    """The chapter-4 model (Joukowski, components, 2 modes) on a cheaper field grid and training."""
    sc = load_scenario("joukowski", ["field.nx=41", "field.ny=21", "mapping.restarts=1", "motion.duration_s=4"])
    return build_model(sc)


@pytest.mark.requires("filterpy")
def test_ukf_equals_filterpy(foil):
    import filterpy.kalman as filterpy
    model = foil.measurement
    w = model.whitener()
    o = model.n_modes
    walk = RandomWalk(foil.filter_diffusion)
    ours = UnscentedKalmanFilter(model, foil.filter_lower, foil.filter_upper, walk)
    points = filterpy.MerweScaledSigmaPoints(o, alpha=1.0, beta=2.0, kappa=1.0)
    ref = filterpy.UnscentedKalmanFilter(dim_x=o, dim_z=w.shape[0], dt=0.05, fx=lambda x, dt: x, hx=lambda x: w @ model.predict(x),
                                         points=points)
    ref.x, ref.P = ours.mean_.copy(), ours.cov_.copy()
    ref.Q, ref.R = walk.step(0.05).cov, np.eye(w.shape[0])
    truth = foil.library_coefficients[100]
    rng = np.random.default_rng(3)
    for _ in range(10):
        z = model.predict(truth) + difference_matrix(4) @ foil.noise.sample(np.zeros(4), rng)
        ours.predict(0.05)
        ours.update(z)
        ref.predict()
        ref.update(w @ z)
        np.testing.assert_allclose(ours.mean_, ref.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ours.cov_, ref.P, rtol=1e-7, atol=1e-10 * np.abs(ref.P).max())


@pytest.mark.requires("filterpy")
def test_ekf_equals_filterpy_and_iterations_help(foil):
    import filterpy.kalman as filterpy
    model = foil.measurement
    w = model.whitener()
    walk = RandomWalk(foil.filter_diffusion)
    ours = ExtendedKalmanFilter(model, foil.filter_lower, foil.filter_upper, walk, iterations=1)
    ref = filterpy.ExtendedKalmanFilter(dim_x=2, dim_z=w.shape[0])
    ref.x, ref.P, ref.Q, ref.R = ours.mean_.copy(), ours.cov_.copy(), walk.step(0.05).cov, np.eye(w.shape[0])
    truth = foil.library_coefficients[100]
    rng = np.random.default_rng(4)
    zs = [model.predict(truth) + difference_matrix(4) @ foil.noise.sample(np.zeros(4), rng) for _ in range(10)]
    for z in zs:
        ours.predict(0.05)
        ours.update(z)
        ref.predict()
        ref.update(w @ z, HJacobian=lambda x: w @ model.jacobian(x), Hx=lambda x: w @ model.predict(x))
        np.testing.assert_allclose(ours.mean_, ref.x, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ours.cov_, ref.P, rtol=1e-7, atol=1e-10 * np.abs(ref.P).max())


def test_gaussian_filters_keep_the_library_branch(foil):
    """D(L) = D(-L): a filter started on the mirror branch is reflected back to the library's side."""
    model = foil.measurement
    truth = foil.library_coefficients[100]
    np.testing.assert_allclose(model.predict(truth), model.predict(-truth), rtol=1e-12)
    filt = ExtendedKalmanFilter(model, foil.filter_lower, foil.filter_upper, RandomWalk(foil.filter_diffusion), branch=foil.branch)
    filt.reset((-truth * 1.02, np.diag((0.02 * np.abs(truth)) ** 2 + 1e-8)))
    est = filt.update(model.predict(truth))
    assert foil.branch @ est.mean > 0
    np.testing.assert_allclose(est.mean, truth, rtol=0.05)


# ============================================================== particle filter
def test_particle_filter_matches_the_closed_form_statistically():
    """Ten seeds: the PF's mean and covariance against the exact posterior, within Monte Carlo tolerances.

    With N = 3000 particles and an effective sample size above N / 4, the
    error of the mean in posterior sd is below ~2 / sqrt(N / 4) = 0.04 per
    seed in principle, but repeated resampling of a static state thins the cloud (measured: 0.003 to 0.03 per
    seed, mean 0.011); averaged over ten seeds the squared
    standardised error must stay below 0.04 (a planted factor 2 in the log-
    likelihood halves the covariance and moves the mean by ~0.3 sd; it fails
    both checks), and the covariance trace must agree to 15 %.
    """
    model = AffineModel(H, B, SIGMA)
    prior = (np.array([0.1, -0.2]), np.array([[0.5, 0.1], [0.1, 0.3]]))
    zs = measurements(5, np.array([0.4, -0.3]), 5)
    mean, cov = batch_posterior(zs, *prior)
    prec = np.linalg.inv(cov)
    errs, ratios = [], []
    for seed in range(10):
        rng = np.random.default_rng(seed)
        pf = ParticleFilter(model, LO, HI, Static(2), rng, n_particles=3000, roughening=0.0)
        pf.reset(rng.multivariate_normal(*prior, size=3000))
        for z in zs:
            pf.predict(0.1)
            est = pf.update(z)
        e = est.mean - mean
        errs.append(e @ prec @ e)
        ratios.append(np.trace(est.cov) / np.trace(cov))
        assert pf.resampled_ >= 1
    assert np.mean(errs) < 0.04, np.mean(errs)
    assert 0.85 < np.mean(ratios) < 1.15, np.mean(ratios)


def test_systematic_resampling_counts():
    from lateralline.estimation.particle import systematic_resample

    w = np.array([0.5, 0.25, 0.125, 0.125, 0.0])
    for seed in range(20):
        idx = systematic_resample(w, np.random.default_rng(seed))
        counts = np.bincount(idx, minlength=5)
        # each particle floor(N w) or ceil(N w) times: 2.5, 1.25, 0.625, 0.625, 0
        assert counts[0] in (2, 3) and counts[1] in (1, 2) and counts[2] in (0, 1) and counts[4] == 0 and counts.sum() == 5


def test_roughening_keeps_a_static_cloud_alive():
    """A static state with many updates: without roughening the cloud collapses to a few particles."""
    model = AffineModel(H, B, SIGMA)
    zs = measurements(40, np.array([0.4, -0.3]), 6)
    unique = {}
    for k in (0.0, 0.2):
        rng = np.random.default_rng(7)
        pf = ParticleFilter(model, LO, HI, Static(2), rng, n_particles=1000, roughening=k)
        for z in zs:
            pf.predict(0.1)
            pf.update(z)
        unique[k] = np.unique(pf.particles_, axis=0).shape[0]
    assert unique[0.0] < 100 < unique[0.2]


# ============================================================== moving point-mass grid
def test_moving_grid_equals_the_closed_form_on_a_linear_problem():
    model = AffineModel(H, B, SIGMA)
    walk = RandomWalk(np.array([0.05, 0.08]))
    kf = KalmanFilter(model, LO, HI, walk)
    mg = MovingGridFilter(model, LO, HI, walk, n_points=41, init_points=301)
    zs = measurements(8, np.array([0.4, -0.3]), 8)
    kf.reset((np.array([0.4, -0.3]), np.eye(2) * 1e4))  # effectively flat over the bounds for the first update
    mg.update(zs[0])
    kf.update(zs[0])
    for z in zs[1:]:
        mg.predict(0.2)
        kf.predict(0.2)
        em, ek = mg.update(z), kf.update(z)
    sd = np.sqrt(np.diag(ek.cov))
    # 41 nodes over +-5 sd (0.25 sd apart): the multilinear interpolation onto each new lattice (Stone Soup's
    # too) errs by ~(0.25 sd)^2 / 8 of the curvature per step, measured 1.5 % of a standard deviation in the
    # mean after 8 steps; 3 % allowed (a wrong transition or likelihood is off by tens of per cent)
    np.testing.assert_allclose(em.mean, ek.mean, atol=0.03 * sd.min())
    np.testing.assert_allclose(em.cov, ek.cov, rtol=0.05)
    np.testing.assert_allclose(em.map, ek.mean, atol=0.04 * sd.min())


@pytest.mark.requires("stonesoup")
def test_moving_grid_equals_stone_soup():
    from datetime import datetime, timedelta

    from stonesoup.functions import grid_creation
    from stonesoup.models.measurement.linear import LinearGaussian
    from stonesoup.models.transition.linear import CombinedLinearGaussianTransitionModel
    from stonesoup.models.transition.linear import RandomWalk as SSRandomWalk
    from stonesoup.predictor.pointmass import PointMassPredictor
    from stonesoup.types.detection import Detection
    from stonesoup.types.hypothesis import SingleHypothesis
    from stonesoup.types.state import PointMassState
    from stonesoup.updater.pointmass import PointMassUpdater

    model = AffineModel(H, np.zeros(3), SIGMA)
    w = model.whitener()
    q = np.array([0.05, 0.08])
    dt, n, s = 0.2, 31, 4.0
    mean0, cov0 = np.array([0.3, -0.2]), np.array([[0.02, 0.005], [0.005, 0.03]])
    # ours: start from the Stone Soup prior's lattice (its eigenvector frame), then predict/update
    ours = MovingGridFilter(model, LO, HI, RandomWalk(q), n_points=n, init_points=n, sigma_factor=s)
    grid, delta, dims, centre, vecs = grid_creation(mean0.reshape(-1, 1), cov0, s, 2, np.array([n, n]))
    u = np.stack(np.meshgrid(*dims, indexing="ij"), -1).reshape(-1, 2)
    d = u @ vecs.T
    dens = np.exp(-0.5 * np.einsum("gi,ij,gj->g", d, np.linalg.inv(cov0), d))
    ours.centre_, ours.frame_ = mean0.copy(), vecs.copy()
    ours.dims_, ours.delta_ = [np.asarray(x) for x in dims], np.asarray(delta)
    ours._nodes = mean0 + d
    ours.weights_ = (dens / dens.sum()).reshape(n, n)
    t0 = datetime(2024, 1, 1)
    from stonesoup.types.array import StateVectors

    state = PointMassState(state_vector=StateVectors(grid), weight=dens / (dens.sum() * np.prod(delta)), grid_delta=np.asarray(delta), grid_dim=dims,
                           center=centre, eigVec=vecs, Npa=np.array([n, n]), timestamp=t0)
    trans = CombinedLinearGaussianTransitionModel([SSRandomWalk(q[0] ** 2), SSRandomWalk(q[1] ** 2)])
    meas = LinearGaussian(ndim_state=2, mapping=(0, 1), noise_covar=np.eye(w.shape[0]))
    meas.matrix = lambda **kw: w @ H
    predictor, updater = PointMassPredictor(trans, sFactor=s), PointMassUpdater(meas, sFactor=s)
    for k, z in enumerate(measurements(4, np.array([0.35, -0.25]), 9)):
        t = t0 + timedelta(seconds=dt * (k + 1))
        pred = predictor.predict(state, timestamp=t)
        state = updater.update(SingleHypothesis(pred, Detection(w @ z, timestamp=t, measurement_model=meas)))
        ours.predict(dt)
        est = ours.update(z)
        sd = np.sqrt(np.diag(state.covar()))
        # the same algorithm on differently oriented lattices (Stone Soup: eigenvectors of P + F^-1 C F^-T;
        # ours: the frame that also makes the noise diagonal) and kernels (sampled / exact-variance discrete
        # Gaussian): equal to the lattices' discretisation error, measured 0.4 % of a standard deviation
        np.testing.assert_allclose(est.mean, np.ravel(state.mean), atol=0.02 * sd.min())
        np.testing.assert_allclose(est.cov, state.covar(), rtol=0.03, atol=0.01 * sd.min() ** 2)


# ============================================================== dense grid: exactly today's numbers
def plain_point_mass(filt_shape, axes, pred_w, wz, prior):
    """Today's full-grid update, plainly: log prior (floored) + log-likelihood, normalised."""
    resid = pred_w - wz
    logpost = np.log(np.maximum(prior.ravel(), 1e-300)) - 0.5 * np.einsum("gr,gr->g", resid, resid)
    post = np.exp(logpost - logpost.max())
    return (post / post.sum()).reshape(filt_shape)


def _dense_map(post, axes, spacing):
    idx = np.unravel_index(np.argmax(post), post.shape)
    node = np.array([ax[i] for ax, i in zip(axes, idx)])
    return node, node + refine_peak(post, idx) * spacing


def test_windowed_dense_grid_gives_the_full_grid_map_on_the_chapter4_study(foil):
    """The windowed grid against a plain full-grid filter step by step, fed the study's measurements.

    On every sample: the same best node and MAP, the same posterior (to rounding: the windowed chi-square is
    expanded as |pw|^2 - 2 pw.zw + |zw|^2), the dense grid's mass outside the box below 1e-12, the filter's own
    bound on it below 1e-13, the misfit the smallest chi-square over the whole grid.
    """
    sc = foil.scenario
    m = sc.motion
    run = simulate_estimation(foil, rotation_of(sc), speed=m.speed_m_s, duration=m.duration_s, sample_rate=m.sample_rate_hz,
                              rng=np.random.default_rng(0))
    fast = foil.make_filter()
    walk = RandomWalk(foil.filter_diffusion)
    w = foil.measurement.whitener()
    pred_w = foil.measurement.predict(fast.nodes) @ w.T
    post = np.full(fast.shape_, 1.0 / fast.size_)
    smallest, outside = [], []
    for k, z in enumerate(run.measurements):
        if k:
            fast.predict(0.05)
            post = walk.propagate(post, fast.spacing_, 0.05)
            post /= post.sum()
        est = fast.update(z)
        post = plain_point_mass(fast.shape_, fast.axes_, pred_w, w @ z, post)
        node, map_ = _dense_map(post, fast.axes_, fast.spacing_)
        np.testing.assert_array_equal(est.map_node, node)
        np.testing.assert_allclose(est.map, map_, rtol=1e-9, atol=1e-12 * np.abs(map_).max())
        np.testing.assert_allclose(est.map, run.coeff_map[k], rtol=1e-12)  # the study's own filter: the same numbers
        np.testing.assert_allclose(fast.posterior_, post, rtol=0, atol=1e-12 * post.max())
        inside = np.zeros(fast.shape_, bool)
        inside[fast.box_] = True
        outside.append(post[~inside].sum())
        assert fast.outside_bound_ < 1e-13
        chi2 = np.einsum("gr,gr->g", pred_w - w @ z, pred_w - w @ z).min()
        assert est.misfit == pytest.approx(chi2, rel=1e-9)
        smallest.append(np.prod([b.stop - b.start for b in fast.box_]) / fast.size_)
    assert max(outside) < 1e-12
    # and it was worth it: after the first sample the box is a small part of the grid
    assert np.median(smallest) < 0.2


def test_windowed_grid_after_a_jump_of_the_flow(foil):
    """The flow jumps to a library condition far from the posterior: the bound sees it (a whole-grid update).

    The dense grid's posterior then travels to the new condition through its own tail, far below 1e-30 of
    its maximum: with ``support = 1e-200`` the windowed grid keeps enough of it to give the dense grid's MAP
    on every sample; the default 1e-30 lags behind it for a while (docs/performance.md gives the numbers).
    """
    from lateralline.estimation import GridBayesFilter

    sc = foil.scenario
    m = sc.motion
    run = simulate_estimation(foil, rotation_of(sc), speed=m.speed_m_s, duration=2.0, sample_rate=m.sample_rate_hz,
                              rng=np.random.default_rng(0))
    far = foil.measurement.predict(foil.library_coefficients[0])  # the library's first condition, far from the run's
    rng = np.random.default_rng(1)
    zs = list(run.measurements) + [far + foil.measurement.observe(foil.noise.sample(np.zeros(foil.n_sensors), rng))
                                   for _ in range(40)]
    grids = [GridBayesFilter(foil.measurement, foil.filter_lower, foil.filter_upper, foil.filter_points,
                             RandomWalk(foil.filter_diffusion), support=s) for s in (0.0, 1e-200, 1e-30)]
    for k, z in enumerate(zs):
        full = grids[2].full_updates_
        if k:
            for g in grids:
                g.predict(0.05)
        dense, deep, default = (g.update(z) for g in grids)
        np.testing.assert_allclose(deep.map, dense.map, rtol=1e-9, atol=1e-12)
        if k == len(run.measurements):
            assert grids[2].full_updates_ == full + 1
    assert [(b.start, b.stop) for b in grids[0].box_] == [(0, n) for n in grids[0].shape_]  # support 0: the whole grid


# ============================================================== the chapter-4 study with every filter
@pytest.mark.parametrize("kind", ["moving_grid", "particle", "ukf", "ekf"])
def test_approximate_filters_reproduce_the_dense_ebar(foil, kind):
    """Median Ē over t >= 1 s, five seeds: within 15 % of the dense grid's mean (their spread across seeds is ~10 %)."""
    from dataclasses import replace

    sc = foil.scenario
    m = sc.motion
    res = {}
    for k_name in ("grid", kind):
        model = replace(foil, scenario=replace(sc, filter=replace(sc.filter, kind=k_name, particles=1000)))
        med = []
        for seed in range(5):
            run = simulate_estimation(model, rotation_of(sc), speed=m.speed_m_s, duration=m.duration_s, sample_rate=m.sample_rate_hz,
                                      rng=np.random.default_rng(seed), field_times=())
            med.append(run.median_ebar(1.0))
        res[k_name] = np.array(med)
    assert np.mean(res[kind]) == pytest.approx(np.mean(res["grid"]), rel=0.15), res
    assert np.all(res[kind] < 3 * res["grid"]), res
