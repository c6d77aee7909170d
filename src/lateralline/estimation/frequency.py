"""A filter that estimates the rotation rate of fitted linear dynamics: a wake of unknown shedding frequency.

Linear dynamics fitted to one wake's POD coefficients, ``dc/dt = L c``,
rotate the leading mode pair at the training shedding frequency.  A wake that
sheds faster or slower (another Reynolds number, a confined channel, the
transient to the limit cycle) drifts in phase against them whatever the
sensors.  :class:`FrequencyTracker` makes the time scale a state: with
``s`` the ratio of the wake's frequency to the training one,

    dc/dt = s L c,    ds/dt = random walk,    db/dt = random walk,

where ``b`` is a slowly varying bias per sensor reading (the mean flow of the
test wake differs from the training mean: confinement, the shift mode of the
transient).  The readings are ``z = d + H c + b + v``.  It is an extended
Kalman filter on ``[c, s, b]``: the prediction is exact in ``c`` for a given
``s`` (``exp(s L dt)`` from the eigenvalues of ``L``) and linearised in ``s``
(``d/ds exp(s L dt) c = L dt exp(s L dt) c``); the update is linear.  With a
zero rate noise and a zero prior variance of ``s`` it is the fixed-frequency
filter (``s = 1``), so the two are compared on the same footing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError
from .base import check_step
from .dynamics import LinearDynamics

__all__ = ["RateAugmentedDynamics", "FrequencyTracker"]


@dataclass(frozen=True, eq=False)
class RateAugmentedDynamics:
    """Continuous-time linear dynamics ``dc/dt = s L c`` with the time scale ``s`` a random-walk state.

    Parameters
    ----------
    generator : numpy.ndarray, shape (O, O)
        ``L`` [1/s] (e.g. from :meth:`from_linear`).
    coefficient_std : numpy.ndarray, shape (O,)
        Process noise of the coefficients [coefficient units / sqrt(s)].
    rate_std : float
        Random-walk intensity of ``s`` [1/sqrt(s)]; 0 keeps ``s`` fixed.
    bias_std : float
        Random-walk intensity of each reading's bias [reading units / sqrt(s)].
    """

    generator: np.ndarray
    coefficient_std: np.ndarray
    rate_std: float
    bias_std: float

    def __post_init__(self):
        g = np.asarray(self.generator, float)
        if g.ndim != 2 or g.shape[0] != g.shape[1] or not np.all(np.isfinite(g)):
            raise ConfigError(f"the generator must be a finite square matrix, got shape {g.shape}")
        if np.shape(self.coefficient_std) != (g.shape[0],):
            raise ConfigError(f"coefficient_std needs shape ({g.shape[0]},), got {np.shape(self.coefficient_std)}")
        if not (self.rate_std >= 0 and self.bias_std >= 0):
            raise ConfigError(f"rate_std and bias_std must be >= 0, got {self.rate_std!r}, {self.bias_std!r}")
        lam, vec = np.linalg.eig(g)
        object.__setattr__(self, "_eig", (lam, vec, np.linalg.inv(vec)))

    @classmethod
    def from_linear(cls, dynamics: LinearDynamics, coefficient_std, rate_std, bias_std):
        """The generator ``L = log(A) / dt`` of discrete fitted dynamics (the offset dropped: mean-subtracted coefficients).

        Parameters
        ----------
        dynamics : LinearDynamics
            ``A`` over ``dt`` [s].
        coefficient_std : numpy.ndarray, shape (O,)
            See the class.
        rate_std, bias_std : float
            See the class.

        Returns
        -------
        RateAugmentedDynamics
        """
        lam, vec = np.linalg.eig(np.asarray(dynamics.matrix, float))
        gen = np.real(vec @ np.diag(np.log(lam.astype(complex))) @ np.linalg.inv(vec)) / dynamics.dt
        return cls(gen, np.asarray(coefficient_std, float), float(rate_std), float(bias_std))

    @property
    def n_coefficients(self):
        """O."""
        return int(np.asarray(self.generator).shape[0])

    def leading_frequency(self):
        """Angular frequency of the least damped oscillatory eigenvalue of ``L`` whose eigenvector lies most in c_1, c_2.

        Returns
        -------
        float
            ``|Im lambda|`` [rad/s].
        """
        lam, vec, _ = self._eig
        weight = np.sum(np.abs(vec[:2]) ** 2, axis=0) / np.sum(np.abs(vec) ** 2, axis=0)
        k = int(np.argmax(np.where(np.abs(lam.imag) > 0, weight, -1.0)))
        return float(abs(lam[k].imag))

    def propagator(self, s, dt):
        """``exp(s L dt)``.

        Parameters
        ----------
        s : float
            Time scale (frequency ratio).
        dt : float
            Step [s].

        Returns
        -------
        numpy.ndarray, shape (O, O)
        """
        lam, vec, inv = self._eig
        return np.real(vec @ np.diag(np.exp(s * dt * lam)) @ inv)


class FrequencyTracker:
    """Extended Kalman filter on ``[c (O), s, b (M)]`` for readings ``z = d + H c + b``.

    Parameters
    ----------
    dynamics : RateAugmentedDynamics
        The motion model.
    rows : numpy.ndarray, shape (M, 1 + O)
        Sensor rows: ``z = rows @ [1, c]`` (e.g. :class:`~lateralline.sensors.VelocityProbes` rows).
    sigma : float
        Reading noise standard deviation [reading units].
    """

    def __init__(self, dynamics: RateAugmentedDynamics, rows, sigma):
        rows = np.asarray(rows, float)
        o = dynamics.n_coefficients
        if rows.ndim != 2 or rows.shape[1] != 1 + o:
            raise ConfigError(f"sensor rows need shape (M, {1 + o}), got {rows.shape}")
        if not sigma > 0:
            raise ConfigError(f"the reading noise sigma must be > 0, got {sigma!r}")
        self.dynamics, self.sigma = dynamics, float(sigma)
        self._offset, self._h = rows[:, 0], np.concatenate([rows[:, 1:], np.zeros((rows.shape[0], 1)), np.eye(rows.shape[0])], axis=1)
        self.n_coefficients, self.n_readings = o, rows.shape[0]
        self.mean = self.cov = None

    @property
    def n_states(self):
        """O + 1 + M."""
        return self.n_coefficients + 1 + self.n_readings

    def reset(self, coefficient_mean, coefficient_cov, rate=1.0, rate_var=0.0, bias_var=0.0):
        """Set the prior.

        Parameters
        ----------
        coefficient_mean : numpy.ndarray, shape (O,)
        coefficient_cov : numpy.ndarray, shape (O, O)
        rate : float
            Prior mean of ``s``.
        rate_var : float
            Prior variance of ``s`` (0 with ``rate_std = 0``: the fixed-frequency filter).
        bias_var : float
            Prior variance of each bias [reading units squared].

        Returns
        -------
        FrequencyTracker
            ``self``.
        """
        o, m = self.n_coefficients, self.n_readings
        self.mean = np.concatenate([np.asarray(coefficient_mean, float), [float(rate)], np.zeros(m)])
        self.cov = np.zeros((self.n_states, self.n_states))
        self.cov[:o, :o] = coefficient_cov
        self.cov[o, o] = rate_var
        self.cov[o + 1:, o + 1:] = bias_var * np.eye(m)
        return self

    def predict(self, dt):
        """Propagate the mean and the covariance over ``dt`` [s] (linearised in ``s``)."""
        check_step(dt)
        o, dyn = self.n_coefficients, self.dynamics
        c, s = self.mean[:o], self.mean[o]
        e = dyn.propagator(s, dt)
        f = np.eye(self.n_states)
        f[:o, :o] = e
        f[:o, o] = dt * (np.asarray(dyn.generator) @ (e @ c))
        q = np.concatenate([np.asarray(dyn.coefficient_std) ** 2, [dyn.rate_std**2], np.full(self.n_readings, dyn.bias_std**2)]) * dt
        self.mean[:o] = e @ c
        self.cov = f @ self.cov @ f.T + np.diag(q)

    def update(self, z):
        """Assimilate one sample's readings.

        Parameters
        ----------
        z : numpy.ndarray, shape (M,)
            Readings [reading units].

        Returns
        -------
        numpy.ndarray, shape (O + 1 + M,)
            The posterior mean ``[c, s, b]``.
        """
        z = np.asarray(z, float)
        if z.shape != (self.n_readings,):
            raise ConfigError(f"expected {self.n_readings} readings, got shape {z.shape}")
        h = self._h
        innovation = z - self._offset - h @ self.mean
        s_mat = h @ self.cov @ h.T + self.sigma**2 * np.eye(self.n_readings)
        gain = np.linalg.solve(s_mat, h @ self.cov).T
        self.mean = self.mean + gain @ innovation
        ikh = np.eye(self.n_states) - gain @ h
        self.cov = ikh @ self.cov @ ikh.T + self.sigma**2 * gain @ gain.T
        return self.mean.copy()

    def run(self, readings, dt):
        """Update at the first sample, then predict and update at each next one.

        Parameters
        ----------
        readings : numpy.ndarray, shape (T, M)
        dt : float
            Sample interval [s].

        Returns
        -------
        numpy.ndarray, shape (T, O + 1 + M)
            Posterior means.
        """
        out = []
        for k, z in enumerate(np.asarray(readings, float)):
            if k:
                self.predict(dt)
            out.append(self.update(z))
        return np.array(out)
