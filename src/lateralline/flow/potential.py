"""Closed-form potential flow past a :class:`~lateralline.geometry.ConformalBody`.

Complex potential of the thesis' eq. 4.1 in the circle plane,

    F(zeta) = Q (zeta - zeta_c) e^{-i alpha} + Q R^2 e^{i alpha} / (zeta - zeta_c)
              + i Gamma / (2 pi) ln(zeta - zeta_c),

(Gamma positive clockwise), its derivative

    w_zeta = Q [e^{-i alpha} - R^2 e^{i alpha} / (zeta - zeta_c)^2] + i Gamma / (2 pi (zeta - zeta_c))

(eq. 4.2 with its sign typo corrected, see ``shared/notes/physics.md``), and
the physical complex velocity ``w = u - i v = w_zeta / (dz/dzeta)``.

Because the Kutta circulation ``Gamma = 4 pi Q R sin(alpha - theta_TE)`` is
itself linear in ``(Q cos alpha, Q sin alpha)``, every field is the
combination ``Q cos(alpha) w_x + Q sin(alpha) w_y + Gamma_0 w_Gamma`` of three
*basis fields*; a whole snapshot library therefore costs three field
evaluations (:func:`basis_fields`).

Units: metres, m/s, pascals, kg/m^3; angles in radians.
"""

from __future__ import annotations

import numpy as np

from .geometry import ConformalBody

__all__ = [
    "WATER_DENSITY",
    "kutta_circulation",
    "basis_fields",
    "combine_basis",
    "complex_velocity",
    "surface_complex_velocity",
    "gauge_pressure",
    "pressure_coefficient",
]

#: Density of water [kg/m^3].
WATER_DENSITY = 1000.0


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


def basis_fields(body: ConformalBody, z):
    """The three basis complex-velocity fields at physical points.

    Delegates to ``body.field_basis(z)``: any body with that method (a
    :class:`~lateralline.panel.PanelBody` too) works here and downstream.

    Parameters
    ----------
    body : ConformalBody or PanelBody
    z : array_like of complex, shape (...)
        Physical points outside or on the body [m].

    Returns
    -------
    numpy.ndarray of complex, shape (3, ...)
        ``w_x`` (unit flow along +x, with its Kutta circulation), ``w_y``
        (unit flow along +y, with its Kutta circulation) and ``w_Gamma`` (unit
        clockwise circulation without free stream; zero for a Kutta body).
        The field for ``(Q, alpha, Gamma_0)`` is
        ``Q cos(alpha) w_x + Q sin(alpha) w_y + Gamma_0 w_Gamma`` [1/m for w_Gamma].
    """
    return body.field_basis(z)


def combine_basis(basis, speed, alpha, circulation=0.0):
    """Complex velocity of given flow conditions from the three basis fields.

    Parameters
    ----------
    basis : numpy.ndarray of complex, shape (3, ...)
        ``w_x``, ``w_y`` (dimensionless) and ``w_Gamma`` [1/m] as returned by
        :func:`basis_fields`.
    speed : float or array_like, shape (m,)
        Free-stream speed ``Q`` [m/s].
    alpha : float or array_like, shape (m,)
        Angle of attack [rad], counter-clockwise from the body x axis.
    circulation : float or array_like, shape (m,)
        Circulation ``Gamma_0`` [m^2/s] (clockwise positive) multiplying
        ``w_Gamma``; no effect for a Kutta body, whose ``w_Gamma`` is zero.

    Returns
    -------
    numpy.ndarray of complex, shape (m, ...) or (...)
        ``w = u - i v = Q cos(alpha) w_x + Q sin(alpha) w_y + Gamma_0 w_Gamma``
        [m/s]; the leading axes are the broadcast shape of ``speed``,
        ``alpha`` and ``circulation`` (none when all are scalars).
    """
    speed, alpha, gam = np.broadcast_arrays(
        np.asarray(speed, dtype=float), np.asarray(alpha, dtype=float), np.asarray(circulation, dtype=float)
    )
    flat = basis.reshape(3, -1)
    w = (
        (speed * np.cos(alpha)).reshape(-1, 1) * flat[0]
        + (speed * np.sin(alpha)).reshape(-1, 1) * flat[1]
        + gam.reshape(-1, 1) * flat[2]
    )
    return w.reshape(speed.shape + basis.shape[1:])


def complex_velocity(body: ConformalBody, z, speed, alpha, circulation=0.0):
    """Complex velocity ``w = u - i v`` at physical points.

    Parameters
    ----------
    body : ConformalBody
    z : array_like of complex, shape (...)
        Physical points [m].
    speed : float or array_like, shape (m,)
        Free-stream speed ``Q`` [m/s].
    alpha : float or array_like, shape (m,)
        Angle of attack [rad], counter-clockwise from the body x axis.
    circulation : float
        Circulation [m^2/s] (clockwise positive) for a body without a trailing
        edge; ignored for a Kutta body, whose circulation is set by the Kutta
        condition.

    Returns
    -------
    numpy.ndarray of complex, shape (m, ...) or (...)
        Leading axis over the flow conditions when ``speed``/``alpha`` are arrays.
    """
    return combine_basis(basis_fields(body, z), speed, alpha, circulation)


def surface_complex_velocity(body: ConformalBody, theta, speed, alpha, circulation=0.0):
    """Complex velocity at surface points given by polar angle ``theta`` [rad].

    Delegates to ``body.surface_basis(theta)``; for a :class:`ConformalBody`
    exact on the surface (no inverse map), including the trailing-edge cusp.
    Shapes as in :func:`complex_velocity` with ``theta`` in place of ``z``.

    Parameters
    ----------
    body : ConformalBody or PanelBody
    theta : array_like of float, shape (...)
        Surface parameters [rad]: circle-plane polar angles of a
        :class:`ConformalBody`, ``2 pi`` x arc-length fraction of a panel body.
    speed : float or array_like, shape (m,)
        Free-stream speed ``Q`` [m/s].
    alpha : float or array_like, shape (m,)
        Angle of attack [rad], counter-clockwise from the body x axis.
    circulation : float
        Circulation [m^2/s] (clockwise positive) for a body without a trailing
        edge; ignored for a Kutta body, whose circulation is set by the Kutta
        condition.

    Returns
    -------
    numpy.ndarray of complex, shape (m, ...) or (...)
        ``w = u - i v`` on the surface [m/s]; leading axis over the flow
        conditions when ``speed``/``alpha`` are arrays.
    """
    return combine_basis(body.surface_basis(theta), speed, alpha, circulation)


def gauge_pressure(speed_local, speed_free, density=WATER_DENSITY):
    """Quasi-steady Bernoulli gauge pressure ``p - p_inf = rho (Q^2 - |w|^2) / 2`` [Pa].

    Parameters
    ----------
    speed_local : float or array_like, shape (...)
        Local flow speed ``|w|`` [m/s].
    speed_free : float or array_like, broadcastable to ``speed_local``
        Free-stream speed ``Q`` [m/s].
    density : float
        Fluid density ``rho`` [kg/m^3].

    Returns
    -------
    float or numpy.ndarray, broadcast shape of the speeds
        Gauge pressure [Pa].
    """
    return 0.5 * density * (np.asarray(speed_free) ** 2 - np.asarray(speed_local) ** 2)


def pressure_coefficient(speed_local, speed_free):
    """Pressure coefficient ``C_p = 1 - |w|^2 / Q^2`` (dimensionless).

    Parameters
    ----------
    speed_local : float or array_like, shape (...)
        Local flow speed ``|w|`` [m/s].
    speed_free : float or array_like, broadcastable to ``speed_local``
        Free-stream speed ``Q`` [m/s], non-zero.

    Returns
    -------
    float or numpy.ndarray, broadcast shape of the speeds
        ``C_p`` (dimensionless): 1 at a stagnation point, 0 where ``|w| = Q``.
    """
    return 1.0 - (np.asarray(speed_local) / np.asarray(speed_free)) ** 2
