"""The unsteady panel method as the true flow of a simulation (``truth.kind = "unsteady_panel"``).

:class:`UnsteadyTruth` runs :func:`~lateralline.flow.simulate_unsteady` once
for the study's whole motion and answers the same questions as
:class:`~lateralline.flow.TrueFlow` (``sensor_pressure``, ``field``,
``pressure_field``), at the sample time ``t`` (it is ``time_dependent``: the
study passes ``t``); ``speed`` and ``alpha`` are checked against the motion it
was run for.  Before ``t = 0`` the robot cruises steadily at ``alpha(0)``:
the sample at 0 is that steady flow.
"""

from __future__ import annotations

import numpy as np

from .._docstrings import fill
from ..bodies.panel import PanelBody
from ..constants import WATER_DENSITY
from ..errors import ConfigError
from .potential import gauge_pressure
from .truth import FLOW_ARGS
from .unsteady import Harmonic, RigidMotion
from .unsteady_solver import simulate_unsteady

__all__ = ["UnsteadyTruth"]

_T = """
t : float
    Sample time [s], one of ``sample_times``.
"""


class UnsteadyTruth:
    """The unsteady potential flow of a prescribed pitching motion, at a study's sample times.

    Parameters
    ----------
    body : PanelBody
        The robot's panels (a sharp trailing edge, or a blunt body).
    rotation : SinusoidalRotation
        ``alpha(t)`` (its amplitude, frequency and offset).
    speed : float
        Constant forward speed [m/s].
    sample_times : numpy.ndarray, shape (T,)
        Uniform sample times ``0, 1/fs, ...`` [s].
    sensor_theta : numpy.ndarray, shape (S,)
        Sensors' surface parameters on ``body`` [rad].
    points : numpy.ndarray of complex, shape (P,)
        Field points (outside the body) [m].
    pivot : complex
        Pitch axis in body coordinates [m].
    steps_per_sample : int
        Time steps of the panel method per sample interval.
    density : float
        [kg/m^3]
    circulation : float
        Clockwise circulation of a body without trailing edge [m^2/s] (Kelvin keeps it).
    progress : callable, optional
        Called as ``progress(k, n)`` after each time step of the panel method.
    """

    time_dependent = True

    def __init__(self, body: PanelBody, rotation, speed, sample_times, sensor_theta, points, pivot=0j,
                 steps_per_sample=4, density=WATER_DENSITY, circulation=0.0, progress=None):
        times = np.asarray(sample_times, dtype=float)
        if times.size < 2 or times[0] != 0.0 or not np.allclose(np.diff(times), times[1] - times[0]):
            raise ConfigError("the unsteady truth needs uniform sample times starting at 0")
        self.rotation, self.speed, self.density = rotation, float(speed), float(density)
        self.dt_sample, self.n = float(times[1] - times[0]), int(steps_per_sample)
        self.points = np.asarray(points, dtype=complex)
        motion = RigidMotion(alpha=Harmonic(mean=rotation.offset, amplitude=rotation.amplitude, frequency=rotation.frequency),
                             speed=Harmonic(mean=self.speed), pivot=complex(pivot))
        keep = self.n * np.arange(1, times.size)
        run = simulate_unsteady(body, motion, self.dt_sample / self.n, int(keep[-1]), start="steady",
                                density=density, keep=keep, circulation=circulation, progress=progress)
        self.run = run
        self._alpha0, self._circulation = float(rotation.alpha(0.0)), 0.0 if body.kutta else float(circulation)
        th = np.asarray(sensor_theta, dtype=float)
        p0 = gauge_pressure(np.abs(self._steady(body.surface_basis(th))), self.speed, density)
        self._sensor = np.vstack([p0, run.pressure_at(th)[keep - 1]])
        self._states = (None,) + run.states
        self._body = body
        self._fields = {}

    def _steady(self, basis):
        """The steady flow at alpha(0) from basis velocities (3, ...), ``w`` [m/s]."""
        q, a = self.speed, self._alpha0
        return q * np.cos(a) * basis[0] + q * np.sin(a) * basis[1] + self._circulation * basis[2]

    def _index(self, speed, alpha, t):
        k = int(round(t / self.dt_sample))
        if abs(k * self.dt_sample - t) > 1e-6 * self.dt_sample or not 0 <= k < self._sensor.shape[0]:
            raise ConfigError(f"the unsteady truth was run for the samples 0..{(self._sensor.shape[0] - 1) * self.dt_sample:g} s "
                              f"every {self.dt_sample:g} s, not t = {t!r} s")
        if abs(speed - self.speed) > 1e-9 * self.speed or abs(alpha - float(self.rotation.alpha(t))) > 1e-9:
            raise ConfigError(f"the unsteady truth was run for Q = {self.speed:g} m/s and the scenario's motion; asked for "
                              f"Q = {speed:g} m/s, alpha = {np.degrees(alpha):.4g} deg at t = {t:g} s")
        return k

    @fill(flow=FLOW_ARGS, t=_T)
    def sensor_pressure(self, speed, alpha, density=WATER_DENSITY, t=0.0):
        """Unsteady Bernoulli gauge pressure at the sensors.

        Parameters
        ----------
        {flow}
        {t}

        Returns
        -------
        numpy.ndarray, shape (S,)
            ``p - p_inf`` [Pa] (scaled from the run's density to ``density``).
        """
        return self._sensor[self._index(speed, alpha, t)] * (density / self.density)

    def field(self, speed, alpha, t=0.0):
        """Velocity at the field points relative to the translating body (the free stream far away), in body axes.

        Parameters
        ----------
        speed : float
            Free-stream speed Q [m/s].
        alpha : float
            Angle of attack [rad].
        t : float
            Sample time [s].

        Returns
        -------
        u, v : numpy.ndarray, shape (P,)
            [m/s]
        """
        k = self._index(speed, alpha, t)
        if k not in self._fields:
            if k == 0:
                w = self._steady(self._body.field_basis(self.points))
                self._fields[k] = (w.real, -w.imag)
            else:
                self._fields[k] = self._states[k].relative(self.points)
        return self._fields[k]

    @fill(flow=FLOW_ARGS, t=_T)
    def pressure_field(self, speed, alpha, density=WATER_DENSITY, t=0.0):
        """Not available: the unsteady pressure is computed on the surface only.

        Parameters
        ----------
        {flow}
        {t}

        Raises
        ------
        ConfigError
            Always (a joint (u, v, p) POD cannot be checked against this truth).
        """
        raise ConfigError("truth.kind = 'unsteady_panel' has no field pressure: use pod.formulation = 'components' or 'speed'")
