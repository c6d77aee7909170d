"""Where the sensors are: positions on a body, the pairs of their pressure differences, which of them reported."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import Body
from ..errors import ConfigError

__all__ = ["SensorLayout", "pair_indices", "difference_matrix", "reporting_sensors"]


def pair_indices(n):
    """Index pairs ``(i, j)``, i < j, in the order of eq. 2.8, shape (K, 2)."""
    i, j = np.triu_indices(n, k=1)
    return np.stack([i, j], axis=1)


def difference_matrix(n):
    """Matrix ``B`` with ``B @ p`` the pairwise differences, shape (K, n)."""
    pairs = pair_indices(n)
    b = np.zeros((pairs.shape[0], n))
    b[np.arange(pairs.shape[0]), pairs[:, 0]] = 1.0
    b[np.arange(pairs.shape[0]), pairs[:, 1]] = -1.0
    return b


def reporting_sensors(n, available=None):
    """Which of n sensors reported, from the availability of their pairwise differences.

    Parameters
    ----------
    n : int
        Number of sensors.
    available : numpy.ndarray of bool, shape (n(n-1)/2,), optional
        Differences that are finite (all by default), in the order of :func:`pair_indices`.

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        False for a sensor whose every pair is missing.

    Raises
    ------
    ConfigError
        If a difference is missing although both of its sensors reported.
    """
    pairs = pair_indices(n)
    bad = np.zeros(pairs.shape[0], bool) if available is None else ~np.asarray(available, bool)
    ok = np.ones(n, bool)
    for s in range(n):
        touching = (pairs[:, 0] == s) | (pairs[:, 1] == s)
        if np.all(bad[touching]):
            ok[s] = False
    if np.any(bad & ok[pairs[:, 0]] & ok[pairs[:, 1]]):
        raise ConfigError("a pressure difference is missing although both of its sensors reported")
    return ok


@dataclass(frozen=True, eq=False)
class SensorLayout:
    """Sensor positions on a body.

    Parameters
    ----------
    theta : numpy.ndarray, shape (N,)
        Circle-plane polar angles [rad].
    z : numpy.ndarray of complex, shape (N,)
        Physical positions [m].
    """

    theta: np.ndarray
    z: np.ndarray

    @classmethod
    def from_angles(cls, body: Body, angles_deg):
        """Sensors at circle-plane polar angles given in degrees."""
        angles = np.atleast_1d(np.asarray(angles_deg, dtype=float))
        _check_count(angles)
        theta = np.radians(angles)
        wrapped = np.mod(angles, 360.0)
        for i in range(angles.size):
            for j in range(i):
                if abs((wrapped[i] - wrapped[j] + 180.0) % 360.0 - 180.0) < 1e-9:
                    raise ConfigError(f"sensors {j + 1} and {i + 1} are at the same polar angle ({angles[j]:g} and {angles[i]:g} deg)")
        return cls(theta=theta, z=body.surface_point(theta))

    @classmethod
    def from_arc_fractions(cls, body: Body, fractions):
        """Sensors at arc-length fractions of the perimeter, counter-clockwise from the tail (parameter 0).

        Parameters
        ----------
        body : ConformalBody or PanelBody
            Any body with ``surface_point``; its perimeter is measured on 4096
            points uniform in the surface parameter.
        fractions : array_like of float, shape (N,)
            Fractions in [0, 1): 0 is the tail (trailing edge), about 0.5 the head.

        Returns
        -------
        SensorLayout
        """
        f = np.atleast_1d(np.asarray(fractions, dtype=float))
        _check_count(f)
        if np.any((f < 0) | (f >= 1)):
            raise ConfigError(f"sensor arc-length fractions must be in [0, 1), got {f.tolist()}")
        grid = np.linspace(0.0, 2.0 * np.pi, 4097)
        s = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(body.surface_point(grid))))])
        return cls.from_angles(body, np.degrees(np.interp(f * s[-1], s, grid)))

    @classmethod
    def from_coordinates(cls, body: Body, xy):
        """Sensors at physical coordinates ``[[x, y], ...]`` [m] that lie on the surface."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        if xy.shape[1] != 2:
            raise ConfigError(f"sensor coordinates must be pairs [x, y], got shape {xy.shape}")
        _check_count(xy[:, 0])
        z = xy[:, 0] + 1j * xy[:, 1]
        theta = body.angles_from_coordinates(z)
        for i in range(z.size):
            for j in range(i):
                if abs(z[i] - z[j]) < 1e-9 * body.length:
                    raise ConfigError(f"sensors {j + 1} and {i + 1} are at the same point ({z[i].real:g}, {z[i].imag:g}) m")
        return cls(theta=theta, z=z)

    @property
    def n_sensors(self):
        """Number of sensors N."""
        return self.theta.size

    @property
    def n_pairs(self):
        """Number of pairwise differences K = N(N-1)/2."""
        return self.n_sensors * (self.n_sensors - 1) // 2


def _check_count(values):
    if values.size < 2:
        raise ConfigError(f"at least two sensors are needed for a pressure difference, got {values.size}")
    if not np.all(np.isfinite(values)):
        raise ConfigError(f"sensor positions must be finite numbers, got {values.tolist()}")
