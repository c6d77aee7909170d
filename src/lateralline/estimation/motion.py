"""Motion models ``Pr(Lambda(t) | Lambda(t - dt))`` for the grid filter (eq. 2.12).

A motion model is any object with ``propagate(density, spacing, dt)`` that
returns the predicted density on the same grid; the filter never inspects its
type.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import convolve1d, gaussian_filter1d

from ..errors import ConfigError

__all__ = ["DiffusionMotion", "StaticMotion"]


@dataclass(frozen=True, eq=False)
class DiffusionMotion:
    """Random walk: each coefficient diffuses independently.

    Parameters
    ----------
    std_per_sqrt_s : numpy.ndarray, shape (O,)
        Standard deviation of the increment over one second, per coefficient
        (coefficient units / sqrt(s)); over ``dt`` it is ``std * sqrt(dt)``.
    """

    std_per_sqrt_s: np.ndarray

    def __post_init__(self):
        s = np.asarray(self.std_per_sqrt_s, dtype=float)
        if s.ndim != 1 or np.any(~np.isfinite(s)) or np.any(s < 0):
            raise ConfigError(f"diffusion standard deviations must be non-negative, got {s.tolist()}")

    def propagate(self, density, spacing, dt):
        """Chapman-Kolmogorov prediction by Gaussian convolution.

        Parameters
        ----------
        density : numpy.ndarray, shape (n_1, ..., n_O)
            Posterior on the grid.
        spacing : numpy.ndarray, shape (O,)
            Grid spacing per axis.
        dt : float
            Time step [s].

        Returns
        -------
        numpy.ndarray, same shape
            Prior; mass that diffuses off the grid is lost (renormalise after).
        """
        sigma_cells = np.asarray(self.std_per_sqrt_s, dtype=float) * np.sqrt(dt) / np.asarray(spacing)
        out = density
        for axis, sig in enumerate(sigma_cells):
            out = _diffuse_axis(out, sig, axis)
        return out if out is not density else density.copy()


def _diffuse_axis(density, sigma, axis):
    """Convolve along one axis with a kernel of variance ``sigma**2`` (in cells).

    Below half a cell a Gaussian kernel sampled on the grid degenerates to
    the identity, so a three-point kernel with the same variance is used
    instead; diffusion slower than the grid spacing is therefore not lost.
    """
    if sigma <= 0:
        return density
    if sigma < 0.5:
        w = 0.5 * sigma**2
        return convolve1d(density, np.array([w, 1.0 - 2.0 * w, w]), axis=axis, mode="constant", cval=0.0)
    return gaussian_filter1d(density, sigma, axis=axis, mode="constant", cval=0.0, truncate=4.0)


@dataclass(frozen=True)
class StaticMotion:
    """No motion: the prior is the previous posterior (a static parameter)."""

    def propagate(self, density, spacing, dt):
        """Return a copy of ``density``.

        Parameters
        ----------
        density : numpy.ndarray, shape (n_1, ..., n_O)
            Posterior on the grid.
        spacing : numpy.ndarray, shape (O,)
            Grid spacing per axis (unused).
        dt : float
            Time step [s] (unused).

        Returns
        -------
        numpy.ndarray, same shape
            Prior, equal to ``density``.
        """
        return density.copy()
