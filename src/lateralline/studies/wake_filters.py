"""Stand-in Kalman filter and fitted linear (DMD-style) dynamics for the wake study, until the filters work (issue 14) lands.

Minimal and exact for what the wake study needs: a linear measurement model
(any :class:`~lateralline.sensors.MeasurementModel` with ``affine()``, e.g.
:class:`~lateralline.sensors.VelocityProbes`) and a linear-Gaussian motion
model ``c' = F c + b + w``, ``w ~ N(0, Q)``.  It satisfies the
:class:`~lateralline.estimation.Filter` protocol, so it is replaceable by the
shared Kalman filter without touching the study.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from ..estimation.base import FilterEstimate

__all__ = ["LinearDynamics", "fit_linear_dynamics", "random_walk_dynamics", "KalmanFilter"]


@dataclass(frozen=True, eq=False)
class LinearDynamics:
    """One step ``c_{k+1} = F c_k + b + w``, ``w ~ N(0, Q)``, over the time step ``dt``.

    Parameters
    ----------
    F : numpy.ndarray, shape (O, O)
    b : numpy.ndarray, shape (O,)
    Q : numpy.ndarray, shape (O, O)
        Process-noise covariance per step.
    dt : float
        The step [s]; :meth:`KalmanFilter.predict` takes whole multiples of it.
    """

    F: np.ndarray
    b: np.ndarray
    Q: np.ndarray
    dt: float


def fit_linear_dynamics(coefficients, dt, ridge=0.0):
    """Least-squares linear dynamics from consecutive coefficients (DMD with an offset), residual covariance as Q.

    Parameters
    ----------
    coefficients : numpy.ndarray, shape (T, O)
        Time-resolved coefficients at a constant step.
    dt : float
        Their time step [s].
    ridge : float
        Tikhonov regularisation of the least squares (0: none).

    Returns
    -------
    LinearDynamics
    """
    c = np.asarray(coefficients, dtype=float)
    if c.ndim != 2 or c.shape[0] < c.shape[1] + 2:
        raise ConfigError(f"fitting linear dynamics needs more time samples than coefficients + 1, got shape {c.shape}")
    x = np.hstack([c[:-1], np.ones((c.shape[0] - 1, 1))])
    y = c[1:]
    gram = x.T @ x + ridge * np.eye(x.shape[1])
    coef = np.linalg.solve(gram, x.T @ y)  # (O+1, O)
    F, b = coef[:-1].T, coef[-1]
    res = y - x @ coef
    return LinearDynamics(F=F, b=b, Q=np.cov(res.T, bias=True).reshape(c.shape[1], c.shape[1]), dt=float(dt))


def random_walk_dynamics(sigma_per_sqrt_s, dt):
    """``c' = c + w``, ``w ~ N(0, sigma^2 dt)`` per coefficient (today's random walk).

    Parameters
    ----------
    sigma_per_sqrt_s : array_like, shape (O,)
        Diffusion per sqrt(second) of each coefficient.
    dt : float
        Step [s].

    Returns
    -------
    LinearDynamics
    """
    s = np.asarray(sigma_per_sqrt_s, dtype=float)
    return LinearDynamics(F=np.eye(s.size), b=np.zeros(s.size), Q=np.diag(s**2 * dt), dt=float(dt))


class KalmanFilter:
    """Kalman filter for a linear measurement model and linear-Gaussian dynamics (exact posterior).

    Parameters
    ----------
    measurement : MeasurementModel
        With ``affine()`` -> ``(H, b)`` and ``whitener(available)``.
    dynamics : LinearDynamics
    mean0 : numpy.ndarray, shape (O,)
        Prior mean.
    cov0 : numpy.ndarray, shape (O, O)
        Prior covariance.
    """

    def __init__(self, measurement, dynamics: LinearDynamics, mean0, cov0):
        self.measurement = measurement
        self.dynamics = dynamics
        self._prior = (np.asarray(mean0, dtype=float).copy(), np.asarray(cov0, dtype=float).copy())
        self.H, self.b = measurement.affine()
        self.reset()

    def reset(self, prior=None):
        """Start again from ``prior`` (``(mean, cov)``) or the constructor's."""
        mean, cov = self._prior if prior is None else prior
        self.mean, self.cov = np.array(mean, dtype=float), np.array(cov, dtype=float)
        self._misfit, self._dof = float("nan"), 0

    def predict(self, dt, control=None):
        """Propagate the Gaussian over ``dt``.

        Parameters
        ----------
        dt : float
            A whole number of the dynamics' steps [s].
        control : optional
            Unused (no known input in this motion model).
        """
        steps = dt / self.dynamics.dt
        n = int(round(steps))
        if dt < 0 or abs(steps - n) > 1e-6:
            raise ConfigError(f"the fitted dynamics step is {self.dynamics.dt} s; cannot predict over {dt} s")
        d = self.dynamics
        for _ in range(n):
            self.mean = d.F @ self.mean + d.b
            self.cov = d.F @ self.cov @ d.F.T + d.Q

    def update(self, z):
        """Assimilate outputs ``z`` (shape (K,), NaN missing; None skips)."""
        if z is None:
            self._misfit, self._dof = float("nan"), 0
            return self.estimate()
        z = np.asarray(z, dtype=float)
        ok = np.isfinite(z)
        w = self.measurement.whitener(ok)
        if w.shape[0] == 0:
            self._misfit, self._dof = float("nan"), 0
            return self.estimate()
        hw = w @ self.H
        r = w @ np.where(ok, z - self.b - self.H @ self.mean, 0.0)
        s = hw @ self.cov @ hw.T + np.eye(hw.shape[0])
        gain = np.linalg.solve(s, hw @ self.cov).T
        self.mean = self.mean + gain @ r
        self.cov = self.cov - gain @ hw @ self.cov
        self.cov = 0.5 * (self.cov + self.cov.T)
        self._misfit, self._dof = float(r @ np.linalg.solve(s, r)), int(hw.shape[0])
        return self.estimate()

    def estimate(self):
        """The Gaussian posterior's summary (MAP = mean)."""
        return FilterEstimate(map=self.mean.copy(), map_node=self.mean.copy(), mean=self.mean.copy(), cov=self.cov.copy(),
                              misfit=self._misfit, dof=self._dof)
