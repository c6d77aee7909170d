"""Rotational dynamics of the robot and the PID angle-of-attack controller (thesis eq. 5.1-5.4).

Plant (eq. 5.1-5.3), with ``Omega`` counter-clockwise and ``alpha' = -Omega``::

    J Omega' = T_p - T_c,   T_p = C_p alpha Q^2 - K_p Omega,   alpha' = -Omega

which is the linear second-order system ``J alpha'' + K_p alpha' + C_p Q^2 alpha = T_c``.
The thesis gives ``C_p = 1`` and ``K_p = 1`` (SI: N m per rad per (m/s)^2 and
N m s per rad) but no inertia ``J``; :func:`foil_inertia` estimates one from
the body's cross-section and its added inertia.

Controller (eq. 5.4): ``T_c = K_1 e + K_2 sum(e) dt + K_3 (e_k - e_{k-1}) / dt``
on the sampled error ``e = alpha_des - alpha_est``, held constant between
samples (zero-order hold).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from .errors import ConfigError
from .potential import WATER_DENSITY

__all__ = ["RotationDynamics", "PIDController", "foil_inertia", "closed_loop_poles", "check_stability"]


def _finite(name, value, positive=False, nonnegative=False):
    v = float(value)
    if not np.isfinite(v) or (positive and v <= 0) or (nonnegative and v < 0):
        need = "positive" if positive else "non-negative" if nonnegative else "finite"
        raise ConfigError(f"{name} must be a {need} number, got {value!r}")
    return v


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
        _finite("inertia J [kg m^2]", self.inertia, positive=True)
        _finite("moment coefficient C_p", self.moment_coeff)
        _finite("damping K_p", self.damping)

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


def foil_inertia(outline, span, *, body_density=WATER_DENSITY, fluid_density=WATER_DENSITY):
    """Moment of inertia of a neutrally buoyant prism about the origin, plus added inertia.

    The body's part is the polar second moment of area of the cross-section
    (exact for the polygon) times density and span.  The added inertia in
    rotation is that of the ellipse with the same length and thickness,
    ``pi rho (a^2 - b^2)^2 / 8`` per unit span (semi-axes ``a``, ``b``): exact
    for an ellipse, an approximation for other sections.

    Parameters
    ----------
    outline : numpy.ndarray of complex, shape (n,)
        Closed counter-clockwise cross-section [m] (e.g. ``body.outline()``).
    span : float
        Extent of the prism normal to the plane [m].
    body_density, fluid_density : float
        [kg/m^3]

    Returns
    -------
    body : float
        Rigid-body inertia [kg m^2].
    added : float
        Added inertia [kg m^2].
    """
    span = _finite("span [m]", span, positive=True)
    z = np.asarray(outline, dtype=complex)
    x, y = z.real, z.imag
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cross = x * yn - xn * y
    polar = ((x**2 + x * xn + xn**2 + y**2 + y * yn + yn**2) * cross).sum() / 12.0
    if not polar > 0:
        raise ConfigError("the outline must be a closed counter-clockwise polygon")
    a = 0.5 * (x.max() - x.min())
    b = 0.5 * (y.max() - y.min())
    added = np.pi * fluid_density * (a**2 - b**2) ** 2 / 8.0
    return float(body_density * polar * span), float(added * span)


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
        self.kp = _finite("kp", kp)
        self.ki = _finite("ki", ki)
        self.kd = _finite("kd", kd)
        self.dt = _finite("controller time step [s]", dt, positive=True)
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
