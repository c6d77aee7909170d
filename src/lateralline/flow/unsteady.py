"""Unsteady potential flow past any 2-D body in any rigid motion: a time-stepping panel method with a free wake.

The body is the steady method's :class:`~lateralline.bodies.panel.PanelBody`
(linear-vortex panels, stream-function boundary condition, the same
influence matrix, factorised once); see ``docs/unsteady.md`` for the
equations.  At every time step ``t_n = n dt``, in the body frame:

* the onset flow is ``-(V_p + Omega x (r - r_p))``, the body's velocity
  reversed (pivot ``r_p`` moving at ``V_p``, rotation rate ``Omega``); a
  uniform vorticity ``2 Omega`` filling the body keeps the fluid inside at
  rest in the body frame, so the sheet strength ``g`` stays the relative
  surface speed, as in the steady method;
* a trailing-edge wake panel of uniform strength ``gamma_w`` and length
  ``|onset at the trailing edge| dt`` along the trailing-edge bisector carries
  the vorticity shed during the step: the Kutta condition is continuity of
  the sheet strength into it (``g_0 + g_N = gamma_w``), Kelvin's theorem fixes
  its circulation (bound + wake = constant);
* afterwards the panel becomes a point vortex at its midpoint and every wake
  vortex moves with the local velocity (Adams-Bashforth 2, in the inertial
  frame; Krasny core ``delta`` between wake vortices);
* the surface pressure is the unsteady Bernoulli equation in the body frame,
  ``p - p_inf = rho (|V_b|^2 / 2 - |q|^2 / 2 - dPhi/dt)``, with ``Phi`` the
  perturbation potential on the surface (from a ray integral far upstream to
  the leading edge, then along the surface) and ``dPhi/dt`` its time
  derivative at body-fixed points (second-order backward difference).

Blunt bodies (no trailing edge) keep their circulation (Kelvin) and shed
nothing: the added-mass flow of any rigid motion.

Units: SI (m, s, m/s, Pa, N/m); angles in radians; circulation counter-clockwise
positive internally, reported as :attr:`UnsteadyResult.circulation`
(clockwise positive, like :meth:`PanelBody.circulation`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from ..bodies.panel_kernels import vortex_panel_velocity
from ..errors import ConfigError
from .unsteady_kernels import blob_velocity, patch_velocity, sheet_velocity

__all__ = ["Signal", "Harmonic", "RigidMotion", "FlowState", "UnsteadyResult"]


class Signal(Protocol):
    """A prescribed scalar time history with its rate (what :class:`RigidMotion` takes)."""

    def value(self, t):
        """Value at times ``t`` [s], shape as ``t``."""

    def rate(self, t):
        """Time derivative at times ``t`` [s], shape as ``t``."""


@dataclass(frozen=True)
class Harmonic:
    """``mean + amplitude * sin(2 pi frequency t + phase)``: a constant when ``amplitude`` is 0.

    Parameters
    ----------
    mean : float
        Mean value (units of the signal).
    amplitude : float
        Amplitude (units of the signal).
    frequency : float
        [Hz], non-negative.
    phase : float
        [rad]
    """

    mean: float = 0.0
    amplitude: float = 0.0
    frequency: float = 0.0
    phase: float = 0.0

    def __post_init__(self):
        vals = (self.mean, self.amplitude, self.frequency, self.phase)
        if not all(np.isfinite(v) for v in vals) or self.frequency < 0:
            raise ConfigError(f"a harmonic signal needs finite values and a non-negative frequency, got {self}")

    def value(self, t):
        """Value at times ``t`` [s], shape as ``t``."""
        return self.mean + self.amplitude * np.sin(2.0 * np.pi * self.frequency * np.asarray(t, dtype=float) + self.phase)

    def rate(self, t):
        """Time derivative at times ``t`` [s], shape as ``t`` [units/s]."""
        om = 2.0 * np.pi * self.frequency
        return self.amplitude * om * np.cos(om * np.asarray(t, dtype=float) + self.phase)


@dataclass(frozen=True)
class RigidMotion:
    """A rigid motion of the body through water at rest: pitch about a pivot, surge and heave.

    In the inertial frame the pivot moves with velocity ``(-Q(t), dh/dt)``
    (the body swims towards -X, so the relative stream is along +X) and the
    body is pitched nose-up by ``alpha(t)`` (its x axis at angle
    ``-alpha`` from X).  With ``Q`` and ``alpha`` constant and no heave this is
    the steady flow of :meth:`PanelBody.solve` at angle of attack ``alpha``.

    Parameters
    ----------
    alpha : Signal
        Pitch angle = geometric angle of attack [rad] and its rate [rad/s].
    speed : Signal
        Forward speed ``Q`` [m/s] (surge when it varies).
    heave : Signal
        Heave ``h`` [m], upward positive, and its rate [m/s].
    pivot : complex
        Pitch axis in body coordinates [m] (the body's own coordinates, e.g.
        0 for the chord's midpoint of :func:`~lateralline.bodies.panel.panel_body`
        with ``chord``).
    """

    alpha: Signal = field(default_factory=Harmonic)
    speed: Signal = field(default_factory=lambda: Harmonic(mean=1.0))
    heave: Signal = field(default_factory=Harmonic)
    pivot: complex = 0j

    def kinematics(self, t):
        """Body-frame kinematics at time ``t``.

        Parameters
        ----------
        t : float
            Time [s].

        Returns
        -------
        alpha : float
            Pitch angle [rad].
        v_pivot : complex
            Pivot velocity in body axes, ``u + i v`` [m/s].
        omega : float
            Rotation rate, counter-clockwise positive (``-d alpha / dt``) [rad/s].
        speed : float
            ``Q(t)`` [m/s].
        """
        alpha = float(self.alpha.value(t))
        speed = float(self.speed.value(t))
        v_inertial = -speed + 1j * float(self.heave.rate(t))
        return alpha, v_inertial * np.exp(1j * alpha), -float(self.alpha.rate(t)), speed


@dataclass(frozen=True, eq=False)
class FlowState:
    """Everything the flow field of one time step needs (kept by ``simulate_unsteady(..., keep=...)``).

    Parameters
    ----------
    time : float
        [s]
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Panel nodes, body coordinates [m].
    g : numpy.ndarray, shape (N + 1,)
        Sheet strengths (relative surface speed along the counter-clockwise tangent) [m/s].
    v_pivot : complex
        Pivot velocity in body axes [m/s].
    omega : float
        Rotation rate, counter-clockwise positive [rad/s].
    pivot : complex
        Pivot in body coordinates [m].
    te_panel : numpy.ndarray of complex, shape (2,)
        Ends of the trailing-edge wake panel [m] (equal for a blunt body).
    te_strength : float
        Its uniform strength, counter-clockwise positive [m/s].
    wake : numpy.ndarray of complex, shape (K,)
        Wake vortices, body coordinates [m].
    wake_gamma : numpy.ndarray, shape (K,)
        Their circulations, counter-clockwise positive [m^2/s].
    alpha : float
        Pitch [rad]: body axes are at ``-alpha`` from the inertial ones.
    origin : complex
        Inertial position of the body-frame origin [m] (the pivot starts at 0).
    """

    time: float
    nodes: np.ndarray
    g: np.ndarray
    v_pivot: complex
    omega: float
    pivot: complex
    te_panel: np.ndarray
    te_strength: float
    wake: np.ndarray
    wake_gamma: np.ndarray
    alpha: float = 0.0
    origin: complex = 0j

    def to_inertial(self, z):
        """Inertial positions of body-frame points ``z`` (M,), complex [m]."""
        return self.origin + np.asarray(z, dtype=complex) * np.exp(-1j * self.alpha)

    def perturbation(self, z, core=0.0):
        """Perturbation velocity (fluid at rest at infinity) at points off the body, in body axes.

        Parameters
        ----------
        z : array_like of complex, shape (M,)
            Points in body coordinates [m], outside the body and off the wake panel.
        core : float
            Krasny core of the wake vortices [m].

        Returns
        -------
        numpy.ndarray of complex, shape (M,)
            ``w = u - i v`` [m/s].
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        w = sheet_velocity(z, self.nodes, self.g) + blob_velocity(z, self.wake, self.wake_gamma, core)
        if self.omega != 0.0:
            w = w + 2.0 * self.omega * patch_velocity(z, self.nodes)
        if self.te_strength != 0.0:
            ca, cb = vortex_panel_velocity(z, self.te_panel)
            w = w + self.te_strength * (ca + cb)[:, 0]
        return w

    def relative(self, z, rotating=False):
        """Velocity relative to the body, in body axes.

        Parameters
        ----------
        z : array_like of complex, shape (M,)
            Points in body coordinates [m].
        rotating : bool
            Include the rotating frame's ``-Omega x (r - r_p)``; False: the
            velocity relative to the translating pivot (the free stream far away).

        Returns
        -------
        u, v : numpy.ndarray, shape (M,)
            [m/s]
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        vel = np.conj(self.perturbation(z)) - self.v_pivot
        if rotating:
            vel = vel - 1j * self.omega * (z - self.pivot)
        return vel.real, vel.imag


@dataclass(frozen=True, eq=False)
class UnsteadyResult:
    """What :func:`simulate_unsteady` computed, at the times ``t_n = n dt``, ``n = 1..T``.

    Parameters
    ----------
    times : numpy.ndarray, shape (T,)
        [s]
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Surface points (panel nodes) in body coordinates [m].
    theta : numpy.ndarray, shape (N + 1,)
        Their surface parameters (as :attr:`PanelBody.node_theta`) [rad].
    pressure : numpy.ndarray, shape (T, N + 1)
        Gauge pressure ``p - p_inf`` at the nodes [Pa].
    cp : numpy.ndarray, shape (T, N + 1)
        ``pressure / (rho Q(t)^2 / 2)``.
    surface_speed : numpy.ndarray, shape (T, N + 1)
        Relative tangential velocity ``g`` along the counter-clockwise tangent [m/s].
    potential : numpy.ndarray, shape (T, N + 1)
        Perturbation potential ``Phi`` at the nodes [m^2/s].
    dphi_dt : numpy.ndarray, shape (T, N + 1)
        Its time derivative at body-fixed points [m^2/s^2].
    force : numpy.ndarray of complex, shape (T,)
        Pressure force on the body in body axes, ``Fx + i Fy`` [N/m].
    lift, drag : numpy.ndarray, shape (T,)
        Force normal to and along the mean stream (inertial +Y and +X) [N/m].
    moment : numpy.ndarray, shape (T,)
        Pitching moment about the pivot, nose-up positive [N].
    circulation : numpy.ndarray, shape (T,)
        Bound circulation, clockwise positive [m^2/s].
    wake_circulation : numpy.ndarray, shape (T,)
        Total circulation of the wake (panel and vortices), clockwise positive [m^2/s].
    alpha, speed : numpy.ndarray, shape (T,)
        The motion's pitch [rad] and speed [m/s].
    wake : numpy.ndarray of complex, shape (K,)
        Final wake vortex positions, body coordinates at the last time [m].
    wake_gamma : numpy.ndarray, shape (K,)
        Their circulations, clockwise positive [m^2/s].
    chord : float
        Reference length [m].
    density : float
        [kg/m^3]
    seconds_per_step : float
        Mean wall time of one step [s].
    v_pivot : numpy.ndarray of complex, shape (T,)
        Pivot velocity in body axes [m/s].
    omega : numpy.ndarray, shape (T,)
        Rotation rate, counter-clockwise positive [rad/s].
    pivot : complex
        Pivot in body coordinates [m].
    tangent : numpy.ndarray of complex, shape (N + 1,)
        Unit counter-clockwise tangent at the nodes (:attr:`PanelBody.node_tangent`).
    states : tuple of FlowState
        The full flow at the steps asked for by ``keep`` (empty by default).
    """

    times: np.ndarray
    nodes: np.ndarray
    theta: np.ndarray
    pressure: np.ndarray
    cp: np.ndarray
    surface_speed: np.ndarray
    potential: np.ndarray
    dphi_dt: np.ndarray
    force: np.ndarray
    lift: np.ndarray
    drag: np.ndarray
    moment: np.ndarray
    circulation: np.ndarray
    wake_circulation: np.ndarray
    alpha: np.ndarray
    speed: np.ndarray
    wake: np.ndarray
    wake_gamma: np.ndarray
    chord: float
    density: float
    seconds_per_step: float
    v_pivot: np.ndarray
    omega: np.ndarray
    pivot: complex
    tangent: np.ndarray
    states: tuple = ()

    @property
    def cl(self):
        """Lift coefficient ``lift / (rho Q^2 c / 2)``, shape (T,)."""
        return self.lift / (0.5 * self.density * self.speed ** 2 * self.chord)

    @property
    def cm(self):
        """Nose-up moment coefficient about the pivot ``moment / (rho Q^2 c^2 / 2)``, shape (T,)."""
        return self.moment / (0.5 * self.density * self.speed ** 2 * self.chord ** 2)

    def pressure_at(self, theta):
        """Gauge pressure at surface points (e.g. sensors).

        The relative velocity (``g`` along the node tangents) and ``dPhi/dt``
        linear between nodes, the body velocity at the point itself: in the
        steady limit the pressure of :meth:`PanelBody.surface_basis`.

        Parameters
        ----------
        theta : array_like of float, shape (S,)
            Surface parameters [rad] (as the steady body's ``surface_point``).

        Returns
        -------
        numpy.ndarray, shape (T, S)
            ``p - p_inf`` [Pa].
        """
        th = np.mod(np.asarray(theta, dtype=float), 2.0 * np.pi)
        z = np.interp(th, self.theta, self.nodes.real) + 1j * np.interp(th, self.theta, self.nodes.imag)
        q = self.surface_speed * np.conj(self.tangent)[None, :]
        g2 = np.stack([np.abs(np.interp(th, self.theta, row.real) + 1j * np.interp(th, self.theta, row.imag)) ** 2 for row in q])
        dphi = np.stack([np.interp(th, self.theta, row) for row in self.dphi_dt])
        vb = self.v_pivot[:, None] + 1j * self.omega[:, None] * (z[None, :] - self.pivot)
        return self.density * (0.5 * np.abs(vb) ** 2 - 0.5 * g2 - dphi)

