"""A truth recorded in time (a URANS run of the moving robot): what the sensors and the field see at time t.

The quasi-steady truths answer ``sensor_pressure(Q, alpha)``; a pitching body's
flow also depends on its history (the shed wake), so a recorded unsteady run is
sampled by time: :meth:`RecordedTruth.at` gives the truth at one instant, with
the same three methods as the other truths (their ``speed`` and ``alpha``
arguments are ignored: the recorded run fixes them). The studies call ``at(t)``
when a truth has it.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, ModelFileError
from .viscous import along_wall, wall_projection

__all__ = ["RecordedTruth", "harmonic_fit"]


class _Instant:
    """The recorded flow at one time (see :class:`RecordedTruth`)."""

    def __init__(self, p_sensors, u, v, p):
        self._ps, self._u, self._v, self._p = p_sensors, u, v, p

    def sensor_pressure(self, speed=None, alpha=None, density=None):
        """Pressure at the sensors [Pa], shape (N,) (``speed``, ``alpha``, ``density``: ignored, recorded)."""
        return self._ps.copy()

    def field(self, speed=None, alpha=None):
        """Velocity ``(u, v)`` [m/s] at the field points, each shape (P,)."""
        return self._u.copy(), self._v.copy()

    def pressure_field(self, speed=None, alpha=None, density=None):
        """Pressure [Pa] at the field points, shape (P,)."""
        return self._p.copy()


class RecordedTruth:
    """A time-resolved truth from a recorded run: sensor pressures and field frames, linear in time.

    Parameters
    ----------
    wall_t : numpy.ndarray, shape (W,)
        Times of the wall samples [s] (run time).
    wall_z : numpy.ndarray of complex, shape (m,)
        The recorded wall points (e.g. wall-face centres) in order around the body [m].
    wall_p : numpy.ndarray, shape (W, m)
        Wall pressure [Pa].
    sensor_z : array_like of complex, shape (N,)
        Sensor positions [m]; each reads the nearest point of the recorded wall.
    field_t : numpy.ndarray, shape (F,)
        Times of the field frames [s].
    u, v, p : numpy.ndarray, shape (F, P)
        Velocity [m/s] and pressure [Pa] at the study's field points (NaN where unknown).
    t0 : float
        Run time of the study's ``t = 0`` [s] (e.g. the start of the kept window, a whole number of periods).
    max_distance : float
        Largest sensor distance from the recorded wall [m].
    """

    time_dependent = True

    def __init__(self, wall_t, wall_z, wall_p, sensor_z, field_t, u, v, p, t0=0.0, max_distance=np.inf):
        wz = np.asarray(wall_z, dtype=complex)
        s = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(np.append(wz, wz[:1]))))])
        theta = 2.0 * np.pi * s[:-1] / s[-1]
        th, dist = wall_projection(wz, theta, sensor_z)
        if np.any(dist > max_distance):
            k = int(np.argmax(dist))
            raise ConfigError(f"sensor {k + 1} is {dist[k] * 1e3:.3g} mm off the recorded wall (at most {max_distance * 1e3:.3g} mm)")
        self.sensor_distance = dist
        self._wt = np.asarray(wall_t, dtype=float)
        self._ps = along_wall(theta, np.asarray(wall_p, dtype=float), th)  # (W, N)
        self._ft = np.asarray(field_t, dtype=float)
        self._u, self._v, self._p = (np.asarray(a, dtype=float) for a in (u, v, p))
        self.t0 = float(t0)
        self.time_span = (max(self._wt[0], self._ft[0]) - self.t0, min(self._wt[-1], self._ft[-1]) - self.t0)

    @staticmethod
    def _lerp(times, values, t):
        k = int(np.clip(np.searchsorted(times, t) - 1, 0, len(times) - 2)) if len(times) > 1 else 0
        if len(times) == 1:
            return values[0]
        w = float(np.clip((t - times[k]) / (times[k + 1] - times[k]), 0.0, 1.0))
        return values[k] if w == 0.0 else (1.0 - w) * values[k] + w * values[k + 1]

    def at(self, t):
        """The recorded flow at study time t.

        Parameters
        ----------
        t : float
            Study time [s] (run time ``t0 + t``).

        Returns
        -------
        object
            With ``sensor_pressure``, ``field`` and ``pressure_field`` at that instant.

        Raises
        ------
        ConfigError
            If t is outside the recording.
        """
        lo, hi = self.time_span
        if not (lo - 1e-9 <= t <= hi + 1e-9):
            raise ConfigError(f"t = {t:g} s is outside the recorded run ({lo:g} ... {hi:g} s of study time)")
        tr = self.t0 + t
        return _Instant(self._lerp(self._wt, self._ps, tr), self._lerp(self._ft, self._u, tr), self._lerp(self._ft, self._v, tr),
                        self._lerp(self._ft, self._p, tr))


def harmonic_fit(t, y, frequency_hz, periods=None):
    """Least-squares fit ``y ~ c0 + a sin(2 pi f t + phi)`` (plus the second harmonic) over whole periods.

    Parameters
    ----------
    t : array_like, shape (T,)
        Times [s].
    y : array_like, shape (T,)
        Signal (any unit).
    frequency_hz : float
        Fundamental frequency f [Hz].
    periods : float, optional
        Fit only the last this many periods (default: all whole periods).

    Returns
    -------
    dict
        ``mean``; ``amplitude`` a and ``phase_deg`` phi [deg] of the
        fundamental (phase of ``sin``: a signal in phase with
        ``sin(2 pi f t)`` has phi = 0, a lead is positive);
        ``second_amplitude``; ``rms_residual`` of the fit; ``periods`` used.
    """
    t, y = np.asarray(t, dtype=float), np.asarray(y, dtype=float)
    period = 1.0 / frequency_hz
    span = t[-1] - t[0]
    n = np.floor(span / period + 0.01) if periods is None else float(periods)  # a sampled period lacks one step
    if n < 1:
        raise ModelFileError(f"harmonic_fit: {span:g} s of data, less than one period {period:g} s")
    keep = t >= t[-1] - n * period - 1e-9
    t, y = t[keep], y[keep]
    w = 2.0 * np.pi * frequency_hz
    A = np.column_stack([np.ones_like(t), np.sin(w * t), np.cos(w * t), np.sin(2 * w * t), np.cos(2 * w * t)])
    c, *_ = np.linalg.lstsq(A, y, rcond=None)
    return {"mean": float(c[0]), "amplitude": float(np.hypot(c[1], c[2])), "phase_deg": float(np.degrees(np.arctan2(c[2], c[1]))),
            "second_amplitude": float(np.hypot(c[3], c[4])), "rms_residual": float(np.sqrt(np.mean((y - A @ c) ** 2))),
            "periods": float(n)}
