"""Geometry of the two robot bodies (circle and symmetric Joukowski foil).

References are the geometric inputs themselves (chord, thickness, diameter),
the closed-form Joukowski map written out in the tests, and the values quoted
in shared/notes/physics.md.
"""

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from lateralline.bodies import circle, joukowski_foil, solve_joukowski_parameters
from lateralline.errors import GeometryError, LateralLineError

CHORD = 0.192
THICKNESS = 0.038
DIAMETER = 0.058


@pytest.fixture(scope="module")
def foil():
    return joukowski_foil(CHORD, THICKNESS)


@pytest.fixture(scope="module")
def disc():
    return circle(DIAMETER)


# ---------------------------------------------------------------- parameters
def test_joukowski_parameters_match_physics_notes():
    a, eps = solve_joukowski_parameters(CHORD, THICKNESS)
    # notes quote a = 4.687 cm and eps = 0.181 to the digits shown: half a unit
    # in the last quoted digit
    assert a == pytest.approx(0.04687, abs=5e-6)
    assert eps == pytest.approx(0.181, abs=5e-4)


def test_foil_circle_passes_through_trailing_edge(foil):
    a, eps = solve_joukowski_parameters(CHORD, THICKNESS)
    # the defining relations of the symmetric foil: centre -eps*a, radius a(1+eps)
    # (so the circle passes through zeta = a); pure arithmetic, rounding only
    assert foil.center == pytest.approx(complex(-eps * a), abs=1e-15)
    assert foil.radius == pytest.approx(a * (1 + eps), rel=1e-14)
    assert abs(foil.center + foil.radius - foil.a) < 1e-15
    assert foil.kutta and foil.trailing_edge_angle == pytest.approx(0.0, abs=1e-15)


def test_foil_chord_and_thickness_match_inputs(foil):
    # even n puts theta = 0 (trailing edge) and theta = pi (leading edge) on the outline
    outline = foil.outline(n=7200)
    chord = outline.real.max() - outline.real.min()
    assert chord == pytest.approx(CHORD, abs=1e-6)  # tolerance from the brief: 1 micron
    # closed form: trailing edge z(a) = 2a, leading edge z(-a(1+2eps))
    a = foil.a
    eps = -foil.center.real / a
    le = -a * (1 + 2 * eps) - a / (1 + 2 * eps)
    assert outline.real.max() == pytest.approx(2 * a, abs=1e-12)
    assert outline.real.min() == pytest.approx(le, abs=1e-12)
    # maximum thickness: the foil is symmetric, so twice the maximum ordinate;
    # locate the maximum precisely instead of trusting the sampling
    res = minimize_scalar(lambda t: -foil.surface_point(t).imag, bounds=(0.0, np.pi), method="bounded",
                          options={"xatol": 1e-10})
    assert 2.0 * -res.fun == pytest.approx(THICKNESS, abs=1e-6)
    assert 2.0 * outline.imag.max() == pytest.approx(THICKNESS, abs=1e-6)
    # symmetry about the x axis: z(-theta) = conj z(theta) (rounding only)
    th = np.linspace(0.1, 3.0, 25)
    np.testing.assert_allclose(foil.surface_point(-th), np.conj(foil.surface_point(th)), atol=1e-15)


@pytest.mark.parametrize("chord, thickness", [(0.3, 0.02), (0.1, 0.045), (1.0, 0.12)])
def test_other_foils_chord_and_thickness(chord, thickness):
    body = joukowski_foil(chord, thickness)
    outline = body.outline(n=4000)
    assert outline.real.max() - outline.real.min() == pytest.approx(chord, abs=1e-6 * chord / 0.192)
    res = minimize_scalar(lambda t: -body.surface_point(t).imag, bounds=(0.0, np.pi), method="bounded",
                          options={"xatol": 1e-10})
    assert -2.0 * res.fun == pytest.approx(thickness, abs=1e-6 * chord / 0.192)


def test_circle_surface_radius(disc):
    assert disc.radius == pytest.approx(0.029, abs=1e-15)
    assert disc.a == 0.0 and not disc.kutta and disc.trailing_edge_angle is None
    th = np.linspace(-np.pi, np.pi, 37)
    np.testing.assert_allclose(np.abs(disc.surface_point(th)), 0.029, rtol=1e-14)
    np.testing.assert_allclose(disc.surface_point(th), 0.029 * np.exp(1j * th), atol=1e-16)


# ---------------------------------------------------------------------- maps
def test_map_is_joukowski(foil):
    rng = np.random.default_rng(1)
    zeta = rng.normal(size=20) * 0.05 + 1j * rng.normal(size=20) * 0.05
    a = foil.a
    # rounding only
    np.testing.assert_allclose(foil.to_physical(zeta), zeta + a * a / zeta, rtol=1e-14)
    np.testing.assert_allclose(foil.dz_dzeta(zeta), 1 - a * a / zeta**2, rtol=1e-14)


@pytest.mark.parametrize("body_name", ["foil", "disc"])
def test_to_circle_inverts_to_physical_outside(body_name, request):
    body = request.getfixturevalue(body_name)
    rng = np.random.default_rng(2)
    r = body.radius * rng.uniform(1.001, 6.0, size=500)
    th = rng.uniform(-np.pi, np.pi, size=500)
    zeta = body.center + r * np.exp(1j * th)
    back = body.to_circle(body.to_physical(zeta))
    # the inverse is a square root: relative rounding ~1e-15 times a modest
    # condition number near the circle; 1e-12 of the radius is ample
    np.testing.assert_allclose(back, zeta, rtol=0, atol=1e-12 * body.radius)


def test_surface_tangent_is_derivative(foil):
    th = np.linspace(0.2, 6.0, 30)
    h = 1e-6
    fd = (foil.surface_point(th + h) - foil.surface_point(th - h)) / (2 * h)
    # central difference error ~h^2 |z'''| / 6 ~ 1e-13 m; rounding ~1e-17/1e-6
    np.testing.assert_allclose(foil.surface_tangent(th), fd, atol=1e-9)


# ----------------------------------------------------------------- contains
def test_contains_foil(foil):
    inside = np.array([0.0, 0.05, -0.05, 0.09, -0.09, 0.005j, 0.01 - 0.01j])
    outside = np.array([CHORD, -CHORD, 1j * CHORD, -1j * CHORD, CHORD * (1 + 1j), 0.0 + 0.03j, 0.2, -0.11])
    assert foil.contains(inside).all()
    assert not foil.contains(outside).any()


def test_contains_circle(disc):
    assert disc.contains(np.array([0.0, 0.0289, 0.02j, -0.01 + 0.01j])).all()
    assert not disc.contains(np.array([0.0291, -0.03j, DIAMETER, 0.021 + 0.021j])).any()


@pytest.mark.parametrize("body_name", ["foil", "disc"])
def test_contains_across_surface(body_name, request):
    """A small step along the outward normal leaves the body, a step inward enters it."""
    body = request.getfixturevalue(body_name)
    th = np.radians(np.arange(10.0, 351.0, 10.0))  # away from the trailing-edge cusp
    z = body.surface_point(th)
    t = body.surface_tangent(th)
    n = -1j * t / np.abs(t)  # outward normal of a counter-clockwise contour
    step = 1e-4 * body.length
    assert body.contains(z - step * n).all()
    assert not body.contains(z + step * n).any()


# ----------------------------------------------------------- from coordinates
@pytest.mark.parametrize("body_name", ["foil", "disc"])
def test_angles_from_coordinates_round_trip(body_name, request):
    body = request.getfixturevalue(body_name)
    th = np.radians([0.0, 15.0, 90.0, 160.0, 170.0, 180.0, 190.0, 200.0, 300.0, 359.0])
    got = body.angles_from_coordinates(body.surface_point(th))
    # compare on the unit circle to ignore the 2 pi wrap; rounding only
    np.testing.assert_allclose(np.exp(1j * got), np.exp(1j * th), atol=1e-9)
    assert np.all(got > -np.pi - 1e-15) and np.all(got <= np.pi + 1e-15)


def test_angles_from_coordinates_rejects_inside_point(foil):
    with pytest.raises(GeometryError, match=r"0\.01.*0\.002.*inside") as info:
        foil.angles_from_coordinates(np.array([0.01 + 0.002j]))
    assert isinstance(info.value, ValueError) and isinstance(info.value, LateralLineError)


def test_angles_from_coordinates_rejects_off_surface_point(foil, disc):
    good = foil.surface_point(np.radians(160.0))
    with pytest.raises(GeometryError, match=r"\(0, 0\.05\).*off the body surface") as info:
        foil.angles_from_coordinates(np.array([good, 0.05j]))
    assert isinstance(info.value, ValueError)
    with pytest.raises(GeometryError, match=r"0\.04"):
        disc.angles_from_coordinates(0.04)  # 4 cm from the centre of a 2.9 cm circle


# -------------------------------------------------------------- bad inputs
@pytest.mark.parametrize(
    "chord, thickness",
    [(0.0, 0.01), (-0.1, 0.01), (np.nan, 0.01), (np.inf, 0.01), (0.1, 0.0), (0.1, -0.01), (0.1, np.nan), (0.1, 0.06), (0.1, 0.2)],
)
def test_bad_foil_dimensions(chord, thickness):
    with pytest.raises(GeometryError):
        joukowski_foil(chord, thickness)
    with pytest.raises(ValueError):
        solve_joukowski_parameters(chord, thickness)


@pytest.mark.parametrize("diameter", [0.0, -0.058, np.nan, np.inf])
def test_bad_circle_diameter(diameter):
    with pytest.raises(GeometryError):
        circle(diameter)
