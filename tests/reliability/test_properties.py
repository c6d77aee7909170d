"""Property-based tests (hypothesis): no NaN out for finite in, invariances, bounds, and only domain errors for bad settings."""

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from lateralline import load_scenario
from lateralline.bodies import circle, joukowski_foil
from lateralline.errors import LateralLineError
from lateralline.estimation import Estimator, RandomWalk
from lateralline.estimation.health import StudentTResiduals
from lateralline.io.stream import read_samples
from lateralline.offline import build_model
from lateralline.pod import thin_pod
from lateralline.scenario import read_scenario
from lateralline.scenario.bounds import BOUNDS
from lateralline.sensors import NoiseModel, difference_matrix

FAST = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
NUMBERS = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**12, 10**12),
                    st.sampled_from([0, -1, 1e-9, 1e9, 1e300, -0.0]))
KEYS = sorted(k for k in BOUNDS if not isinstance(getattr(getattr(load_scenario("joukowski"), k[0]), k[1]), list))


@FAST
@given(st.lists(st.tuples(st.sampled_from(KEYS), NUMBERS), min_size=1, max_size=4))
def test_any_numeric_setting_is_accepted_in_bounds_or_refused_as_a_domain_error(changes):
    overrides = [f"{s}.{k}={v!r}" for (s, k), v in changes]
    try:
        sc = read_scenario("joukowski", overrides)
    except LateralLineError as exc:
        assert "\n" not in str(exc)
        return
    for (sec, key), bound in BOUNDS.items():
        value = getattr(getattr(sc, sec), key)
        for v in value if isinstance(value, list) else [value]:
            assert bound.holds(v), (sec, key, v)


@FAST
@given(st.floats(0.05, 1.0), st.floats(0.02, 0.4), st.lists(st.floats(0, 2 * np.pi, exclude_max=True), min_size=1, max_size=8))
def test_surface_points_map_back_to_their_angles(chord, ratio, angles):
    for body in (joukowski_foil(chord, ratio * chord * 0.5), circle(chord)):
        theta = np.array(angles)
        z = body.surface_point(theta)
        assert np.all(np.isfinite(z))
        back = body.angles_from_coordinates(z)
        gap = np.abs((back - theta + np.pi) % (2 * np.pi) - np.pi)
        assert gap.max() < 1e-6


@FAST
@given(st.integers(2, 12), st.integers(2, 8), st.integers(0, 2**31 - 1), st.floats(1e-6, 1e6))
def test_pod_reconstructs_its_snapshots_and_its_modes_are_orthonormal(d, m, seed, scale):
    x = np.random.default_rng(seed).normal(size=(d * 3, m)) * scale
    modes, s, right = thin_pod(x)[:3]
    assert np.all(np.isfinite(modes)) and np.all(s > 0) and np.all(np.diff(s) <= 1e-12 * s[0])
    np.testing.assert_allclose(modes.T @ modes, np.eye(s.size), atol=1e-10)
    np.testing.assert_allclose(modes @ np.diag(s) @ right.T, x, atol=1e-9 * scale * math.sqrt(d * m))


@FAST
# (noise levels more than ~1e5 apart lose a difference to the whitener's eigenvalue cut-off of 1e-10: a known limit)
@given(st.integers(2, 7), st.lists(st.floats(1e-1, 1e3), min_size=7, max_size=7),
       st.lists(st.floats(-1e5, 1e5), min_size=7, max_size=7), st.floats(-1e5, 1e5))
def test_pressure_differences_ignore_a_common_offset(n, sigma, p, offset):
    noise = NoiseModel(np.array(sigma[:n]))
    b = difference_matrix(n)
    w = noise.whitener()
    r1, r2 = w @ (b @ np.array(p[:n])), w @ (b @ (np.array(p[:n]) + offset))
    assert np.all(np.isfinite(r1)) and w.shape[0] == n - 1
    np.testing.assert_allclose(r1, r2, atol=1e-6 * (1 + abs(offset)) / min(sigma[:n]))


@pytest.fixture(scope="module")
def model():
    return build_model(load_scenario("joukowski", ["field.nx=31", "field.ny=17", "filter.grid_points=41", "mapping.kind=interpolation"]))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(st.lists(st.one_of(st.floats(-1e6, 1e6), st.just(float("nan"))), min_size=4, max_size=4), min_size=1, max_size=6),
       st.floats(1e-3, 100.0), st.booleans())
def test_the_estimator_gives_finite_estimates_for_finite_readings(model, samples, dt, student):
    est = Estimator(model)
    if student:
        est.filter.residuals = StudentTResiduals(4.0)
    for k, p in enumerate(samples):
        e = est.update(k * dt, p)
        assert np.all(np.isfinite(e.coefficients)) and np.all(np.isfinite(e.coefficients_cov))
        assert np.isfinite(e.alpha) and np.isfinite(e.speed) and e.alpha_interval[0] <= e.alpha_interval[1]
        lo, hi = model.filter_lower, model.filter_upper
        assert np.all(e.coefficients >= lo - 1e-9 * (hi - lo)) and np.all(e.coefficients <= hi + 1e-9 * (hi - lo))
        post = est.filter.posterior_
        assert np.all(post >= 0) and abs(post.sum() - 1) < 1e-9
        assert e.health in ("ok", "no-data", "outside-envelope", "inconsistent", "reset:gap") or e.health.split(":")[0] in ("fault", "missing")


@FAST
@given(st.lists(st.floats(0, 1e-2), min_size=2, max_size=2), st.floats(0, 1e12))
def test_the_random_walk_keeps_probability_and_never_costs_more_than_the_grid(diffusion, dt):
    density = np.zeros((21, 31))
    density[10, 15] = 1.0
    out = RandomWalk(np.array(diffusion)).propagate(density, np.array([1e-3, 1e-3]), dt)
    assert out.shape == density.shape and np.all(out >= 0) and np.all(np.isfinite(out)) and out.sum() <= 1 + 1e-12


@FAST
@given(st.binary(max_size=300))
def test_the_stream_parser_yields_samples_or_a_domain_error(data):
    try:
        for lineno, t, p in read_samples(data.splitlines(keepends=True), 4):
            assert np.isfinite(t) and p.shape == (4,) and lineno >= 1
    except LateralLineError as exc:
        assert "\n" not in str(exc)
