"""The discrete PID angle-of-attack controller (thesis eq. 5.4) and the stability of the sampled loop.

Controller: ``T_c = K_1 e + K_2 sum(e) dt + K_3 (e_k - e_{k-1}) / dt`` on the
sampled error ``e = alpha_des - alpha_est``, held constant between samples
(zero-order hold).
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import expm

from ..checks import check_number
from ..errors import ConfigError
from .plant import RotationDynamics

__all__ = ["PIDController", "closed_loop_poles", "check_stability"]


class PIDController:
    """Discrete PID (eq. 5.4) with zero-order hold, optional torque limit and anti-windup.

    Parameters
    ----------
    kp : float
        ``K_1`` [N m / rad].
    ki : float
        ``K_2`` [N m / (rad s)].
    kd : float
        ``K_3`` [N m s / rad].
    dt : float
        Sample interval [s].
    torque_limit : float
        Largest torque magnitude [N m] (``inf``: none).  While saturated the
        integral is not accumulated (conditional-integration anti-windup).
    """

    def __init__(self, kp, ki=0.0, kd=0.0, *, dt, torque_limit=np.inf):
        self.kp = check_number("kp", kp)
        self.ki = check_number("ki", ki)
        self.kd = check_number("kd", kd)
        self.dt = check_number("controller time step [s]", dt, positive=True)
        self.torque_limit = float(torque_limit)
        if not self.torque_limit > 0:
            raise ConfigError(f"torque limit must be positive, got {torque_limit!r}")
        self.reset()

    def reset(self):
        """Zero the integral and forget the previous error."""
        self.integral = 0.0
        self._previous = None

    def step(self, error):
        """Torque for one sampled error.

        Parameters
        ----------
        error : float
            ``alpha_des - alpha_est`` [rad].

        Returns
        -------
        float
            ``T_c`` [N m], held until the next sample.  The first sample has no
            derivative term (no previous error).
        """
        e = float(error)
        if not np.isfinite(e):
            raise ConfigError(f"controller error must be finite, got {error!r}")
        deriv = 0.0 if self._previous is None else (e - self._previous) / self.dt
        integral = self.integral + e * self.dt
        u = self.kp * e + self.ki * integral + self.kd * deriv
        if abs(u) > self.torque_limit:
            u = float(np.sign(u) * self.torque_limit)
        else:
            self.integral = integral
        self._previous = e
        return u


def closed_loop_poles(dynamics: RotationDynamics, controller: PIDController, speed):
    """Poles of the sampled loop with perfect angle feedback and no saturation.

    The state is ``(alpha_k, Omega_k, integral_{k-1}, e_{k-1})``; the plant is
    discretised exactly under zero-order hold.

    Parameters
    ----------
    dynamics : RotationDynamics
    controller : PIDController
    speed : float
        Flow speed [m/s].

    Returns
    -------
    numpy.ndarray of complex, shape (2 + [ki != 0] + [kd != 0],)
        Eigenvalues of the one-step map; stable iff all have magnitude < 1.
    """
    a, b = dynamics.matrices(speed)
    dt = controller.dt
    aug = np.zeros((3, 3))
    aug[:2, :2], aug[:2, 2] = a * dt, b * dt
    phi = expm(aug)
    ad, bd = phi[:2, :2], phi[:2, 2]
    kp, ki, kd = controller.kp, controller.ki, controller.kd
    # e_k = -alpha_k; I_k = I_{k-1} + e_k dt; u_k = kp e_k + ki I_k + kd (e_k - e_{k-1}) / dt
    u_row = np.array([-kp - ki * dt - kd / dt, 0.0, ki, -kd / dt])
    m = np.zeros((4, 4))
    m[:2, :2] = ad
    m[:2, :] += np.outer(bd, u_row)
    m[2] = [-dt, 0.0, 1.0, 0.0]
    m[3] = [-1.0, 0.0, 0.0, 0.0]
    # without an integral (derivative) term that state does not act on the loop: drop its
    # pole (1, resp. 0), which would otherwise be reported as marginally stable
    keep = [0, 1] + ([2] if ki != 0 else []) + ([3] if kd != 0 else [])
    m = m[np.ix_(keep, keep)]
    return np.linalg.eigvals(m)


def check_stability(dynamics: RotationDynamics, controller: PIDController, speed):
    """Raise if the gains destabilise the sampled loop at this speed.

    Parameters
    ----------
    dynamics : RotationDynamics
    controller : PIDController
    speed : float
        [m/s]

    Returns
    -------
    float
        The largest pole magnitude (below 1).

    Raises
    ------
    ConfigError
        Naming the gains and the largest pole magnitude if it is 1 or more.
    """
    rho = float(np.abs(closed_loop_poles(dynamics, controller, speed)).max())
    if rho >= 1.0 - 1e-12:
        raise ConfigError(
            f"PID gains kp={controller.kp:g}, ki={controller.ki:g}, kd={controller.kd:g} at dt={controller.dt:g} s "
            f"give an unstable closed loop at Q={speed:g} m/s (largest pole magnitude {rho:.4g} >= 1)"
        )
    return rho
