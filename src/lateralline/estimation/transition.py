"""Transition models ``Pr(Lambda(t) | Lambda(t - dt))`` of the coefficients for the grid filter (eq. 2.12).

A transition model is any object with ``propagate(density, spacing, dt)``
that returns the predicted density on the same grid
(:class:`~lateralline.estimation.base.TransitionModel`); the filter never
inspects its type.  (The robot's own rotation is
:class:`lateralline.flow.SinusoidalRotation`.)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.ndimage import convolve1d
from scipy.special import ive

from ..errors import ConfigError

__all__ = ["RandomWalk", "Static"]


@dataclass(frozen=True, eq=False)
class RandomWalk:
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
            Posterior on the grid (axes in the order of the coefficients).
        spacing : numpy.ndarray, shape (O,)
            Grid spacing along each axis, in coefficient units.
        dt : float
            Time step [s]; the increment's standard deviation is ``std * sqrt(dt)``.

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
    """Convolve along one axis with the discrete Gaussian kernel of variance ``sigma**2`` cells².

    The kernel ``T(n) = exp(-t) I_n(t)``, ``t = sigma**2`` (Lindeberg's discrete
    analogue of the heat kernel) has exactly the variance of the random walk
    for any ``sigma``, also below one cell, where a sampled Gaussian would
    understate it.  It is truncated where its tail mass is below about 1e-12,
    and never beyond the axis length: offsets past it only carry mass off the
    grid, so a huge variance (a long time gap) costs no more than the grid
    itself (that kernel is used unnormalised: the mass it carries off the
    grid is lost, as with any kernel).
    """
    if sigma <= 0:
        return density
    t = sigma * sigma
    radius = int(min(np.ceil(7.0 * sigma + 4.0), 2.0**40))
    longest = density.shape[axis] - 1
    if radius <= longest:
        kernel = ive(np.arange(-radius, radius + 1), t)
        return convolve1d(density, kernel / kernel.sum(), axis=axis, mode="constant", cval=0.0)
    k = np.arange(-longest, longest + 1)
    # far wider than the grid, the kernel is the Gaussian (where ive overflows)
    kernel = ive(k, t) if t < 1e8 else np.exp(-0.5 * k * k / t) / np.sqrt(2.0 * np.pi * t)
    return convolve1d(density, kernel, axis=axis, mode="constant", cval=0.0)


@dataclass(frozen=True)
class Static:
    """No change: the prior is the previous posterior (a static parameter)."""

    def propagate(self, density, spacing, dt):
        """Return a copy of ``density``.

        Parameters
        ----------
        density : numpy.ndarray, shape (n_1, ..., n_O)
            Posterior on the grid.
        spacing, dt : numpy.ndarray, float
            Unused (nothing moves).

        Returns
        -------
        numpy.ndarray, same shape
            Prior, equal to ``density``.
        """
        return density.copy()
