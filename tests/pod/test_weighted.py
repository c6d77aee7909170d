"""Weighted, scattered and joint POD.

Independent references: the given Nek5000 modes and coefficients (orthonormal
under the mass weights; their coefficient covariance), numpy's SVD of the
square-root-weighted snapshot matrix assembled here, closed-form potential
flow and Bernoulli's pressure, exact reproduction of linear fields.
"""

import numpy as np
import pytest

from lateralline.bodies import joukowski_foil
from lateralline.constants import WATER_DENSITY
from lateralline.errors import ConfigError
from lateralline.flow import FieldGrid, SnapshotSet, generate_library, parameter_grid
from lateralline.flow.potential import surface_complex_velocity
from lateralline.flow.scattered import interpolate_scattered
from lateralline.pod import POD
from lateralline.sensors import NoiseModel, PressureDifferences, PressureTaps, SensorLayout, VelocityProbes

RNG = np.random.default_rng(3)


@pytest.fixture(scope="module")
def nek():
    """The Nek5000 wake's POD (tests that use it are marked ``requires("nek5000")``)."""
    from lateralline.studies.wake import load_nek5000, wake_snapshots

    data = load_nek5000()
    snaps = wake_snapshots(data, 2000, 150, 2)  # t = 200 ... 229.8 on the limit cycle
    pod = POD("components", subtract_mean=True, method="snapshots").fit(snaps)
    return data, snaps, pod


@pytest.mark.requires("nek5000")
def test_nek5000_modes_orthonormal_under_the_mass_weights(nek):
    data, snaps, pod = nek
    w = np.tile(data["mass_weights"], 2)
    g = pod.modes_[:, :8].T @ (w[:, None] * pod.modes_[:, :8])
    np.testing.assert_allclose(g, np.eye(8), atol=1e-9)


@pytest.mark.requires("nek5000")
def test_nek5000_energies_are_the_eigenvalues_of_the_coefficient_covariance(nek):
    data, snaps, pod = nek
    a = data["a"][2000 + 2 * np.arange(150)]
    lam = np.sort(np.linalg.eigvalsh(np.cov(a.T, bias=True)))[::-1]
    np.testing.assert_allclose(pod.singular_values_[:8] ** 2 / 150, lam[:8], rtol=1e-8, atol=1e-10 * lam[0])


@pytest.mark.requires("nek5000")
def test_nek5000_leading_subspace_contains_the_given_modes(nek):
    data, snaps, pod = nek
    w = np.sqrt(np.tile(data["mass_weights"], 2))
    ours = np.linalg.qr(pod.modes_[:, :8] * w[:, None])[0]
    given = data["modes_uv"][:8].reshape(8, -1).T * w[:, None]  # orthonormal in the weighted product
    cosines = np.linalg.svd(ours.T @ given, compute_uv=False)
    assert cosines.min() >= 0.999, cosines


def test_weighted_pod_equals_the_svd_of_the_root_weighted_matrix():
    z = RNG.uniform(-1, 1, 60) + 1j * RNG.uniform(-1, 1, 60)
    w = RNG.uniform(0.1, 2.0, 60)
    u, v = RNG.normal(size=(12, 60)), RNG.normal(size=(12, 60))
    pod = POD("components").fit(SnapshotSet(u=u, v=v, times=np.arange(12.0), field_points=z, weights=w))
    x = np.hstack([u, v]) * np.sqrt(np.tile(w, 2))
    s_ref = np.linalg.svd(x, compute_uv=False)
    np.testing.assert_allclose(pod.singular_values_, s_ref, rtol=1e-12)
    np.testing.assert_allclose(pod.coefficients_ @ pod.modes_.T, np.hstack([u, v]), atol=1e-12)  # exact reconstruction
    np.testing.assert_allclose(pod.transform(np.hstack([u, v]), pod.n_available), pod.coefficients_, atol=1e-12)


def test_joint_pod_predicts_bernoulli_wall_pressure_of_potential_flow():
    foil = joukowski_foil()
    speed, alpha = parameter_grid(alpha_step_deg=4.0, speed_step=0.05)
    ring = np.radians(np.arange(0.0, 360.0, 5.0))
    lib = generate_library(foil, FieldGrid(-0.2, 0.2, -0.1, 0.1, 21, 11), speed, alpha, ring)
    w = surface_complex_velocity(foil, ring, speed, alpha)
    p_wall = 0.5 * WATER_DENSITY * (speed[:, None] ** 2 - np.abs(w) ** 2)  # Bernoulli, closed form
    p_field = 0.5 * WATER_DENSITY * (speed[:, None] ** 2 - lib.u**2 - lib.v**2)
    joint = SnapshotSet(u=lib.u, v=lib.v, p=p_field, speed=speed, alpha=alpha, x=lib.x, y=lib.y, mask=lib.mask,
                        probe_theta=ring, probe_u=lib.probe_u, probe_v=lib.probe_v, probe_p=p_wall)
    pod = POD("joint").fit(joint)
    assert pod.n_available == 5  # (u, v) linear in 2 parameters, p quadratic: 2 + 3 dimensions
    taps = PressureTaps(pod, ring[[30, 34, 38]], 5, sigma=1.0)
    h, b = taps.affine()
    pairs = [(0, 1), (0, 2), (1, 2)]
    want = np.stack([p_wall[:, 30 + 4 * i] - p_wall[:, 30 + 4 * j] for i, j in pairs], axis=1)
    np.testing.assert_allclose(taps.predict(pod.coefficients_[:, :5]), want, atol=1e-8 * np.abs(want).max())
    absolute = PressureTaps(pod, ring[[30, 34, 38]], 5, sigma=1.0, reference="absolute")
    np.testing.assert_allclose(absolute.predict(pod.coefficients_[:, :5]), p_wall[:, [30, 34, 38]], atol=1e-8 * np.abs(p_wall).max())
    with pytest.raises(ConfigError, match="joint"):
        PressureDifferences(pod, SensorLayout.from_angles(foil, [160.0, 200.0]), 2, NoiseModel.absolute(1.0, 2))


def test_bernoulli_refused_on_no_slip_data():
    foil = joukowski_foil()
    lib = generate_library(foil, FieldGrid(-0.2, 0.2, -0.1, 0.1, 11, 7), [0.2, 0.3], [0.0, 0.1], np.radians([160.0, 200.0]))
    viscous = SnapshotSet(u=lib.u, v=lib.v, speed=lib.speed, alpha=lib.alpha, x=lib.x, y=lib.y, mask=lib.mask,
                          probe_theta=lib.probe_theta, probe_u=0 * lib.probe_u, probe_v=0 * lib.probe_v, attrs={"no_slip": True})
    pod = POD("components").fit(viscous)
    with pytest.raises(ConfigError, match="refused on no-slip .* velocity at the wall is zero"):
        PressureDifferences(pod, SensorLayout.from_angles(foil, [160.0, 200.0]), 2, NoiseModel.absolute(1.0, 2))


def test_scattered_interpolation_exact_for_linear_fields_and_error_stated():
    z = RNG.uniform(-1, 1, 3000) + 1j * RNG.uniform(-1, 1, 3000)
    f = lambda q: np.column_stack([2 * q.real - 3 * q.imag + 1, np.sin(3 * q.real) * np.cos(2 * q.imag)])  # noqa: E731
    targets = np.array([0.1 + 0.2j, -0.4 + 0.5j, 0.7 - 0.6j])
    vals, err = interpolate_scattered(z, f(z), targets)
    np.testing.assert_allclose(vals[:, 0], f(targets)[:, 0], atol=1e-12)
    true_err = np.abs(vals[:, 1] - f(targets)[:, 1])
    assert np.all(err[:, 1] > 0) and np.all(true_err < 10 * err[:, 1]) and np.all(err[:, 1] < 1e-2)
    exact, zero = interpolate_scattered(z, f(z), z[:2])
    assert np.array_equal(exact, f(z)[:2]) and not zero.any()


def test_velocity_probes_at_data_points_are_exact():
    z = RNG.uniform(-1, 1, 200) + 1j * RNG.uniform(-1, 1, 200)
    u, v = RNG.normal(size=(6, 200)), RNG.normal(size=(6, 200))
    pod = POD("components").fit(SnapshotSet(u=u, v=v, times=np.arange(6.0), field_points=z))
    probes = VelocityProbes(pod, z[[3, 50]], 6, sigma=0.1)
    got = probes.readings(pod.coefficients_)
    np.testing.assert_allclose(got, np.stack([u[:, 3], v[:, 3], u[:, 50], v[:, 50]], axis=1), atol=1e-12)
