"""The true flow of a simulation: what the sensors and the field really see, and how the robot moves.

:class:`TrueFlow` is the closed-form (or panel-method) potential flow at any
``(Q, alpha)``; :class:`SinusoidalRotation` is the chapter-4 rotation of the
robot.  The studies sample the truth at the true ``alpha(t)``; the filter
never sees it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._docstrings import fill
from ..bodies import Body
from ..constants import WATER_DENSITY
from ..errors import ConfigError
from .potential import basis_fields, combine_basis, gauge_pressure, surface_complex_velocity

__all__ = ["TrueFlow", "SinusoidalRotation", "FLOW_ARGS"]

#: The parameters of every true flow's pressure methods (docstring text).
FLOW_ARGS = """
speed, alpha : float
    Flow condition: free-stream speed Q [m/s] and angle of attack [rad].
density : float
    Fluid density [kg/m^3].
"""


class TrueFlow:
    """Closed-form flow at the field points and sensors, for any ``(Q, alpha)``.

    Parameters
    ----------
    body : Body
        The robot body (its basis fields are the truth).
    points : numpy.ndarray of complex, shape (P,)
        Field points [m].
    sensor_theta : numpy.ndarray, shape (N,)
        Surface parameters of the sensors [rad].
    circulation : float
        [m^2/s], for a body without trailing edge.
    """

    def __init__(self, body: Body, points, sensor_theta, circulation=0.0):
        self.body = body
        self.circulation = circulation
        self._field = basis_fields(body, points)
        self._theta = np.asarray(sensor_theta, dtype=float)

    def field(self, speed, alpha):
        """Velocity at the field points.

        Parameters
        ----------
        speed : float
            Free-stream speed Q [m/s].
        alpha : float
            Angle of attack [rad].

        Returns
        -------
        u, v : numpy.ndarray, shape (P,)
            Body-frame velocity components [m/s].
        """
        w = combine_basis(self._field, speed, alpha, self.circulation)
        return w.real, -w.imag

    @fill(flow=FLOW_ARGS)
    def pressure_field(self, speed, alpha, density=WATER_DENSITY):
        """Quasi-steady Bernoulli gauge pressure at the field points.

        Parameters
        ----------
        {flow}

        Returns
        -------
        numpy.ndarray, shape (P,)
            ``p - p_inf`` [Pa], ``rho (Q^2 - |w|^2) / 2`` from the field speed.
        """
        u, v = self.field(speed, alpha)
        return gauge_pressure(np.hypot(u, v), speed, density)

    @fill(flow=FLOW_ARGS)
    def sensor_pressure(self, speed, alpha, density=WATER_DENSITY):
        """Quasi-steady Bernoulli gauge pressure at the sensors.

        Parameters
        ----------
        {flow}

        Returns
        -------
        numpy.ndarray, shape (N,)
            ``p - p_inf`` [Pa] from the closed-form wall speed at each
            sensor's angle.
        """
        w = surface_complex_velocity(self.body, self._theta, speed, alpha, self.circulation)
        return gauge_pressure(np.abs(w), speed, density)


@dataclass(frozen=True)
class SinusoidalRotation:
    """The robot's rotation in the stream: angle of attack ``alpha(t) = offset + amplitude * sin(2 pi f t)``.

    Parameters
    ----------
    amplitude : float
        [rad]
    frequency : float
        [Hz]
    offset : float
        [rad]
    """

    amplitude: float
    frequency: float
    offset: float = 0.0

    def __post_init__(self):
        if not np.isfinite(self.amplitude) or not np.isfinite(self.frequency) or self.frequency < 0:
            raise ConfigError(f"motion needs a finite amplitude and a non-negative frequency, got {self}")

    def alpha(self, t):
        """Angle of attack [rad] at times ``t`` [s]."""
        return self.offset + self.amplitude * np.sin(2.0 * np.pi * self.frequency * np.asarray(t, dtype=float))
