"""Robot bodies: the circle and the symmetric Joukowski foil.

Both are described as images of a circle under the Joukowski map
``z = zeta + a**2 / zeta`` (``a = 0`` leaves the circle unchanged), so one
class serves both: points on the body are addressed by their *polar angle*
``theta`` around the centre of the circle in the ``zeta`` plane, as the
thesis does (Dang 2018, sec. 4.1-4.2).  Angles are in radians in the API and
in degrees only in scenario files and on the command line.

Complex potential of the thesis' eq. 4.1 in the circle plane,

    F(zeta) = Q (zeta - zeta_c) e^{-i alpha} + Q R^2 e^{i alpha} / (zeta - zeta_c)
              + i Gamma / (2 pi) ln(zeta - zeta_c),

(Gamma positive clockwise), its derivative

    w_zeta = Q [e^{-i alpha} - R^2 e^{i alpha} / (zeta - zeta_c)^2] + i Gamma / (2 pi (zeta - zeta_c))

(eq. 4.2 with its sign typo corrected, see ``docs/physics.md``), and
the physical complex velocity ``w = u - i v = w_zeta / (dz/dzeta)``.

Because the Kutta circulation ``Gamma = 4 pi Q R sin(alpha - theta_TE)`` is
itself linear in ``(Q cos alpha, Q sin alpha)``, every field is the
combination ``Q cos(alpha) w_x + Q sin(alpha) w_y + Gamma_0 w_Gamma`` of three
*basis fields* (:meth:`ConformalBody.field_basis`, combined by
:mod:`lateralline.flow.potential`).

Conventions (see ``docs/physics.md``): body-fixed frame with ``x``
pointing from the head (leading edge, polar angle 180 deg) to the tail
(trailing edge, polar angle 0), lengths in metres.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from ..errors import GeometryError

__all__ = ["ConformalBody", "circle", "joukowski_foil", "solve_joukowski_parameters", "kutta_circulation"]

#: Tolerance, as a fraction of the circle radius, within which a point given by
#: coordinates is accepted as lying on the body surface.
SURFACE_TOLERANCE = 1e-3


@dataclass(frozen=True)
class ConformalBody:
    """A 2-D body that is the Joukowski image of a circle.

    Parameters
    ----------
    name : str
        ``"circle"`` or ``"joukowski"`` (used in reports).
    radius : float
        Radius ``R`` of the circle in the ``zeta`` plane [m].
    center : complex
        Centre ``zeta_c`` of that circle [m].
    a : float
        Joukowski map parameter [m]; ``0`` for a plain circle.
    kutta : bool
        Whether the body has a sharp trailing edge at ``zeta = a`` whose
        Kutta condition fixes the circulation.
    length : float
        Characteristic length (chord or diameter) [m], used for default grids.
    """

    name: str
    radius: float
    center: complex
    a: float
    kutta: bool
    length: float

    def __post_init__(self):
        if not np.isfinite(self.radius) or self.radius <= 0:
            raise GeometryError(f"body radius must be positive, got {self.radius!r} m")
        if self.a < 0 or self.a > self.radius + abs(self.center) + 1e-15:
            raise GeometryError(f"Joukowski parameter a={self.a!r} m is out of range")

    # ------------------------------------------------------------------ maps
    def to_physical(self, zeta):
        """Map circle-plane points to the physical plane.

        Parameters
        ----------
        zeta : array_like of complex, shape (...)
            Points in the circle plane [m].

        Returns
        -------
        numpy.ndarray of complex, shape (...)
            ``z = zeta + a**2 / zeta`` [m].
        """
        zeta = np.asarray(zeta, dtype=complex)
        if self.a == 0:
            return zeta.copy()
        return zeta + self.a**2 / zeta

    def dz_dzeta(self, zeta):
        """Derivative of the map, ``1 - a**2 / zeta**2``, shape as ``zeta``."""
        zeta = np.asarray(zeta, dtype=complex)
        if self.a == 0:
            return np.ones_like(zeta)
        return 1.0 - self.a**2 / zeta**2

    def to_circle(self, z):
        """Invert the map, choosing the branch outside the circle.

        Parameters
        ----------
        z : array_like of complex, shape (...)
            Physical points [m].

        Returns
        -------
        numpy.ndarray of complex, shape (...)
            The pre-image farther from the circle centre; it lies outside the
            circle exactly when ``z`` lies outside the body.
        """
        z = np.asarray(z, dtype=complex)
        if self.a == 0:
            return z.copy()
        root = np.sqrt(z * z - 4.0 * self.a**2)
        z1 = 0.5 * (z + root)
        z2 = 0.5 * (z - root)
        pick_first = np.abs(z1 - self.center) >= np.abs(z2 - self.center)
        return np.where(pick_first, z1, z2)

    # -------------------------------------------------------------- surface
    def surface_point(self, theta):
        """Physical surface point at circle-plane polar angle ``theta``.

        Parameters
        ----------
        theta : array_like of float, shape (...)
            Circle-plane polar angles [rad]; 0 points to the tail (trailing
            edge of a foil), ``pi`` to the head.

        Returns
        -------
        numpy.ndarray of complex, shape as ``theta``
            Surface points ``x + iy`` [m].
        """
        theta = np.asarray(theta, dtype=float)
        return self.to_physical(self.center + self.radius * np.exp(1j * theta))

    def surface_tangent(self, theta):
        """Derivative ``dz/dtheta`` of the surface (counter-clockwise), complex."""
        theta = np.asarray(theta, dtype=float)
        zeta = self.center + self.radius * np.exp(1j * theta)
        return self.dz_dzeta(zeta) * 1j * self.radius * np.exp(1j * theta)

    def outline(self, n=400):
        """Closed outline of the body, shape (n + 1,), complex [m]."""
        return self.surface_point(np.linspace(0.0, 2.0 * np.pi, n + 1))

    def polar_angle(self, z):
        """Circle-plane polar angle [rad, in (-pi, pi]] of physical points."""
        return np.angle(self.to_circle(z) - self.center)

    def radial_ratio(self, z):
        """``|zeta - zeta_c| / R`` of physical points: <1 inside, 1 on, >1 outside."""
        return np.abs(self.to_circle(z) - self.center) / self.radius

    def contains(self, z):
        """Boolean mask, True for points strictly inside the body."""
        return self.radial_ratio(z) < 1.0

    def angles_from_coordinates(self, z, tol=SURFACE_TOLERANCE):
        """Polar angles of points given by coordinates that must lie on the surface.

        Parameters
        ----------
        z : array_like of complex, shape (n,)
            Physical coordinates [m].
        tol : float
            Accepted relative distance from the surface in the circle plane.

        Returns
        -------
        numpy.ndarray, shape (n,)
            Polar angles [rad].

        Raises
        ------
        GeometryError
            If a point is inside the body or off its surface.
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        ratio = self.radial_ratio(z)
        for point, r in zip(z, ratio):
            if abs(r - 1.0) > tol:
                where = "inside the body" if r < 1.0 else "off the body surface"
                raise GeometryError(
                    f"sensor at ({point.real:.5g}, {point.imag:.5g}) m is {where} "
                    f"(radial ratio {r:.4f}, must be 1 within {tol:g})"
                )
        return self.polar_angle(z)

    # ------------------------------------------------- flow (body protocol)
    def field_basis(self, z):
        """The three closed-form basis velocity fields at physical points, shape (3, ...).

        Parameters
        ----------
        z : array_like of complex, shape (...)
            Physical points outside or on the body [m].

        Returns
        -------
        numpy.ndarray of complex, shape (3, ...)
            See :func:`lateralline.flow.potential.basis_fields`, which calls this.
        """
        return _basis_from_zeta(self, self.to_circle(z))

    def surface_basis(self, theta):
        """The three closed-form basis velocities at surface polar angles, shape (3, ...).

        Parameters
        ----------
        theta : array_like of float, shape (...)
            Circle-plane polar angles [rad].

        Returns
        -------
        numpy.ndarray of complex, shape (3, ...)
            Exact on the surface (no inverse map), including the cusp; see
            :func:`lateralline.flow.potential.surface_complex_velocity`.
        """
        return _basis_from_zeta(self, self.center + self.radius * np.exp(1j * np.asarray(theta, dtype=float)))

    @property
    def trailing_edge_angle(self):
        """Polar angle of the trailing edge [rad], or None for a blunt body."""
        if not self.kutta:
            return None
        return float(np.angle(self.a - self.center))


def circle(diameter=0.058):
    """A circular robot of the given diameter [m], centred at the origin."""
    if not np.isfinite(diameter) or diameter <= 0:
        raise GeometryError(f"circle diameter must be positive, got {diameter!r} m")
    return ConformalBody("circle", 0.5 * diameter, 0j, 0.0, False, float(diameter))


def _chord_and_thickness(a, eps):
    theta = np.linspace(0.0, np.pi, 20001)
    zeta = -eps * a + a * (1 + eps) * np.exp(1j * theta)
    z = zeta + a * a / zeta
    chord = 2 * a + a * (1 + 2 * eps) + a / (1 + 2 * eps)
    return chord, 2.0 * np.max(z.imag)


def solve_joukowski_parameters(chord, thickness):
    """Map parameters ``(a, eps)`` of a symmetric Joukowski foil.

    Parameters
    ----------
    chord, thickness : float
        Chord length and maximum thickness [m].

    Returns
    -------
    a : float
        Map parameter [m]; the circle has centre ``-eps*a`` and radius ``a(1+eps)``.
    eps : float
        Thickness parameter (dimensionless).
    """
    if not (np.isfinite(chord) and chord > 0):
        raise GeometryError(f"foil chord must be positive, got {chord!r} m")
    if not (np.isfinite(thickness) and 0 < thickness < 0.6 * chord):
        raise GeometryError(
            f"foil thickness must be in (0, 0.6*chord), got {thickness!r} m for chord {chord!r} m"
        )
    target = thickness / chord

    def ratio(eps):
        c, t = _chord_and_thickness(1.0, eps)
        return t / c - target

    eps = brentq(ratio, 1e-6, 5.0, xtol=1e-13)
    c1, _ = _chord_and_thickness(1.0, eps)
    return chord / c1, eps


def joukowski_foil(chord=0.192, thickness=0.038):
    """A symmetric Joukowski foil of the given chord and thickness.

    Parameters
    ----------
    chord : float
        Chord length [m].
    thickness : float
        Maximum thickness [m], in ``(0, 0.6 * chord)``.

    Returns
    -------
    ConformalBody
        A ``"joukowski"`` body with ``kutta=True`` and ``length = chord``; its
        trailing edge (polar angle 0) lies on the +x axis.

    Raises
    ------
    GeometryError
        If the chord is not positive or the thickness is out of range.
    """
    a, eps = solve_joukowski_parameters(chord, thickness)
    return ConformalBody("joukowski", a * (1 + eps), complex(-eps * a), a, True, float(chord))


def kutta_circulation(body: ConformalBody, speed, alpha):
    """Circulation that puts the stagnation point on the trailing edge.

    Parameters
    ----------
    body : ConformalBody
        A body with ``kutta=True``.
    speed : float or numpy.ndarray
        Free-stream speed ``Q`` [m/s].
    alpha : float or numpy.ndarray
        Angle of attack [rad].

    Returns
    -------
    float or numpy.ndarray
        ``Gamma = 4 pi Q R sin(alpha - theta_TE)`` [m^2/s], clockwise positive.
    """
    theta_te = body.trailing_edge_angle
    if theta_te is None:
        raise ValueError(f"body {body.name!r} has no trailing edge: give the circulation")
    return 4.0 * np.pi * speed * body.radius * np.sin(alpha - theta_te)


def _basis_zeta(body: ConformalBody, zeta, derivative=False):
    """Circle-plane basis velocities (or their zeta-derivatives), shape (3, ...)."""
    s = zeta - body.center
    r2 = body.radius**2
    theta_te = body.trailing_edge_angle
    if not derivative:
        wx = 1.0 - r2 / s**2
        wy = -1j - 1j * r2 / s**2
        vortex = 1j / (2.0 * np.pi * s)
    else:
        wx = 2.0 * r2 / s**3
        wy = 2j * r2 / s**3
        vortex = -1j / (2.0 * np.pi * s**2)
    if theta_te is not None:
        # Gamma = 4 pi R (Qs cos(theta_te) - Qc sin(theta_te)) folded into wx, wy
        k = 4.0 * np.pi * body.radius
        wx = wx - k * np.sin(theta_te) * vortex
        wy = wy + k * np.cos(theta_te) * vortex
        vortex = np.zeros_like(vortex)
    return np.stack([wx, wy, vortex])


def _basis_from_zeta(body: ConformalBody, zeta):
    zeta = np.asarray(zeta, dtype=complex)
    basis = _basis_zeta(body, zeta)
    if body.a == 0:
        return basis
    jac = body.dz_dzeta(zeta)
    near_cusp = np.abs(zeta - body.a) < 1e-9 * body.radius
    safe = np.where(near_cusp, 1.0, jac)
    out = basis / safe
    if np.any(near_cusp):
        # L'Hopital at the cusp: w_z -> w_zeta'(a) * a / 2
        limit = _basis_zeta(body, np.full(zeta.shape, body.a + 0j), derivative=True) * body.a / 2.0
        out = np.where(near_cusp, limit, out)
    return out
