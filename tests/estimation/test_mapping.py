"""Coefficient -> (alpha, Q) mappings, the posterior push-forward, and mapping files.

Independent references: the exact inverse of coefficients that are, like the
(u, v) POD coefficients of potential flow, linear in (Q cos alpha, Q sin alpha)
(alpha = atan2, Q = hypot); finite-difference Jacobians; Gaussian quantiles
from scipy.stats.
"""

import numpy as np
import pytest
from scipy.stats import norm

from lateralline.bodies import joukowski_foil
from lateralline.errors import ConfigError, ModelFileError
from lateralline.estimation import InterpolationMapping, MLPMapping, PosteriorPoints
from lateralline.estimation.parameters import ParameterPosterior
from lateralline.flow import FieldGrid, generate_library, parameter_grid
from lateralline.io import load_mapping, save_mapping
from lateralline.pod import POD

ROT = np.array([[0.8, -0.3], [0.25, 1.1]])  # an arbitrary invertible linear map, like the POD's


def linear_coefficients(speed, alpha):
    """c = ROT @ (Q cos a, Q sin a): the structure of the 2-mode components POD."""
    return np.stack([speed * np.cos(alpha), speed * np.sin(alpha)], axis=-1) @ ROT.T


def exact_inverse(c):
    x = c @ np.linalg.inv(ROT).T
    return np.arctan2(x[..., 1], x[..., 0]), np.hypot(x[..., 0], x[..., 1])


@pytest.fixture(scope="module")
def library_params():
    return parameter_grid()  # thesis grid: Q 0.2..0.4 step 0.02, alpha -20..20 deg step 2 (231)


@pytest.fixture(scope="module")
def off_grid():
    rng = np.random.default_rng(7)
    q = rng.uniform(0.2, 0.4, 300)
    a = np.radians(rng.uniform(-20, 20, 300))
    return q, a


@pytest.fixture(scope="module")
def mlp10(library_params):
    q, a = library_params
    return MLPMapping(10, restarts=3).fit(linear_coefficients(q, a), a, q)


def test_mlp_generalises_between_library_nodes(mlp10, off_grid):
    q, a = off_grid
    a_hat, q_hat = mlp10.predict(linear_coefficients(q, a))
    a_ref, q_ref = exact_inverse(linear_coefficients(q, a))
    np.testing.assert_allclose(a_ref, a, atol=1e-12)  # the reference itself
    assert np.degrees(np.sqrt(np.mean((a_hat - a) ** 2))) < 0.05
    assert np.sqrt(np.mean((q_hat - q) ** 2)) < 5e-4


def test_hidden_units_help(library_params, off_grid):
    q, a = library_params
    qo, ao = off_grid
    errs = []
    for h in (2, 10):
        m = MLPMapping(h, restarts=2).fit(linear_coefficients(q, a), a, q)
        errs.append(np.sqrt(np.mean((m.predict(linear_coefficients(qo, ao))[0] - ao) ** 2)))
    assert errs[1] < 0.1 * errs[0]


def test_split_is_a_partition(mlp10):
    s = mlp10.split_
    allidx = np.concatenate([s["train"], s["validation"], s["test"]])
    assert np.array_equal(np.sort(allidx), np.arange(231))
    assert s["validation"].size == round(0.15 * 231) and s["test"].size == round(0.15 * 231)
    assert 1 <= mlp10.epochs_ <= mlp10.max_epochs


def test_more_restarts_never_worse(library_params):
    q, a = library_params
    c = linear_coefficients(q, a)
    one = MLPMapping(3, restarts=1, seed=4).fit(c, a, q)
    four = MLPMapping(3, restarts=4, seed=4).fit(c, a, q)
    assert four.errors_["validation"]["alpha_deg"] <= one.errors_["validation"]["alpha_deg"] * (1 + 1e-9)


def test_network_jacobian_against_finite_differences(library_params):
    q, a = library_params
    m = MLPMapping(4)
    rng = np.random.default_rng(0)
    x = rng.normal(size=(15, 3))
    y = rng.normal(size=(15, 2))
    theta = m._initial(rng, 3)
    jac = m._jacobian(theta, x, y)
    h = 1e-6
    num = np.stack([(m._residuals(theta + h * e, x, y) - m._residuals(theta - h * e, x, y)) / (2 * h) for e in np.eye(theta.size)], axis=1)
    np.testing.assert_allclose(jac, num, atol=1e-8)


def test_interpolation_inverts_exactly(library_params, off_grid):
    q, a = library_params
    m = InterpolationMapping().fit(linear_coefficients(q, a), a, q)
    qo, ao = off_grid
    a_hat, q_hat = m.predict(linear_coefficients(qo, ao))
    # bicubic splines of Q cos a, Q sin a on a 2-deg grid: error far below the network's
    assert np.abs(np.degrees(a_hat - ao)).max() < 1e-4
    assert np.abs(q_hat - qo).max() < 1e-6


def test_interpolation_projects_onto_a_surface_in_more_dimensions(library_params, off_grid):
    # four coefficients on a 2-D surface (like 4 speed modes): the nearest surface point is the truth
    def four(qq, aa):
        return np.concatenate([linear_coefficients(qq, aa), np.stack([qq**2, qq * aa**2], -1)], axis=-1)

    q, a = library_params
    m = InterpolationMapping().fit(four(q, a), a, q)
    qo, ao = off_grid
    a_hat, q_hat = m.predict(four(qo, ao))
    assert np.abs(np.degrees(a_hat - ao)).max() < 1e-3
    assert np.abs(q_hat - qo).max() < 1e-5


def test_interpolation_needs_a_regular_grid(library_params):
    q, a = library_params
    with pytest.raises(ConfigError, match="regular"):
        InterpolationMapping().fit(linear_coefficients(q[:-1], a[:-1]), a[:-1], q[:-1])


def test_query_shape_checked(mlp10):
    with pytest.raises(ConfigError, match="expects 2 coefficients"):
        mlp10.predict(np.zeros((4, 3)))
    a, q = mlp10.predict(np.zeros((3, 5, 2)) + [0.25, 0.0])
    assert a.shape == (3, 5) and q.shape == (3, 5)


def test_bad_network_settings():
    with pytest.raises(ConfigError, match="hidden"):
        MLPMapping(0)
    with pytest.raises(ConfigError, match="fractions"):
        MLPMapping(5, validation_fraction=0.5, test_fraction=0.45)
    with pytest.raises(TypeError):
        MLPMapping(5, learning_rate=0.1)


# ------------------------------------------------------------- posterior push
class _Identity:
    """alpha = c[1], Q = c[0]."""

    def predict(self, c):
        c = np.asarray(c)
        return c[..., 1], c[..., 0]


def test_gaussian_posterior_marginals_and_interval():
    ax0 = np.linspace(0.2, 0.4, 201)
    ax1 = np.linspace(-0.2, 0.2, 401)
    g0, g1 = np.meshgrid(ax0, ax1, indexing="ij")
    nodes = np.stack([g0.ravel(), g1.ravel()], 1)
    mu, sd = 0.031, 0.02
    w = np.exp(-0.5 * ((g1 - mu) / sd) ** 2) * np.exp(-0.5 * ((g0 - 0.3) / 0.01) ** 2)
    w /= w.sum()
    edges = np.linspace(-0.2, 0.2, 81)
    pp = ParameterPosterior(_Identity(), edges, np.linspace(0.2, 0.4, 41), credibility=0.9)
    s = pp.summarise(PosteriorPoints(nodes, w.ravel(), np.diag([0.0005, 0.0005])))
    assert np.sum(s.alpha_density * np.diff(edges)) == pytest.approx(1.0, abs=1e-9)
    centres = 0.5 * (edges[1:] + edges[:-1])
    np.testing.assert_allclose(s.alpha_density, norm.pdf(centres, mu, sd), atol=0.02 * norm.pdf(0, 0, sd))
    np.testing.assert_allclose(s.alpha_interval, norm.ppf([0.05, 0.95], mu, sd), atol=2e-4)
    assert s.alpha_median == pytest.approx(mu, abs=2e-4)
    np.testing.assert_allclose(s.speed_interval, norm.ppf([0.05, 0.95], 0.3, 0.01), atol=1e-4)


def test_point_masses_and_cell_spreading():
    # three nodes 0.1 apart along c2; as point masses the median is the middle node, the interval the outer ones;
    # spread over their cells (width 0.1) the distribution is uniform on [-0.15, 0.15]
    nodes = np.array([[0.3, -0.1], [0.3, 0.0], [0.3, 0.1]])
    w = np.ones(3) / 3
    edges = np.linspace(-0.3, 0.3, 61)
    spread = ParameterPosterior(_Identity(), edges, [0.2, 0.4], credibility=0.5).summarise(PosteriorPoints(nodes, w, np.diag([0.025, 0.05])))
    np.testing.assert_allclose(spread.alpha_interval, [-0.075, 0.075], atol=1e-9)
    inside = np.abs(0.5 * (edges[1:] + edges[:-1])) < 0.15
    np.testing.assert_allclose(spread.alpha_density[inside], 1 / 0.3, rtol=1e-9)
    np.testing.assert_allclose(spread.alpha_density[~inside], 0.0, atol=1e-9)
    point = ParameterPosterior(_Identity(), edges, [0.2, 0.4], credibility=0.5).summarise(PosteriorPoints(nodes, w))
    assert point.alpha_median == pytest.approx(0.0, abs=1e-9)


def test_box_mixture_with_mostly_zero_weights_against_its_closed_form():
    # a grid posterior is exact zeros outside a small box: the CDF then sums the weighted span only; it must be the
    # mixture of uniform densities, sum_i w_i clip((x - lo_i) / (hi_i - lo_i), 0, 1), and bit-identical to the sum
    # over every event (the same additions in the same order)
    from lateralline.estimation.parameters import _BoxMixture

    rng = np.random.default_rng(3)
    n = 4000
    centre, half = rng.normal(0.0, 1.0, n), rng.uniform(0.01, 0.3, n)
    mix = _BoxMixture(centre, half)
    lo, hi = mix.x[mix._first], mix.x[mix._last]  # the box ends as the mixture sorted them
    cases = {"sparse": np.where(rng.random(n) < 0.02, rng.random(n), 0.0), "one point": np.eye(n)[17], "dense": rng.random(n)}
    cases["first and last events"] = np.zeros(n)
    cases["first and last events"][[int(np.argmin(centre - half)), int(np.argmax(centre + half))]] = 1.0
    for name, w in cases.items():
        cdf = mix.cdf(w)
        expected = np.clip((mix.x[:, None] - lo) / (hi - lo), 0.0, 1.0) @ w / w.sum()
        np.testing.assert_allclose(cdf, expected, atol=1e-12, err_msg=name)
        assert np.array_equal(cdf.view(np.int64), mix._full(w).view(np.int64)), name
    sparse = cases["sparse"]
    assert mix._span(sparse, np.flatnonzero(sparse)) is not None and mix._span(-sparse, np.flatnonzero(sparse)) is None  # negative: full sums


def test_posterior_size_checked():
    pp = ParameterPosterior(_Identity(), [0, 1], [0, 1])
    with pytest.raises(ConfigError, match="10"):
        pp.summarise(PosteriorPoints(np.zeros((10, 2)), np.ones(9) / 9))


# ------------------------------------------------------------------- files
@pytest.fixture(scope="module")
def foil_pods(foil_library, foil_pod):
    return foil_library, foil_pod, POD("speed").fit(foil_library)


@pytest.mark.parametrize("kind", ["mlp", "interpolation"])
def test_save_load_round_trip(tmp_path, foil_pods, kind):
    lib, comp, _ = foil_pods
    c = comp.coefficients_[:, :2]
    m = (MLPMapping(5, restarts=1) if kind == "mlp" else InterpolationMapping()).fit(c, lib.alpha, lib.speed)
    path = tmp_path / "m.nc"
    save_mapping(m, path, pod=comp)
    back = load_mapping(path, pod=comp)
    np.testing.assert_allclose(np.stack(back.predict(c)), np.stack(m.predict(c)), rtol=1e-12, atol=1e-15)
    assert not (tmp_path / "m.nc.part").exists()


def test_mapping_file_must_match_model(tmp_path, foil_pods):
    lib, comp, spd = foil_pods
    m = MLPMapping(3, restarts=1).fit(comp.coefficients_[:, :2], lib.alpha, lib.speed)
    path = tmp_path / "m.nc"
    save_mapping(m, path, pod=comp)
    with pytest.raises(ModelFileError, match="'speed'|speed"):
        load_mapping(path, pod=spd)
    other = POD("components").fit(generate_library(
        joukowski_foil(chord=0.25, thickness=0.05), FieldGrid(-0.25, 0.25, -0.12, 0.12, 25, 13), lib.speed, lib.alpha,
        np.radians(np.arange(0.0, 360.0, 10.0))))
    with pytest.raises(ModelFileError, match="different POD"):
        load_mapping(path, pod=other)


def test_bad_mapping_files(tmp_path, foil_pods):
    lib, comp, _ = foil_pods
    m = MLPMapping(3, restarts=1).fit(comp.coefficients_[:, :2], lib.alpha, lib.speed)
    path = tmp_path / "m.nc"
    save_mapping(m, path)
    data = path.read_bytes()
    (tmp_path / "cut.nc").write_bytes(data[: len(data) // 2])
    with pytest.raises(ModelFileError, match="cannot read"):
        load_mapping(tmp_path / "cut.nc")
    with pytest.raises(ModelFileError, match="does not record"):
        load_mapping(path, pod=comp)
    import xarray as xr

    xr.Dataset({"x": ("n", np.arange(3.0))}).to_netcdf(tmp_path / "other.nc", engine="h5netcdf")
    with pytest.raises(ModelFileError, match="not a lateralline mapping"):
        load_mapping(tmp_path / "other.nc")


# ---------------------------------------------------- added by the mutation review
def test_mlp_weights_act_on_minmax_scaled_data(mlp10, library_params, off_grid):
    # documented: weights_ act on data scaled column-wise from [min, max] to [-1, 1] (MATLAB's mapminmax)
    q, a = library_params
    c = linear_coefficients(q, a)
    np.testing.assert_allclose(mlp10.input_range_, [c.min(axis=0), c.max(axis=0)], rtol=1e-15)
    np.testing.assert_allclose(mlp10.output_range_, [[a.min(), q.min()], [a.max(), q.max()]], rtol=1e-15)
    qo, ao = off_grid
    co = linear_coefficients(qo, ao)
    lo, hi = mlp10.input_range_
    w = mlp10.weights_
    ys = np.tanh((2.0 * (co - lo) / (hi - lo) - 1.0) @ w["W1"].T + w["b1"]) @ w["W2"].T + w["b2"]
    olo, ohi = mlp10.output_range_
    y = (ys + 1.0) / 2.0 * (ohi - olo) + olo
    a_hat, q_hat = mlp10.predict(co)
    np.testing.assert_allclose(a_hat, y[:, 0], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(q_hat, y[:, 1], rtol=1e-12, atol=1e-14)


def test_early_stopping_keeps_the_epoch_of_lowest_validation_error(monkeypatch):
    # noisy targets and a large network overfit: the validation error rises after a few epochs.  One
    # uninterrupted least_squares(method="lm") run per restart; an epoch is an evaluation that lowers the
    # training cost below its best so far (an accepted LM step).  Record every evaluated weight vector.
    import lateralline.estimation.mlp as lm

    evaluated = []
    real = lm.least_squares

    def spy(fun, x0, **kw):
        def recording(th, *args):
            evaluated.append(np.array(th, copy=True))
            return fun(th, *args)

        return real(recording, x0, **kw)

    monkeypatch.setattr(lm, "least_squares", spy)
    rng = np.random.default_rng(1)
    n = 150
    q = rng.uniform(0.2, 0.4, n)
    a = np.radians(rng.uniform(-20, 20, n))
    c = linear_coefficients(q, a)
    a_noisy = a + np.radians(2.0) * rng.standard_normal(n)
    q_noisy = q + 0.01 * rng.standard_normal(n)
    patience = 4
    m = MLPMapping(20, restarts=1, patience=patience, max_epochs=200, seed=3).fit(c, a_noisy, q_noisy)
    # scaled data by hand (mapminmax over all samples) and the network output of every evaluation
    y = np.stack([a_noisy, q_noisy], axis=1)
    ylo, yhi = y.min(axis=0), y.max(axis=0)
    xs = 2.0 * (c - c.min(axis=0)) / (c.max(axis=0) - c.min(axis=0)) - 1.0
    ys = 2.0 * (y - ylo) / (yhi - ylo) - 1.0
    outs = [m._forward(theta, xs)[0] for theta in evaluated]
    val, train = m.split_["validation"], m.split_["train"]
    train_cost = np.array([np.sum((o[train] - ys[train]) ** 2) for o in outs])
    accepted = [k for k in range(len(outs)) if train_cost[k] < np.min(train_cost[:k], initial=np.inf) * (1 - 1e-12)]
    val_mse = np.array([np.mean((outs[k][val] - ys[val]) ** 2) for k in accepted])
    train_mse = train_cost[accepted] / (2 * train.size)
    best = int(np.argmin(val_mse))
    # the test is only meaningful if overfitting happened and training alone would pick another epoch
    assert val_mse[-1] > val_mse[best] * 1.01 and np.argmin(train_mse) != best
    assert m.epochs_ == best + 1
    assert len(accepted) == m.epochs_ + patience  # stopped after `patience` epochs without improvement
    a_hat, q_hat = m.predict(c)
    kept = (outs[accepted[best]] + 1.0) / 2.0 * (yhi - ylo) + ylo
    np.testing.assert_allclose(a_hat, kept[:, 0], rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(q_hat, kept[:, 1], rtol=1e-10, atol=1e-13)


def test_interpolation_gauss_newton_converges_quadratically(library_params, off_grid):
    # from the nearest node (<= 1 deg, 0.01 m/s away) Newton on the smooth bicubic surface reaches the
    # spline's own accuracy (~1e-7 deg) in three steps: errors ~4e-2 deg, ~1e-5 deg, ~1e-7 deg
    q, a = library_params
    qo, ao = off_grid
    m = InterpolationMapping(iterations=3).fit(linear_coefficients(q, a), a, q)
    a_hat, q_hat = m.predict(linear_coefficients(qo, ao))
    assert np.abs(np.degrees(a_hat - ao)).max() < 1e-6
    assert np.abs(q_hat - qo).max() < 1e-7


def test_one_restart_trains_the_network_on_noiseless_data(library_params):
    # regression: when each epoch restarted MINPACK with 5 evaluations, seeds 0 and 2 froze at 0.24 and 0.08 deg
    q, a = library_params
    for seed in (0, 1, 2):
        m = MLPMapping(10, restarts=1, seed=seed).fit(linear_coefficients(q, a), a, q)
        assert m.errors_["validation"]["alpha_deg"] < 0.02, seed


def test_network_with_more_weights_than_training_residuals_is_a_config_error():
    q, a = np.meshgrid(np.linspace(0.2, 0.4, 5), np.radians(np.linspace(-20, 20, 6)), indexing="ij")
    q, a = q.ravel(), a.ravel()
    # 30 samples, 4 validation, 4 test: 22 x 2 = 44 residuals for 10 (2 + 3) + 2 = 52 weights
    with pytest.raises(ConfigError):
        MLPMapping(10).fit(linear_coefficients(q, a), a, q)


def test_speed_density_spreads_over_the_speed_image_of_each_cell():
    # a linear mapping alpha = c1 - 0.4 c0, Q = 0.3 + 0.5 c0 + 0.1 c1 and spacing h = (0.02, 0.1):
    # half-widths sum_j |d/dc_j| h_j / 2: alpha (0.4 * 0.02 + 0.1) / 2 = 0.054, Q (0.5 * 0.02 + 0.1 * 0.1) / 2 = 0.01.
    # Two nodes one cell apart along c0, weight 1/2 each: Q boxes [0.29, 0.31] and [0.30, 0.32], so the
    # density is 25, 50, 25 per m/s on the three 0.01 m/s pieces; alpha boxes centred on 0 and -0.008.
    class Linear:
        def predict(self, c):
            c = np.asarray(c)
            return c[..., 1] - 0.4 * c[..., 0], 0.3 + 0.5 * c[..., 0] + 0.1 * c[..., 1]

    nodes = np.array([[0.0, 0.0], [0.02, 0.0]])
    q_edges = np.linspace(0.28, 0.33, 11)
    s = ParameterPosterior(Linear(), np.linspace(-0.1, 0.1, 41), q_edges, credibility=0.6).summarise(
        PosteriorPoints(nodes, np.array([0.5, 0.5]), np.diag([0.01, 0.05])))
    np.testing.assert_allclose(s.speed_density, [0, 0, 25, 25, 50, 50, 25, 25, 0, 0], rtol=1e-9, atol=1e-9)
    assert s.speed_median == pytest.approx(0.305, abs=1e-12)
    # 20 % below 0.29 + 0.2 / 25 = 0.298, 20 % above 0.32 - 0.2 / 25 = 0.312
    np.testing.assert_allclose(s.speed_interval, [0.298, 0.312], atol=1e-12)
    # alpha: density 1 / 0.216 on [-0.062, -0.054] and [0.046, 0.054], 2 / 0.216 between; symmetric about -0.004
    assert s.alpha_median == pytest.approx(-0.004, abs=1e-12)
    np.testing.assert_allclose(s.alpha_interval, [-0.004 - 0.3 * 0.108, -0.004 + 0.3 * 0.108], atol=1e-12)


def test_mapping_file_refuses_a_flipped_or_rescaled_mode(tmp_path, foil_pods):
    import copy

    lib, comp, _ = foil_pods
    m = InterpolationMapping().fit(comp.coefficients_[:, :2], lib.alpha, lib.speed)
    path = tmp_path / "m.nc"
    save_mapping(m, path, pod=comp)
    # POD modes are defined up to sign; with mode 2 flipped the same flows get c2 -> -c2 and the mapping
    # would report about -alpha for a symmetric foil
    sign = np.ones(comp.n_available)
    sign[1] = -1.0
    flipped = copy.copy(comp)
    flipped.modes_, flipped.probe_modes_, flipped.coefficients_ = comp.modes_ * sign, comp.probe_modes_ * sign, comp.coefficients_ * sign
    a_flip, _ = m.predict(flipped.coefficients_[:, :2])
    assert np.abs(np.degrees(a_flip + lib.alpha)).max() < 0.5
    with pytest.raises(ModelFileError, match="different POD"):
        load_mapping(path, pod=flipped)
    # 2 % larger singular values (the same flows on a grid with 4 % more points): another model
    scaled = copy.copy(comp)
    scaled.singular_values_ = comp.singular_values_ * 1.02
    with pytest.raises(ModelFileError, match="different POD"):
        load_mapping(path, pod=scaled)
    same = copy.copy(comp)
    same.singular_values_ = comp.singular_values_ * (1 + 1e-9)  # round-off is the same model
    assert isinstance(load_mapping(path, pod=same), InterpolationMapping)


# ------------------------------------------------- the mapping study (lateralline.studies)
@pytest.fixture(scope="module")
def small_joukowski():
    from lateralline import load_scenario

    return load_scenario("joukowski", ["field.nx=25", "field.ny=13", "library.probe_step_deg=10", "mapping.compare_hidden=[2]",
                                       "mapping.hidden=2", "mapping.restarts=1", "mapping.test_points=50"])


def test_off_library_conditions_fill_the_library_box(small_joukowski):
    # the (u, v) POD coefficients of potential flow are linear in (Q cos a, Q sin a): fit that map on the
    # library, then the off-library coefficients must obey it at their own (Q, alpha)
    from lateralline.bodies import make_body
    from lateralline.offline import build_layout, build_library, build_pod
    from lateralline.studies import off_library_set

    sc = small_joukowski
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    snaps = build_library(sc, body, layout)
    pod = build_pod(sc, snaps)
    c, a, q = off_library_set(sc, pod, body, layout, 200, np.random.default_rng(1))
    assert c.shape == (200, 2)
    assert 0.2 <= q.min() < 0.21 and 0.39 < q.max() <= 0.4
    assert np.radians(-20) <= a.min() < np.radians(-18) and np.radians(18) < a.max() <= np.radians(20)
    lib_x = np.stack([snaps.speed * np.cos(snaps.alpha), snaps.speed * np.sin(snaps.alpha)], axis=1)
    rot, *_ = np.linalg.lstsq(lib_x, pod.coefficients_[:, :2], rcond=None)
    np.testing.assert_allclose(np.stack([q * np.cos(a), q * np.sin(a)], axis=1) @ rot, c, rtol=0, atol=1e-9 * np.abs(c).max())


def test_mapping_study_interpolation_reproduces_the_library_samples(small_joukowski):
    from lateralline.studies import run_mapping_study

    r = run_mapping_study(small_joukowski)
    assert set(r.errors) == {"mlp-2", "interpolation"}
    # the spline passes through every library node: zero error on each held-out split
    for split in ("train", "validation", "test"):
        assert r.errors["interpolation"][split]["alpha_deg"] < 1e-8
        assert r.errors["interpolation"][split]["speed_m_s"] < 1e-12
    assert r.errors["interpolation"]["off_library"]["alpha_deg"] < 1e-4
    assert r.mapping.kind == "mlp" and r.mapping.hidden == 2
