"""Potential flow past a body: basis fields combined for any flow condition, and Bernoulli's pressure.

Every body provides three *basis fields* (:meth:`Body.field_basis`): the
complex velocity ``w = u - i v`` of a unit free stream along ``x``, along
``y`` (each with its Kutta circulation if the body has a trailing edge) and
of a unit clockwise circulation.  Because the Kutta circulation is itself
linear in ``(Q cos alpha, Q sin alpha)``, the field of any flow condition is
``Q cos(alpha) w_x + Q sin(alpha) w_y + Gamma_0 w_Gamma``: a whole snapshot
library costs three field evaluations.  The closed forms of the conformal
bodies are in :mod:`lateralline.bodies.conformal`, the panel method's in
:mod:`lateralline.bodies.panel`.

Units: metres, m/s, pascals, kg/m^3; angles in radians.
"""

from __future__ import annotations

import numpy as np

from ..bodies import Body
from ..constants import WATER_DENSITY

__all__ = [
    "basis_fields",
    "combine_basis",
    "complex_velocity",
    "surface_complex_velocity",
    "gauge_pressure",
    "pressure_coefficient",
]

def basis_fields(body: Body, z):
    """The three basis complex-velocity fields at physical points.

    Delegates to ``body.field_basis(z)``: any body with that method (a
    :class:`~lateralline.bodies.panel.PanelBody` too) works here and downstream.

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


def complex_velocity(body: Body, z, speed, alpha, circulation=0.0):
    """Complex velocity ``w = u - i v`` at physical points.

    Parameters
    ----------
    body : Body
        Any body.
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


def surface_complex_velocity(body: Body, theta, speed, alpha, circulation=0.0):
    """Complex velocity at surface points given by polar angle ``theta`` [rad].

    Delegates to ``body.surface_basis(theta)``; for a :class:`ConformalBody`
    exact on the surface (no inverse map), including the trailing-edge cusp.
    Shapes as in :func:`complex_velocity` with ``theta`` in place of ``z``.

    Parameters
    ----------
    body : Body
        Any body.
    theta : array_like of float, shape (...)
        Surface parameters [rad]: circle-plane polar angles of a
        :class:`ConformalBody`, ``2 pi`` x arc-length fraction of a panel body.
    speed, alpha, circulation : float or array_like
        The flow conditions, as in :func:`complex_velocity` [m/s, rad, m^2/s].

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
