"""POD of a small potential-flow snapshot library of the Joukowski foil.

Independent references: linear-algebra identities (orthonormality, the
Frobenius norm as the sum of squared singular values), the exact rank-2
structure of body-frame potential flow (shared/notes/physics.md), numpy's own
SVD of snapshot matrices assembled in the tests, the closed-form surface
velocity, and hand-computed percent errors.
"""

import numpy as np
import pytest

from lateralline.bodies import joukowski_foil
from lateralline.errors import ConfigError
from lateralline.flow import FieldGrid, generate_library, parameter_grid
from lateralline.flow.potential import surface_complex_velocity
from lateralline.pod import POD, percent_error, select_n_modes, thin_pod

EXTRA_PROBES_DEG = [163.0, 197.0]


@pytest.fixture(scope="module")
def foil():
    return joukowski_foil()


@pytest.fixture(scope="module")
def lib(foil):
    # coarse grid [-L, L] x [-L/2, L/2] (L = chord), 31 x 17 points; the full
    # thesis parameter grid M = 231 (Q 0.2..0.4 m/s, alpha -20..20 deg)
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, 31, 17)
    speed, alpha = parameter_grid()
    probes = np.radians(np.concatenate([np.arange(0.0, 360.0, 5.0), EXTRA_PROBES_DEG]))
    return generate_library(foil, grid, speed, alpha, probes)


@pytest.fixture(scope="module")
def comp(lib):
    return POD("components").fit(lib)


@pytest.fixture(scope="module")
def spd(lib):
    return POD("speed").fit(lib)


def uv_matrix(lib):
    """Snapshot vectors [u, v] assembled here, shape (M, 2P)."""
    return np.hstack([lib.u, lib.v])


def test_library_shape(lib):
    assert lib.n_snapshots == 231
    assert lib.u.shape == (231, lib.n_points) and lib.probe_u.shape == (231, 74)
    assert 0 < lib.n_points < 31 * 17  # the foil removes some grid points


# ------------------------------------------------------------ linear algebra
@pytest.mark.parametrize("which", ["comp", "spd"])
def test_modes_orthonormal(which, request):
    pod = request.getfixturevalue(which)
    g = pod.modes_.T @ pod.modes_
    # Householder SVD: orthonormal to a few ulps times the dimension
    np.testing.assert_allclose(g, np.eye(g.shape[0]), atol=1e-10)


def test_singular_values_carry_the_frobenius_norm(lib, comp, spd):
    # sum s_k^2 = ||X||_F^2 (rounding only)
    assert np.sum(comp.singular_values_**2) == pytest.approx(np.sum(uv_matrix(lib) ** 2), rel=1e-12)
    speed = np.hypot(lib.u, lib.v)
    assert np.sum(spd.singular_values_**2) == pytest.approx(np.sum(speed**2), rel=1e-12)
    assert np.all(np.diff(comp.singular_values_) <= 0)
    np.testing.assert_allclose(comp.energy_fraction_.sum(), 1.0, rtol=1e-14)


def test_singular_values_match_numpy_svd(lib, comp):
    s_ref = np.linalg.svd(uv_matrix(lib).T, compute_uv=False)
    # two non-trivial values: compare them relative to s_1
    np.testing.assert_allclose(comp.singular_values_[:2], s_ref[:2], rtol=1e-12)


def test_coefficients_are_projections(lib, comp):
    x = uv_matrix(lib)
    # coefficients (eq. 2.2) are projections onto the modes; rounding only
    np.testing.assert_allclose(comp.coefficients_[:, :2], x @ comp.modes_[:, :2], rtol=1e-12, atol=1e-10)
    np.testing.assert_allclose(comp.transform(x, 2), x @ comp.modes_[:, :2], rtol=1e-12, atol=1e-10)


# --------------------------------------------------- components: exact rank 2
def test_components_two_modes_exact(lib, comp):
    assert comp.energy_fraction_[2:].sum() < 1e-20  # (s3/s1)^2 ~ 1e-31 in double precision
    x = uv_matrix(lib)
    rec = comp.reconstruct(comp.transform(x, 2))
    rel = np.linalg.norm(rec - x, axis=1) / np.linalg.norm(x, axis=1)
    assert rel.max() < 1e-10  # rounding of a rank-2 reconstruction
    # one mode is not enough: a genuine two-dimensional span
    rel1 = np.linalg.norm(comp.reconstruct(comp.transform(x, 1)) - x, axis=1) / np.linalg.norm(x, axis=1)
    assert rel1.max() > 0.1


def test_components_coefficients_linear_in_free_stream(lib, comp):
    """c = K [Q cos a, Q sin a]: the field is linear in the free-stream components."""
    basis = np.column_stack([lib.speed * np.cos(lib.alpha), lib.speed * np.sin(lib.alpha)])
    c = comp.coefficients_[:, :2]
    k, *_ = np.linalg.lstsq(basis, c, rcond=None)
    # exact linear map up to rounding of O(100) coefficients
    assert np.max(np.abs(basis @ k - c)) < 1e-9 * np.max(np.abs(c))


def test_components_library_error_vanishes(lib, comp):
    assert comp.library_error(lib, 2).max() < 1e-9  # percent; rounding only


# ------------------------------------------------------------------- speed
def test_speed_library_error_decreases(lib, spd):
    ebar = np.array([spd.library_error(lib, k).mean() for k in range(1, 5)])
    # recorded on this 31 x 17 grid: about [13.8, 3.0, 0.67, 0.32] %; the thesis'
    # Table 3.1 quotes 2.57 % for one mode on an unstated grid (Ebar depends on
    # the grid because it divides by the local speed, see the physics notes)
    assert np.all(np.diff(ebar) < 0)
    assert 1.0 < ebar[0] < 25.0
    assert ebar[1] < 5.0


def test_library_error_matches_hand_computation(lib, spd):
    """Ebar of eq. 3.1 from numpy's SVD of the speed matrix, computed here."""
    speed = np.hypot(lib.u, lib.v)
    u_svd, _, _ = np.linalg.svd(speed.T, full_matrices=False)
    for k in (1, 2, 3):
        uk = u_svd[:, :k]
        est = (speed @ uk) @ uk.T
        # truth: no exact stagnation points on the grid, so no point is excluded
        ebar = 100.0 * np.mean(np.abs(np.abs(est) - speed) / speed, axis=1)
        np.testing.assert_allclose(spd.library_error(lib, k), ebar, rtol=1e-9, atol=1e-12)


# -------------------------------------------------- method of snapshots
@pytest.mark.parametrize("formulation", ["components", "speed"])
def test_method_of_snapshots_agrees_with_svd(lib, formulation):
    a = POD(formulation, method="svd").fit(lib)
    b = POD(formulation, method="snapshots").fit(lib)
    k = min(4, b.n_available)
    # the Gram matrix squares the condition number: leading values agree to
    # ~1e-14, a 1e-8 tolerance is comfortable
    np.testing.assert_allclose(b.singular_values_[:k], a.singular_values_[:k], rtol=1e-8)
    x = a.field_vectors(lib.u, lib.v)
    for n in range(1, k + 1):
        ra = a.reconstruct(a.transform(x, n))
        rb = b.reconstruct(b.transform(x, n))
        assert np.linalg.norm(ra - rb) / np.linalg.norm(x) < 1e-8
    # same modes up to sign (fixed by the sign convention): |cos| = 1
    np.testing.assert_allclose(np.abs(np.sum(a.modes_[:, :k] * b.modes_[:, :k], axis=0)), 1.0, atol=1e-8)


def test_thin_pod_snapshots_drops_null_space(lib):
    modes, s, right = thin_pod(uv_matrix(lib).T, method="snapshots")
    # the rank-2 components matrix keeps two modes (others below 1e-13 of s1^2)
    assert s.size == 2
    np.testing.assert_allclose(modes.T @ modes, np.eye(2), atol=1e-10)
    with pytest.raises(ConfigError):
        thin_pod(uv_matrix(lib).T, method="qr")


# --------------------------------------------------------- mean subtraction
@pytest.mark.parametrize("formulation", ["components", "speed"])
def test_subtract_mean(lib, formulation):
    pod = POD(formulation, subtract_mean=True).fit(lib)
    x = uv_matrix(lib) if formulation == "components" else np.hypot(lib.u, lib.v)
    xp = (np.hstack([lib.probe_u, lib.probe_v]) if formulation == "components"
          else np.hypot(lib.probe_u, lib.probe_v))
    np.testing.assert_allclose(pod.mean_, x.mean(axis=0), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(pod.probe_mean_, xp.mean(axis=0), rtol=1e-13, atol=1e-15)
    # centred coefficients average to zero (rounding of O(10) numbers)
    assert np.max(np.abs(pod.coefficients_[:, :3].mean(axis=0))) < 1e-10
    plain = POD(formulation).fit(lib)
    np.testing.assert_array_equal(plain.mean_, 0.0)


def test_subtract_mean_components_still_exact(lib):
    pod = POD("components", subtract_mean=True).fit(lib)
    x = uv_matrix(lib)
    rec = pod.reconstruct(pod.transform(x, 2))
    assert np.max(np.linalg.norm(rec - x, axis=1) / np.linalg.norm(x, axis=1)) < 1e-10


# ------------------------------------------------------------ probes
def test_modes_at_probes_reproduce_probe_velocities(lib, comp):
    rows = comp.modes_at(lib.probe_theta, 2)  # (S, 2, 3)
    assert rows.shape == (lib.probe_theta.size, 2, 3)
    lam = np.column_stack([np.ones(lib.n_snapshots), comp.coefficients_[:, :2]])  # (M, 3)
    u = lam @ rows[:, 0, :].T
    v = lam @ rows[:, 1, :].T
    scale = np.max(np.hypot(lib.probe_u, lib.probe_v))
    # exact for data in the span (rank-2 potential flow); rounding only
    assert np.max(np.abs(u - lib.probe_u)) < 1e-10 * scale
    assert np.max(np.abs(v - lib.probe_v)) < 1e-10 * scale


def test_modes_at_probes_matches_closed_form(lib, comp, foil):
    """Probe angles: model velocity = closed-form surface velocity (w = u - i v)."""
    theta = np.radians([160.0, 170.0, 190.0, 200.0, 0.0])
    rows = comp.modes_at(theta, 2)
    lam = np.column_stack([np.ones(lib.n_snapshots), comp.coefficients_[:, :2]])
    w_model = lam @ rows[:, 0, :].T - 1j * (lam @ rows[:, 1, :].T)
    w_exact = surface_complex_velocity(foil, theta, lib.speed, lib.alpha)
    assert np.max(np.abs(w_model - w_exact) / lib.speed[:, None]) < 1e-10


def test_modes_at_interpolated_angles(lib, comp, foil):
    theta = np.radians([2.5, 92.5, 167.5, 181.0, 250.0])  # none of them is a probe
    rows = comp.modes_at(theta, 2)
    lam = np.column_stack([np.ones(lib.n_snapshots), comp.coefficients_[:, :2]])
    w_model = lam @ rows[:, 0, :].T - 1j * (lam @ rows[:, 1, :].T)
    w_exact = surface_complex_velocity(foil, theta, lib.speed, lib.alpha)
    err = np.abs(w_model - w_exact) / lib.speed[:, None]
    # periodic cubic spline over 5-deg probes: error ~ h^4 |f''''| / 384; the
    # speed changes fastest round the leading edge (theta ~ 180 deg), where we
    # measured ~1e-3 Q; 5e-3 Q (0.5 % of the free stream) is the loose bound
    assert err.max() < 5e-3
    # interpolation is not a no-op: the angles differ from their neighbours' values
    w_neigh = surface_complex_velocity(foil, theta + np.radians(2.5), lib.speed, lib.alpha)
    assert np.max(np.abs(w_neigh - w_exact) / lib.speed[:, None]) > 10 * err.max()


def test_modes_at_speed_formulation_probes(lib, spd):
    rows = spd.modes_at(lib.probe_theta, 3)  # (S, 1, 4)
    assert rows.shape == (lib.probe_theta.size, 1, 4)
    # with all r modes the extension through the right singular vectors
    # reproduces every probe speed: s_k cancels between coefficient and
    # extended mode, leaving xp V V^T = xp (V square orthogonal, M < D);
    # rounding only, 1e-8 is loose
    speed = np.hypot(lib.probe_u, lib.probe_v)
    lam = np.column_stack([np.ones(lib.n_snapshots), spd.coefficients_])
    full = lam @ spd.modes_at(lib.probe_theta, spd.n_available)[:, 0, :].T
    assert np.max(np.abs(full - speed)) < 1e-8 * speed.max()


# ------------------------------------------------------------ percent error
def test_percent_error_by_hand():
    true = np.array([1.0, 2.0, 4.0])
    est = np.array([1.1, 1.8, 4.0])
    # |0.1|/1, |0.2|/2, 0 -> mean 0.2/3 -> 6.666...%
    assert percent_error(true, est) == pytest.approx(100 * 0.2 / 3, rel=1e-14)
    # exact stagnation point (zero true speed) is left out: mean of |1|/2 -> 50 %
    assert percent_error(np.array([0.0, 2.0]), np.array([5.0, 3.0])) == pytest.approx(50.0, rel=1e-14)
    batch = percent_error(np.array([[1.0, 1.0], [2.0, 4.0]]), np.array([[1.5, 1.0], [1.0, 5.0]]))
    np.testing.assert_allclose(batch, [25.0, 37.5], rtol=1e-14)


# ------------------------------------------------------------ select modes
def test_select_n_modes_energy(lib, comp, spd):
    # cumulative energy from numpy's singular values of the speed matrix
    s = np.linalg.svd(np.hypot(lib.u, lib.v).T, compute_uv=False)
    cum = np.cumsum(s**2) / np.sum(s**2)
    for k in (1, 2, 3, 4):
        target = 0.5 * (cum[k - 1] + (cum[k - 2] if k > 1 else 0.0))  # between k-1 and k
        assert select_n_modes(spd, lib, energy_target=target) == k
    s2 = np.linalg.svd(uv_matrix(lib).T, compute_uv=False)
    e1 = s2[0] ** 2 / np.sum(s2**2)
    assert select_n_modes(comp, lib, energy_target=0.99 * e1) == 1
    assert select_n_modes(comp, lib, energy_target=0.5 * (1 + e1)) == 2
    assert select_n_modes(comp, lib, energy_target=1.0) == 2  # rank 2: all energy in two modes


def test_select_n_modes_ebar(lib, spd):
    ebar = np.array([spd.library_error(lib, k).mean() for k in range(1, 6)])
    for k in (1, 2, 3, 4):
        target = ebar[k - 1] * 1.001  # just above the k-mode error, below the (k-1)-mode error
        assert target < (ebar[k - 2] if k > 1 else np.inf)
        assert select_n_modes(spd, lib, ebar_target=target) == k
    # unreachable target: the cap
    assert select_n_modes(spd, lib, ebar_target=1e-12, max_modes=5) == 5


# ------------------------------------------------------------ bad inputs
def test_config_errors(lib, comp):
    with pytest.raises(ConfigError):
        POD("pressure")
    with pytest.raises(ConfigError):
        POD("speed", method="eig")
    x = uv_matrix(lib)
    for bad in (0, -1, comp.n_available + 1):
        with pytest.raises(ConfigError):
            comp.transform(x, bad)
        with pytest.raises(ConfigError):
            comp.modes_at([0.1], bad)
    with pytest.raises(ConfigError):
        select_n_modes(comp, lib)
    with pytest.raises(ConfigError):
        select_n_modes(comp, lib, ebar_target=1.0, energy_target=0.9)
    for bad in (0.0, 1.5, -0.1):
        with pytest.raises(ConfigError):
            select_n_modes(comp, lib, energy_target=bad)
    with pytest.raises(ConfigError):
        select_n_modes(comp, lib, ebar_target=0.0)
    assert isinstance(ConfigError("x"), ValueError)
