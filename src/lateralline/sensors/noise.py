"""The sensors' noise: independent Gaussian noise on each pressure, and the whiteners of their pairwise differences."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._docstrings import fill
from ..constants import WATER_DENSITY
from ..errors import ConfigError
from .layout import difference_matrix, pair_indices

__all__ = ["NoiseModel", "CORRELATED"]


#: The ``correlated`` flag of the whiteners of pressure differences.
CORRELATED = """
correlated : bool
    True: the exact covariance ``B Sigma B^T`` of the differences (they
    share sensors, so only N-1 of them are independent; pseudo-inverse).
    False: the thesis' eq. 2.11, every pair independent with variance
    ``sigma_i^2 + sigma_j^2`` (over-counts the information).
"""


@dataclass(frozen=True, eq=False)
class NoiseModel:
    """Independent Gaussian noise on each sensor's pressure.

    Parameters
    ----------
    sigma : numpy.ndarray, shape (N,)
        Standard deviation per sensor [Pa].
    """

    sigma: np.ndarray

    def __post_init__(self):
        if np.any(~np.isfinite(self.sigma)) or np.any(self.sigma <= 0):
            raise ConfigError(f"sensor noise standard deviations must be positive, got {np.asarray(self.sigma).tolist()} Pa")

    @classmethod
    def from_fraction(cls, fraction, speed, n_sensors, density=WATER_DENSITY):
        """``sigma = fraction * rho Q^2 / 2`` (free-stream dynamic pressure) on each sensor."""
        if not fraction > 0:
            raise ConfigError(f"noise fraction must be positive, got {fraction!r}")
        if not speed > 0:
            raise ConfigError(f"speed must be positive, got {speed!r} m/s")
        return cls(np.full(n_sensors, fraction * 0.5 * density * speed**2))

    @classmethod
    def absolute(cls, sigma_pa, n_sensors):
        """The same standard deviation [Pa] on every sensor."""
        return cls(np.full(n_sensors, float(sigma_pa)))

    def sample(self, pressures, rng: np.random.Generator):
        """Noisy readings of true pressures.

        Parameters
        ----------
        pressures : array_like, shape (..., N)
            True gauge pressures at the N sensors [Pa].
        rng : numpy.random.Generator
            Source of the standard-normal draws.

        Returns
        -------
        numpy.ndarray, shape (..., N)
            ``pressures`` plus independent Gaussian noise of standard
            deviation ``sigma`` per sensor [Pa].
        """
        return pressures + rng.normal(size=np.shape(pressures)) * self.sigma

    @fill(correlated=CORRELATED)
    def whitener(self, available=None, correlated=True):
        """Matrix ``W`` with ``||W r||^2`` the Mahalanobis norm of a residual of the pairwise differences.

        Parameters
        ----------
        available : numpy.ndarray of bool, shape (N,), optional
            Sensors that delivered a reading; pairs touching a missing one are dropped.
        {correlated}

        Returns
        -------
        numpy.ndarray, shape (R, K)
            Rows act on the full K-vector of differences; columns of dropped
            pairs are zero.
        """
        n = self.sigma.size
        pairs = pair_indices(n)
        ok = np.ones(n, bool) if available is None else np.asarray(available, bool)
        use = ok[pairs[:, 0]] & ok[pairs[:, 1]]
        k = pairs.shape[0]
        if not use.any():
            return np.zeros((0, k))
        b = difference_matrix(n)[use]
        if correlated:
            cov = b @ np.diag(self.sigma**2) @ b.T
            lam, vec = np.linalg.eigh(cov)
            keep = lam > lam.max() * 1e-10
            w_sub = (vec[:, keep] / np.sqrt(lam[keep])).T
        else:
            w_sub = np.diag(1.0 / np.sqrt(b**2 @ self.sigma**2))
        w = np.zeros((w_sub.shape[0], k))
        w[:, use] = w_sub
        return w
