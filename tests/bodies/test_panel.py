"""The panel method against exact solutions, XFOIL, and its own invariants.

References: the closed-form circle (Cp = 1 - 4 sin^2 theta) and Joukowski flows of
lateralline.potential (surface Cp, Kutta lift, off-body velocity), XFOIL 6.99's
inviscid solutions stored in tests/data/xfoil/ (scripts/xfoil_reference.py
regenerates them), thin-airfoil theory (cl = 2 pi alpha, zero-lift angle of NACA
2412 = -2.08 deg), the contour integral of w dz (circulation and source flux), and
the free stream at infinity.
"""

from pathlib import Path

import numpy as np
import pytest

from lateralline.bodies import circle, from_conformal, joukowski_foil, naca4, panel_body
from lateralline.errors import GeometryError
from lateralline.flow import default_field_grid
from lateralline.flow.potential import basis_fields, combine_basis, surface_complex_velocity

XFOIL = Path(__file__).resolve().parents[1] / "data" / "xfoil"


def joukowski_errors(n_panels, alpha):
    """Max |dCp| on the surface (x < 0.95 c from the leading edge), relative lift error, max |dw|/Q on the field grid.

    The field error is taken over the grid points at least 2 % of the radius
    off the circle in the circle plane: right at the wall the polygon's own
    shape error dominates and converges irregularly (the README gives both).
    """
    foil = joukowski_foil()
    body = panel_body(from_conformal(foil), n_panels)
    sol = body.solve(alpha)
    exact_w = surface_complex_velocity(foil, foil.polar_angle(sol.z), 1.0, alpha)
    x_le = foil.surface_point(np.pi).real
    away = (sol.z.real - x_le) < 0.95 * foil.length
    cp_err = np.abs(sol.cp - (1 - np.abs(exact_w) ** 2))[away].max()
    cl_exact = 8 * np.pi * foil.radius * np.sin(alpha) / foil.length
    pts = default_field_grid(foil, 71, 36).points().ravel()
    pts = pts[(foil.radial_ratio(pts) > 1.02) & ~body.contains(pts)]
    w_err = np.abs(combine_basis(body.field_basis(pts), 1.0, alpha) - combine_basis(basis_fields(foil, pts), 1.0, alpha)).max()
    return cp_err, abs(sol.cl / cl_exact - 1), w_err


def test_joukowski_errors_fall_with_panel_count():
    alpha = np.radians(10)
    errs = np.array([joukowski_errors(n, alpha) for n in (50, 100, 200)])
    # second order: each doubling divides the errors by about 4 (at least 2.5 here)
    assert np.all(errs[:-1] / errs[1:] > 2.5), errs
    cp, cl, w = errs[-1]
    assert cp < 0.01 and cl < 1e-4 and w < 2e-3


def test_circle_pressure_and_convergence():
    errs = []
    for n in (32, 128):
        sol = panel_body("circle", n).solve(0.3)
        theta = np.angle(sol.z) - 0.3  # angle from the free-stream direction
        errs.append(np.abs(sol.cp - (1 - 4 * np.sin(theta) ** 2)).max())
        assert abs(sol.cl) < 1e-12 and abs(sol.cl_pressure) < 1e-12  # d'Alembert, no circulation
    assert errs[1] < 3e-3 and errs[0] / errs[1] > 12


def test_circle_with_circulation_matches_closed_form():
    disc = circle()
    body = panel_body("circle", 256)
    assert not body.kutta and body.node_theta[0] == 0.0
    pts = np.array([0.05 + 0.02j, -0.04 - 0.035j, 0.0 + 0.1j])
    gam = 0.01  # m^2/s, clockwise
    ours = combine_basis(body.field_basis(pts), 0.3, 0.2, gam)
    exact = combine_basis(basis_fields(disc, pts), 0.3, 0.2, gam)
    np.testing.assert_allclose(ours, exact, atol=2e-4 * 0.3)
    # the surface parameter of a circle is its polar angle
    th = np.radians([10.0, 100.0, 250.0])
    np.testing.assert_allclose(body.surface_point(th), disc.surface_point(th), atol=3e-6)  # polygon sagitta 2.2e-6
    np.testing.assert_allclose(
        combine_basis(body.surface_basis(th), 0.3, 0.2, gam), surface_complex_velocity(disc, th, 0.3, 0.2, gam), atol=2e-3 * 0.3
    )
    assert body.circulation(0.3, 0.2, gam) == pytest.approx(gam)


def read_xfoil(tag, alpha):
    path = XFOIL / f"naca0012_{tag}_a{alpha}.txt"
    cl = float(next(ln for ln in path.read_text().splitlines() if ln.startswith("# CL")).split("=")[1])
    return cl, np.loadtxt(path)


@pytest.fixture(scope="module")
def naca_bodies():
    return {tag: panel_body(naca4("NACA0012", closed_te=tag == "closed"), 800) for tag in ("closed", "xfoil")}


@pytest.mark.parametrize("tag", ["closed", "xfoil"])
@pytest.mark.parametrize("alpha", [0, 5, 10])
def test_naca0012_against_xfoil(naca_bodies, tag, alpha):
    body = naca_bodies[tag]
    cl_x, data = read_xfoil(tag, alpha)
    sol = body.solve(np.radians(alpha))
    if alpha:
        assert sol.cl == pytest.approx(cl_x, rel=0.005)
        assert sol.cl_pressure == pytest.approx(cl_x, rel=0.005)
    else:
        assert abs(sol.cl) < 1e-9
    theta = body.angles_from_coordinates(data[:, 0] + 1j * data[:, 1])
    cp = 1 - np.abs(combine_basis(body.surface_basis(theta), 1.0, np.radians(alpha))) ** 2
    away = data[:, 0] < 0.99
    assert np.abs(cp - data[:, 2])[away].max() < 0.006


def test_thin_airfoil_theory():
    thin = panel_body("NACA0001", 200)
    a = np.radians(3.0)
    assert thin.solve(a).cl / (2 * np.pi * a) == pytest.approx(1.0, abs=0.015)
    cambered = panel_body("naca2412", 200)
    alphas = np.radians([-3.0, -1.0])
    cls = [cambered.solve(x).cl for x in alphas]
    alpha_l0 = alphas[0] - cls[0] * (alphas[1] - alphas[0]) / (cls[1] - cls[0])  # cl is linear in alpha
    assert np.degrees(alpha_l0) == pytest.approx(-2.08, abs=0.15)


@pytest.mark.parametrize("closed", [True, False])
def test_contour_integral_and_far_field(closed):
    body = panel_body(naca4("2412", closed_te=closed), 160)
    a = np.radians(6.0)
    ring = 0.5 + 3.0 * np.exp(1j * np.linspace(0, 2 * np.pi, 3001))
    w = combine_basis(body.field_basis(ring), 1.0, a)
    integral = np.sum(0.5 * (w[1:] + w[:-1]) * np.diff(ring))  # = Gamma_ccw + i * source flux
    assert -integral.real == pytest.approx(body.circulation(1.0, a), rel=1e-6)
    flux = integral.imag
    assert abs(flux) < 1e-10 if closed else flux > 0  # a blunt trailing edge's base panel is a net source
    far = combine_basis(body.field_basis(np.array([1e4 + 3e3j])), 1.0, a)
    assert far[0] == pytest.approx(np.exp(-1j * a), abs=1e-4)
    # Kutta-Joukowski and pressure-integrated lift agree
    sol = body.solve(a)
    assert sol.cl_pressure == pytest.approx(sol.cl, rel=2e-3)


def test_surface_is_a_streamline():
    body = panel_body("NACA2412", 200)
    a = np.radians(6.0)
    z = body.nodes
    d = np.diff(z)
    mid = 0.5 * (z[1:] + z[:-1])
    normal = -1j * d / np.abs(d)
    w = combine_basis(body.field_basis(mid + 1e-3 * np.abs(d) * normal), 1.0, a)
    un = (np.conj(normal) * np.conj(w)).real
    assert np.abs(un).max() < 5e-3 and np.median(np.abs(un)) < 1e-4


def test_vectorised_shapes_geometry_and_errors():
    body = panel_body("NACA0012", 120, chord=0.2)
    grid = np.linspace(-0.2, 0.2, 101)[None, :] + 1j * np.linspace(-0.05, 0.05, 99)[:, None]  # 10^4 points
    inside = body.contains(grid)
    w = body.field_basis(grid)
    assert inside.shape == grid.shape and w.shape == (3,) + grid.shape and not np.any(w[2])
    x = grid.real / 0.2 + 0.5
    ok = (x > 0.01) & (x < 0.99)
    yt = 0.6 * 0.2 * (0.2969 * np.sqrt(np.clip(x, 0, 1)) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    clear = np.abs(np.abs(grid.imag) - yt) > 2e-4
    assert np.array_equal(inside[ok & clear], (np.abs(grid.imag) < yt)[ok & clear])
    theta = np.radians([5.0, 90.0, 181.0, 300.0])
    z = body.surface_point(theta)
    np.testing.assert_allclose(body.angles_from_coordinates(z), theta, atol=1e-9)
    with pytest.raises(GeometryError, match="inside the body"):
        body.angles_from_coordinates([0.0 + 0j])
    with pytest.raises(GeometryError, match="off the body surface"):
        body.angles_from_coordinates([0.0 + 0.05j])
    with pytest.raises(GeometryError, match="at least 8 panels"):
        panel_body("NACA0012", 5)
