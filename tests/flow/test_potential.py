"""Closed-form potential flow past the circle and the Joukowski foil.

Independent references: the boundary condition (no flow through the wall),
the free stream at infinity, the textbook surface speed of a circle and of a
Joukowski foil with the Kutta condition (written out here, not taken from the
library), Kutta-Joukowski's lift theorem, d'Alembert's paradox, linearity of
the Kutta flow in (Q cos alpha, Q sin alpha) and Bernoulli at a stagnation
point.  Conventions from shared/notes/physics.md: w = u - i v, Gamma positive
clockwise, Gamma = 4 pi Q R sin(alpha) for the symmetric foil.
"""

import numpy as np
import pytest

from lateralline.bodies import circle, joukowski_foil, kutta_circulation
from lateralline.constants import WATER_DENSITY
from lateralline.flow.potential import (
    basis_fields,
    complex_velocity,
    gauge_pressure,
    pressure_coefficient,
    surface_complex_velocity,
)

RHO = 1000.0
ALPHAS_DEG = [-20.0, -7.0, 0.0, 4.0, 12.0, 20.0]


@pytest.fixture(scope="module")
def foil():
    return joukowski_foil()


@pytest.fixture(scope="module")
def disc():
    return circle()


def kutta_gamma(body, q, alpha):
    """Textbook Kutta circulation of a symmetric foil, clockwise positive."""
    return 4.0 * np.pi * q * body.radius * np.sin(alpha)


def foil_surface_speed(body, theta, q, alpha):
    """|w| on the foil surface from the circle-plane solution (independent closed form)."""
    zeta = body.center + body.radius * np.exp(1j * theta)
    speed_zeta = 2.0 * q * np.abs(np.sin(theta - alpha) + np.sin(alpha))
    return speed_zeta / np.abs(1.0 - body.a**2 / zeta**2)


def away_from_cusp(n=721, margin_deg=1.0):
    th = np.radians(np.linspace(0.0, 360.0, n))
    keep = np.abs(np.angle(np.exp(1j * th))) > np.radians(margin_deg)
    return th[keep]


def test_water_density():
    assert WATER_DENSITY == 1000.0


def test_kutta_circulation_closed_form(foil, disc):
    for a_deg in ALPHAS_DEG:
        a = np.radians(a_deg)
        assert kutta_circulation(foil, 0.3, a) == pytest.approx(kutta_gamma(foil, 0.3, a), rel=1e-14, abs=1e-18)
    with pytest.raises(ValueError):
        kutta_circulation(disc, 0.3, 0.1)


# ----------------------------------------------------- (a) impermeable wall
@pytest.mark.parametrize("alpha_deg", ALPHAS_DEG)
@pytest.mark.parametrize("body_name, circulation", [("foil", 0.0), ("disc", 0.0), ("disc", 0.02)])
def test_zero_normal_velocity_on_surface(body_name, circulation, alpha_deg, request):
    body = request.getfixturevalue(body_name)
    q, alpha = 0.3, np.radians(alpha_deg)
    th = away_from_cusp()
    t = body.surface_tangent(th)
    n = -1j * t / np.abs(t)  # outward unit normal of the counter-clockwise contour
    # velocity vector u + i v = conj(w); normal component = Re(conj(w) conj(n)) = Re(w n)
    w_surf = surface_complex_velocity(body, th, q, alpha, circulation)
    w_field = complex_velocity(body, body.surface_point(th), q, alpha, circulation)  # through the inverse map
    for w in (w_surf, w_field):
        vn = np.real(w * n)
        # exact zero analytically; rounding of O(1) terms near the leading edge
        # (|w| up to ~3.3 Q) and of the inverse map's square root
        assert np.max(np.abs(vn)) / q < 1e-10
    # and the flow is not trivially zero: the tangential speed is O(Q)
    assert np.max(np.abs(w_surf)) > q


# -------------------------------------------------------- (b) free stream
@pytest.mark.parametrize("alpha_deg", ALPHAS_DEG)
@pytest.mark.parametrize("body_name", ["foil", "disc"])
def test_free_stream_far_away(body_name, alpha_deg, request):
    body = request.getfixturevalue(body_name)
    q, alpha = 0.25, np.radians(alpha_deg)
    r = 1e4 * body.length
    z = r * np.exp(1j * np.linspace(0, 2 * np.pi, 16, endpoint=False))
    w = complex_velocity(body, z, q, alpha)
    free = q * np.exp(-1j * alpha)
    # leading correction is the bound vortex, |Gamma|/(2 pi r) = 2 Q R |sin a| / r <= 2e-5 Q here
    assert np.max(np.abs(w - free)) / q < 1e-4
    # with the vortex term i Gamma / (2 pi z) (clockwise positive) removed, what
    # is left is O((R/r)^2) ~ 1e-9 Q
    gamma = kutta_gamma(body, q, alpha) if body.kutta else 0.0
    resid = w - free - 1j * gamma / (2 * np.pi * z)
    assert np.max(np.abs(resid)) / q < 1e-7


def test_circle_field_exact_closed_form(disc):
    """Circle, free stream plus clockwise vortex: w = Q e^{-ia} - Q R^2 e^{ia}/z^2 + i G/(2 pi z)."""
    rng = np.random.default_rng(3)
    z = disc.radius * rng.uniform(1.0, 5.0, 200) * np.exp(1j * rng.uniform(-np.pi, np.pi, 200))
    q, alpha, gam = 0.31, np.radians(13.0), 0.017
    expected = q * np.exp(-1j * alpha) - q * disc.radius**2 * np.exp(1j * alpha) / z**2 + 1j * gam / (2 * np.pi * z)
    np.testing.assert_allclose(complex_velocity(disc, z, q, alpha, gam), expected, rtol=1e-12, atol=1e-14)


def test_circulation_around_foil(foil):
    """Contour integral of w dz around the foil = -Gamma (clockwise positive), zero net source."""
    q = 0.3
    n = 400
    s = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = 0.2  # a circle of 0.2 m radius encloses the 0.192 m foil
    z = r * np.exp(1j * s)
    dz = 1j * z * (2 * np.pi / n)
    for a_deg in ALPHAS_DEG:
        alpha = np.radians(a_deg)
        integral = np.sum(complex_velocity(foil, z, q, alpha) * dz)
        # trapezoid on a periodic analytic integrand: spectrally accurate; the
        # contour is within ~1.1 body radii of the foil, 400 points reach ~1e-12
        assert integral.real == pytest.approx(-kutta_gamma(foil, q, alpha), abs=1e-10)
        assert abs(integral.imag) < 1e-10


# ------------------------------------------------------- (c) surface Cp
@pytest.mark.parametrize("alpha_deg", ALPHAS_DEG)
def test_foil_surface_pressure_coefficient(foil, alpha_deg):
    q, alpha = 0.3, np.radians(alpha_deg)
    th = away_from_cusp(margin_deg=0.5)
    zeta = foil.center + foil.radius * np.exp(1j * th)
    w_zeta = 2.0 * q * np.abs(np.sin(th - alpha) + np.sin(alpha))
    jac = np.abs(1.0 - foil.a**2 / zeta**2)
    cp_exact = 1.0 - (w_zeta / jac) ** 2 / q**2
    cp = pressure_coefficient(np.abs(surface_complex_velocity(foil, th, q, alpha)), q)
    # |Cp| reaches ~10 near the leading edge; rounding only
    np.testing.assert_allclose(cp, cp_exact, rtol=1e-10, atol=1e-10)
    # the two stagnation points: trailing edge (theta=0, Kutta) and theta = pi + 2 alpha
    front = np.pi + 2 * alpha
    assert abs(surface_complex_velocity(foil, front, q, alpha)) / q < 1e-12


@pytest.mark.parametrize("alpha_deg", ALPHAS_DEG)
def test_circle_surface_pressure_coefficient(disc, alpha_deg):
    q, alpha = 0.2, np.radians(alpha_deg)
    th = np.linspace(-np.pi, np.pi, 361)
    cp = pressure_coefficient(np.abs(surface_complex_velocity(disc, th, q, alpha)), q)
    # textbook: Cp = 1 - 4 sin^2(theta - alpha) with zero circulation; rounding only
    np.testing.assert_allclose(cp, 1.0 - 4.0 * np.sin(th - alpha) ** 2, atol=1e-12)


def test_pressure_coefficient_and_gauge_pressure_by_hand():
    # Cp = 1 - (|w|/Q)^2, p = rho (Q^2 - |w|^2) / 2
    assert pressure_coefficient(0.6, 0.3) == pytest.approx(-3.0, rel=1e-15)
    assert gauge_pressure(0.6, 0.3) == pytest.approx(0.5 * 1000 * (0.09 - 0.36), rel=1e-15)
    assert gauge_pressure(0.0, 2.0, density=1.2) == pytest.approx(2.4, rel=1e-15)


# ------------------------------------------------- (d) Kutta-Joukowski lift
def pressure_force(body, q, alpha, circulation=0.0, n=2048):
    """F_x + i F_y = i * contour integral of p dz (gauge pressure, counter-clockwise)."""
    th = np.linspace(0.0, 2 * np.pi, n, endpoint=False)
    p = gauge_pressure(np.abs(surface_complex_velocity(body, th, q, alpha, circulation)), q, RHO)
    dz = body.surface_tangent(th) * (2 * np.pi / n)
    return 1j * np.sum(p * dz)


@pytest.mark.parametrize("alpha_deg", [-15.0, -3.0, 5.0, 10.0, 20.0])
def test_kutta_joukowski_lift_and_zero_drag_foil(foil, alpha_deg):
    q, alpha = 0.3, np.radians(alpha_deg)
    force = pressure_force(foil, q, alpha)
    gamma = kutta_gamma(foil, q, alpha)
    lift_exact = RHO * q * gamma  # signed: upward for alpha > 0
    # periodic smooth integrand (the tangent vanishes at the cusp, the speed is
    # finite there): trapezoid error far below 1e-9 of the dynamic pressure x chord
    scale = 0.5 * RHO * q**2 * foil.length
    lift_dir = 1j * np.exp(1j * alpha)  # free stream direction rotated by +90 deg
    assert abs(force) == pytest.approx(abs(lift_exact), rel=1e-9)
    assert np.real(force * np.conj(lift_dir)) == pytest.approx(lift_exact, abs=1e-9 * scale)
    # d'Alembert: no force along the free stream
    assert abs(np.real(force * np.exp(-1j * alpha))) < 1e-9 * scale
    # lift coefficient 8 pi R sin(alpha) / c from the notes
    cl = np.real(force * np.conj(lift_dir)) / scale
    assert cl == pytest.approx(8 * np.pi * foil.radius * np.sin(alpha) / foil.length, rel=1e-9)


@pytest.mark.parametrize("gamma", [0.0, 0.01, -0.03])
def test_kutta_joukowski_circle(disc, gamma):
    q, alpha = 0.25, np.radians(7.0)
    force = pressure_force(disc, q, alpha, circulation=gamma, n=256)
    scale = 0.5 * RHO * q**2 * disc.length
    # entire trigonometric polynomial integrand: exact up to rounding
    expected = RHO * q * gamma * 1j * np.exp(1j * alpha)
    assert abs(force - expected) < 1e-12 * scale + 1e-12


# ---------------------------------------------------------- (e) linearity
@pytest.mark.parametrize("body_name", ["foil", "disc"])
def test_field_is_linear_in_free_stream_components(body_name, request):
    body = request.getfixturevalue(body_name)
    rng = np.random.default_rng(4)
    z = body.length * (rng.uniform(-1.5, 1.5, 300) + 1j * rng.uniform(-0.8, 0.8, 300))
    z = z[~body.contains(z)]
    for q, a_deg in [(0.2, -20.0), (0.33, 3.0), (0.4, 17.0)]:
        alpha = np.radians(a_deg)
        w = complex_velocity(body, z, q, alpha)
        w_x = complex_velocity(body, z, 1.0, 0.0)
        w_y = complex_velocity(body, z, 1.0, np.pi / 2)
        combo = q * np.cos(alpha) * w_x + q * np.sin(alpha) * w_y
        # rounding of O(Q) velocities
        np.testing.assert_allclose(w, combo, rtol=0, atol=1e-12)


def test_basis_fields_are_unit_flows(foil, disc):
    far = 1e4 * foil.length * np.exp(1j * np.linspace(0, 2 * np.pi, 8, endpoint=False))
    b = basis_fields(foil, far)
    assert b.shape == (3,) + far.shape
    # unit stream along +x: w = 1; along +y: w = u - i v = -i; corrections are
    # the bound vortex, O(R / r) = 3e-5
    np.testing.assert_allclose(b[0], 1.0, atol=1e-4)
    np.testing.assert_allclose(b[1], -1j, atol=1e-4)
    np.testing.assert_array_equal(b[2], 0.0)  # a Kutta body has no free circulation
    # the circle's third basis field is a unit clockwise vortex i / (2 pi z)
    z = np.array([0.05, 0.1j, -0.2 + 0.1j])
    np.testing.assert_allclose(basis_fields(disc, z)[2], 1j / (2 * np.pi * z), rtol=1e-14)


# -------------------------------------------------------- (f) trailing edge
@pytest.mark.parametrize("alpha_deg", ALPHAS_DEG)
def test_trailing_edge_velocity_finite_and_continuous(foil, alpha_deg):
    q, alpha = 0.3, np.radians(alpha_deg)
    w0 = surface_complex_velocity(foil, 0.0, q, alpha)
    h = 1e-4
    wp = surface_complex_velocity(foil, h, q, alpha)
    wm = surface_complex_velocity(foil, -h, q, alpha)
    assert np.isfinite(w0)
    # w is analytic in theta near the cusp (removable singularity): neighbours
    # differ by O(h) and their mean by O(h^2) ~ 1e-8 Q
    assert abs(wp - w0) / q < 1e-3 and abs(wm - w0) / q < 1e-3
    assert abs(0.5 * (wp + wm) - w0) / q < 1e-6
    # closed form by L'Hopital: |w_zeta| ~ 2 Q cos(a) |theta|, |dz/dzeta| ~ 2 R |theta| / a,
    # so the flow leaves the cusp along +x at Q cos(a) / (1 + eps)
    eps = -foil.center.real / foil.a
    assert w0 == pytest.approx(q * np.cos(alpha) / (1 + eps), rel=1e-12, abs=1e-15)
    # the same through the inverse map at the physical trailing edge z = 2a
    wz = complex_velocity(foil, 2 * foil.a, q, alpha)
    assert wz == pytest.approx(q * np.cos(alpha) / (1 + eps), rel=1e-9)


# ------------------------------------------------------------ (g) Bernoulli
def test_stagnation_pressure_circle(disc):
    q = 0.3
    w = surface_complex_velocity(disc, np.pi, q, 0.0)
    assert abs(w) < 1e-15
    # Bernoulli: p - p_inf = rho Q^2 / 2 = 45 Pa at a stagnation point
    assert gauge_pressure(abs(w), q) == pytest.approx(0.5 * 1000 * q**2, rel=1e-14)
    assert gauge_pressure(abs(w), q) == pytest.approx(45.0, rel=1e-14)


@pytest.mark.parametrize("alpha_deg", [-10.0, 0.0, 15.0])
def test_stagnation_pressure_foil(foil, alpha_deg):
    q, alpha = 0.35, np.radians(alpha_deg)
    w = surface_complex_velocity(foil, np.pi + 2 * alpha, q, alpha)
    # the front stagnation point of the Kutta flow is at theta = pi + 2 alpha
    assert gauge_pressure(abs(w), q) == pytest.approx(0.5 * 1000 * q**2, rel=1e-12)


def test_surface_speed_matches_closed_form_over_angles(foil):
    """Array form: speeds (m,) x angles (n,) broadcast to (m, n)."""
    q = np.array([0.2, 0.3, 0.4])
    alpha = np.radians([-12.0, 0.0, 9.0])
    th = away_from_cusp(n=181)
    w = surface_complex_velocity(foil, th, q, alpha)
    assert w.shape == (3, th.size)
    for k in range(3):
        np.testing.assert_allclose(np.abs(w[k]), foil_surface_speed(foil, th, q[k], alpha[k]), rtol=1e-10, atol=1e-13)
