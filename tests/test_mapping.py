"""Coefficient -> (alpha, Q) mappings, the posterior push-forward, and mapping files.

Independent references: the exact inverse of coefficients that are, like the
(u, v) POD coefficients of potential flow, linear in (Q cos alpha, Q sin alpha)
(alpha = atan2, Q = hypot); finite-difference Jacobians; Gaussian quantiles
from scipy.stats.
"""

import numpy as np
import pytest
from scipy.stats import norm

from lateralline.errors import ConfigError, ModelFileError
from lateralline.estimation.parameters import ParameterPosterior
from lateralline.geometry import joukowski_foil
from lateralline.mapping import InterpolationMapping, MLPMapping, load_mapping
from lateralline.pod import POD
from lateralline.snapshots import FieldGrid, generate_library, parameter_grid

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
    pp = ParameterPosterior(nodes, _Identity(), edges, np.linspace(0.2, 0.4, 41), credibility=0.9, spacing=[0.001, 0.001])
    s = pp.summarise(w)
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
    spread = ParameterPosterior(nodes, _Identity(), edges, [0.2, 0.4], credibility=0.5, spacing=[0.05, 0.1]).summarise(w)
    np.testing.assert_allclose(spread.alpha_interval, [-0.075, 0.075], atol=1e-9)
    inside = np.abs(0.5 * (edges[1:] + edges[:-1])) < 0.15
    np.testing.assert_allclose(spread.alpha_density[inside], 1 / 0.3, rtol=1e-9)
    np.testing.assert_allclose(spread.alpha_density[~inside], 0.0, atol=1e-9)
    point = ParameterPosterior(nodes, _Identity(), edges, [0.2, 0.4], credibility=0.5).summarise(w)
    assert point.alpha_median == pytest.approx(0.0, abs=1e-9)


def test_posterior_size_checked():
    pp = ParameterPosterior(np.zeros((10, 2)), _Identity(), [0, 1], [0, 1])
    with pytest.raises(ConfigError, match="10"):
        pp.summarise(np.ones(9) / 9)


# ------------------------------------------------------------------- files
@pytest.fixture(scope="module")
def foil_pods():
    body = joukowski_foil()
    speed, alpha = parameter_grid()
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, 25, 13)
    lib = generate_library(body, grid, speed, alpha, np.radians(np.arange(0.0, 360.0, 10.0)))
    return lib, POD("components").fit(lib), POD("speed").fit(lib)


@pytest.mark.parametrize("kind", ["mlp", "interpolation"])
def test_save_load_round_trip(tmp_path, foil_pods, kind):
    lib, comp, _ = foil_pods
    c = comp.coefficients_[:, :2]
    m = (MLPMapping(5, restarts=1) if kind == "mlp" else InterpolationMapping()).fit(c, lib.alpha, lib.speed)
    path = tmp_path / "m.nc"
    m.save(path, pod=comp)
    back = load_mapping(path, pod=comp)
    np.testing.assert_allclose(np.stack(back.predict(c)), np.stack(m.predict(c)), rtol=1e-12, atol=1e-15)
    assert not (tmp_path / "m.nc.part").exists()


def test_mapping_file_must_match_model(tmp_path, foil_pods):
    lib, comp, spd = foil_pods
    m = MLPMapping(3, restarts=1).fit(comp.coefficients_[:, :2], lib.alpha, lib.speed)
    path = tmp_path / "m.nc"
    m.save(path, pod=comp)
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
    m.save(path)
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
