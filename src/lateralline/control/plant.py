"""Rotational dynamics of the robot in a uniform stream (thesis eq. 5.1-5.3).

Plant (eq. 5.1-5.3), with ``Omega`` counter-clockwise and ``alpha' = -Omega``::

    J Omega' = T_p - T_c,   T_p = C_p alpha Q^2 - K_p Omega,   alpha' = -Omega

which is the linear second-order system ``J alpha'' + K_p alpha' + C_p Q^2 alpha = T_c``.
The thesis gives ``C_p = 1`` and ``K_p = 1`` (SI: N m per rad per (m/s)^2 and
N m s per rad) but no inertia ``J``;
:func:`lateralline.bodies.prism_inertia` estimates one from the body's
cross-section and its added inertia.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from ..checks import check_number
from ..errors import ConfigError

__all__ = ["RotationDynamics"]


@dataclass(frozen=True)
class RotationDynamics:
    """The robot's rotation in a uniform stream (eq. 5.1-5.3).

    Parameters
    ----------
    inertia : float
        ``J``, moment of inertia including added inertia [kg m^2].
    moment_coeff : float
        ``C_p`` [N m s^2 / (m^2 rad)] (thesis: 1).
    damping : float
        ``K_p`` [N m s / rad] (thesis: 1).
    """

    inertia: float
    moment_coeff: float = 1.0
    damping: float = 1.0

    def __post_init__(self):
        check_number("inertia J [kg m^2]", self.inertia, positive=True)
        check_number("moment coefficient C_p", self.moment_coeff)
        check_number("damping K_p", self.damping)

    def matrices(self, speed):
        """Continuous state-space matrices for the state ``(alpha, Omega)`` and input ``T_c``.

        Parameters
        ----------
        speed : float
            Flow speed Q [m/s].

        Returns
        -------
        a : numpy.ndarray, shape (2, 2)
        b : numpy.ndarray, shape (2,)
        """
        j, c, k = self.inertia, self.moment_coeff, self.damping
        a = np.array([[0.0, -1.0], [c * speed**2 / j, -k / j]])
        b = np.array([0.0, -1.0 / j])
        return a, b

    def derivative(self, state, torque, speed):
        """``(alpha', Omega')`` at a state.

        Parameters
        ----------
        state : numpy.ndarray, shape (2,)
            ``(alpha [rad], Omega [rad/s])``.
        torque : float
            Control torque ``T_c`` [N m].
        speed : float
            Flow speed [m/s].

        Returns
        -------
        numpy.ndarray, shape (2,)
        """
        alpha, omega = state
        t_p = self.moment_coeff * alpha * speed**2 - self.damping * omega
        return np.array([-omega, (t_p - torque) / self.inertia])

    def advance(self, state, torque, speed, dt):
        """Integrate over ``dt`` with the torque held constant.

        Uses LSODA (switching to BDF when stiff: the plant's fast pole
        ``-K_p / J`` is hundreds per second for a small robot) with the exact
        Jacobian, relative tolerance 1e-9 and absolute tolerance 1e-12.

        Parameters
        ----------
        state : numpy.ndarray, shape (2,)
            ``(alpha [rad], Omega [rad/s])`` at the start.
        torque : float
            [N m], held over the interval.
        speed : float
            [m/s]
        dt : float
            [s]

        Returns
        -------
        numpy.ndarray, shape (2,)
            The state at the end.
        """
        if not dt > 0:
            raise ConfigError(f"time step must be positive, got {dt!r} s")
        a, _ = self.matrices(speed)
        sol = solve_ivp(
            lambda _t, y: self.derivative(y, torque, speed), (0.0, dt), np.asarray(state, dtype=float),
            method="LSODA", jac=lambda _t, _y: a, rtol=1e-9, atol=1e-12,
        )
        if not sol.success:
            raise RuntimeError(f"ODE solver failed: {sol.message}")
        return sol.y[:, -1]
