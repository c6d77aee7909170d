"""Empirical observability of affine sensors (viscous wall pressure), with and without dynamics: closed forms."""

import numpy as np
import pytest

from lateralline.errors import ConfigError
from lateralline.placement import linear_sensitivity, output_gramians, placement_costs, thesis_gramians

ROWS = np.array([[0.3, 1.0, 0.5], [0.1, -0.2, 0.7], [0.0, 0.4, -1.0]])


def rotation(phi):
    return np.array([[np.cos(phi), -np.sin(phi)], [np.sin(phi), np.cos(phi)]])


def test_two_taps_on_a_rotating_pair_observe_it_isotropically():
    # c_{k+1} = R(2 pi / 12) c_k, one difference d = (h1 - h2) . c: over whole turns
    # (1/K) sum_k (R^k)^T g g^T R^k = |g|^2 / 2 I, and the two-tap whitener adds 1 / (2 sigma^2)
    sigma, k = 0.5, 24
    sens = linear_sensitivity(ROWS, [0.0, 120.0, 240.0], [1.0, 2.0], [0.1, 0.2], sigma, rotation(2 * np.pi / 12), [0.3, -0.1], k)
    g = ROWS[0, 1:] - ROWS[1, 1:]
    np.testing.assert_allclose(output_gramians(sens, np.array([[0, 1]]))[0], g @ g / (4 * sigma**2) * np.eye(2), atol=1e-12)


def test_without_dynamics_one_difference_cannot_observe_two_coefficients():
    sens = linear_sensitivity(ROWS, [0.0, 120.0, 240.0], [1.0, 2.0], [0.1, 0.2], 0.5)
    w = output_gramians(sens, np.array([[0, 1]]))[0]
    g = ROWS[0, 1:] - ROWS[1, 1:]
    np.testing.assert_allclose(w, np.outer(g, g) / (2 * 0.25), atol=1e-12)  # rank one
    assert np.isinf(placement_costs(sens, np.array([[0, 1]]), thesis=False)["log_trace_inv"][0])


def test_thesis_gramian_of_a_symmetric_pair_is_the_difference_slope():
    # Dp_sum = |p_a - p_b| for two taps; at a point where p_a > p_b its change per unit c_1 is h_a1 - h_b1, exactly
    sens = linear_sensitivity(ROWS, [0.0, 120.0, 240.0], [1.0, 2.0], [0.01, 0.01], 0.5)
    d = ROWS[0] @ [1, 1, 2] - ROWS[2] @ [1, 1, 2]
    assert d > 0.05
    w = thesis_gramians(sens, np.array([[0, 2]]))[0]
    slope = ROWS[0, 1:] - ROWS[2, 1:]
    np.testing.assert_allclose(w, np.outer(slope, slope), rtol=1e-10)


def test_bad_shapes_are_one_error():
    with pytest.raises(ConfigError, match="rows"):
        linear_sensitivity(ROWS[:, :2], [0.0, 1.0, 2.0], [1.0, 2.0], 0.1, 0.5)
    with pytest.raises(ConfigError, match="steps"):
        linear_sensitivity(ROWS, [0.0, 1.0, 2.0], [1.0, 2.0], 0.1, 0.5, steps=0)
    with pytest.raises(ConfigError, match="static"):
        linear_sensitivity(ROWS, [0.0, 1.0, 2.0], [1.0, 2.0], 0.1, 0.5, steps=3)
