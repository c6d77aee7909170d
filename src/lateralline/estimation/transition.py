"""Transition models ``Pr(Lambda(t) | Lambda(t - dt))`` of the coefficients (eq. 2.12), in linear-Gaussian form.

A transition model is any object with ``step(dt, control=None)`` returning
a :class:`LinearStep` ``Lambda' = F Lambda + b + w``, ``w ~ N(0, C)``
(:class:`~lateralline.estimation.base.TransitionModel`).  Gaussian and
particle filters use ``F``, ``b`` and ``C`` directly; grid filters propagate
a density with :meth:`LinearStep.propagate` (the random walk by exact-
variance discrete Gaussian kernels, one axis after the other).  The filters
never inspect a model's type.  Models with a known input or fitted
dynamics: :mod:`lateralline.estimation.dynamics`.  (The robot's own
rotation is :class:`lateralline.flow.SinusoidalRotation`.)
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property, lru_cache

import numpy as np
from scipy.ndimage import affine_transform, convolve1d
from scipy.signal import fftconvolve
from scipy.special import ive

from .._docstrings import fill
from ..errors import ConfigError
from .base import STEP_SECTIONS

__all__ = ["LinearStep", "RandomWalk", "Static", "discrete_gaussian_kernel"]

#: The parameters of a density on a regular grid (every ``propagate``).
GRID_DENSITY = """
density : numpy.ndarray, shape (n_1, ..., n_O)
    Posterior on the grid (axes in the order of the coefficients).
spacing : numpy.ndarray, shape (O,)
    Grid spacing along each axis, in coefficient units.
"""


@dataclass(frozen=True, eq=False)
class LinearStep:
    """One step of a linear-Gaussian transition: ``Lambda' = matrix @ Lambda + offset + w``, ``w ~ N(0, cov)``.

    Parameters
    ----------
    matrix : numpy.ndarray, shape (O, O)
        State-transition matrix F.
    offset : numpy.ndarray, shape (O,)
        Known shift b (coefficient units).
    cov : numpy.ndarray, shape (O, O)
        Process-noise covariance C (coefficient units squared).
    """

    matrix: np.ndarray
    offset: np.ndarray
    cov: np.ndarray

    @cached_property
    def is_identity(self):
        """True when ``F = I`` and ``b = 0`` exactly (a pure diffusion)."""
        return bool(np.array_equal(self.matrix, np.eye(self.matrix.shape[0])) and not np.any(self.offset))

    @cached_property
    def is_diagonal(self):
        """True when the process noise is independent per coefficient."""
        return bool(np.array_equal(self.cov, np.diag(np.diag(self.cov))))

    def diffusion_cells(self, spacing):
        """Standard deviation of the noise per axis in grid cells (diagonal noise), shape (O,)."""
        return np.sqrt(np.maximum(np.diag(self.cov), 0.0)) / np.asarray(spacing, dtype=float)

    @fill(grid=GRID_DENSITY)
    def propagate(self, density, spacing, origin=None):
        """Chapman-Kolmogorov prediction of a density on a regular grid.

        Parameters
        ----------
        {grid}
        origin : numpy.ndarray, shape (O,), optional
            Coordinates of node (0, ..., 0); needed only when ``F != I`` or
            ``b != 0`` (the density is then moved by the affine map, with
            linear interpolation, before the noise spreads it).

        Returns
        -------
        numpy.ndarray, same shape
            Prior; mass that leaves the grid is lost (renormalise after).
            Diagonal noise is spread with the exact-variance discrete
            Gaussian kernel per axis; correlated noise with a sampled
            Gaussian kernel (FFT convolution).
        """
        h = np.asarray(spacing, dtype=float)
        out = density
        if not self.is_identity:
            if origin is None:
                raise ConfigError("moving a grid density by a transition matrix needs the grid's origin")
            lo = np.asarray(origin, dtype=float)
            inv = np.linalg.inv(self.matrix)
            # source index of output node i: (F^-1 (lo + h i - b) - lo) / h
            m = inv * h[None, :] / h[:, None]
            off = (inv @ (lo - self.offset) - lo) / h
            out = affine_transform(density, m, off, order=1, mode="constant", cval=0.0)
        if self.is_diagonal:
            for axis, sig in enumerate(self.diffusion_cells(h)):
                out = diffuse_axis(out, sig, axis)
        else:
            out = _correlated_diffusion(out, self.cov / np.outer(h, h))
        return out if out is not density else density.copy()


@lru_cache(maxsize=64)
def discrete_gaussian_kernel(sigma):
    """Lindeberg's discrete Gaussian ``T(n) = exp(-t) I_n(t)``, ``t = sigma**2``, truncated where its tail is below ~1e-12.

    Parameters
    ----------
    sigma : float
        Standard deviation in grid cells (> 0).

    Returns
    -------
    numpy.ndarray, shape (2 r + 1,)
        The kernel, normalised to sum one; ``r = ceil(7 sigma + 4)``.  It has
        exactly the variance ``sigma**2`` for any ``sigma``, also below one
        cell, where a sampled Gaussian would understate it.  Cached, hence
        read-only.
    """
    t = sigma * sigma
    radius = int(np.ceil(7.0 * sigma + 4.0))
    kernel = ive(np.arange(-radius, radius + 1), t)
    kernel = kernel / kernel.sum()
    kernel.flags.writeable = False
    return kernel


def diffuse_axis(density, sigma, axis):
    """Convolve along one axis with :func:`discrete_gaussian_kernel` (zero outside the grid).

    The kernel never reaches beyond the axis: offsets past its length only
    carry mass off the grid, so a huge variance (a long time gap) costs no
    more than the grid itself; that kernel is used unnormalised (the mass it
    carries off the grid is lost, as with any kernel), and far wider than the
    grid it is the sampled Gaussian (where ``ive`` underflows).

    Parameters
    ----------
    density : numpy.ndarray
        Density on a regular grid.
    sigma : float
        Standard deviation in cells; 0 leaves the density unchanged.
    axis : int
        The axis.

    Returns
    -------
    numpy.ndarray
        Same shape (``density`` itself when ``sigma <= 0``).
    """
    if sigma <= 0:
        return density
    longest = density.shape[axis] - 1
    if 7.0 * sigma + 4.0 <= longest:
        return convolve1d(density, discrete_gaussian_kernel(float(sigma)), axis=axis, mode="constant", cval=0.0)
    t = float(sigma) ** 2
    k = np.arange(-longest, longest + 1)
    kernel = ive(k, t) if t < 1e8 else np.exp(-0.5 * k * k / t) / np.sqrt(2.0 * np.pi * t)
    return convolve1d(density, kernel, axis=axis, mode="constant", cval=0.0)


def _correlated_diffusion(density, cov_cells):
    """Convolve with a sampled Gaussian of covariance ``cov_cells`` [cells^2], truncated at 5 sd per axis."""
    o = cov_cells.shape[0]
    reg = cov_cells + 1e-3 * np.eye(o)  # a zero-variance direction keeps a near-delta kernel
    radius = np.ceil(5.0 * np.sqrt(np.diag(reg))).astype(int)
    grids = np.meshgrid(*[np.arange(-r, r + 1) for r in radius], indexing="ij")
    d = np.stack([g.ravel() for g in grids], axis=1).astype(float)
    logk = -0.5 * np.einsum("gi,ij,gj->g", d, np.linalg.inv(reg), d)
    kernel = np.exp(logk - logk.max()).reshape(grids[0].shape)
    out = fftconvolve(density, kernel / kernel.sum(), mode="same")
    return np.maximum(out, 0.0)


def _check_std(std, what):
    s = np.asarray(std, dtype=float)
    if s.ndim != 1 or np.any(~np.isfinite(s)) or np.any(s < 0):
        raise ConfigError(f"{what} must be non-negative, got {s.tolist()}")
    return s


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
        _check_std(self.std_per_sqrt_s, "diffusion standard deviations")

    @fill(step=STEP_SECTIONS)
    def step(self, dt, control=None):
        """``F = I``, ``b = 0``, ``C = diag(std^2 dt)`` (a random walk has no input).

        {step}
        """
        cache = self.__dict__.setdefault("_steps", {})
        if dt not in cache:
            if len(cache) > 64:
                cache.clear()
            s = np.asarray(self.std_per_sqrt_s, dtype=float)
            cache[dt] = LinearStep(np.eye(s.size), np.zeros(s.size), np.diag(s * s * dt))
        return cache[dt]

    @fill(grid=GRID_DENSITY)
    def propagate(self, density, spacing, dt):
        """Chapman-Kolmogorov prediction by Gaussian convolution (``step(dt).propagate``).

        Parameters
        ----------
        {grid}
        dt : float
            Time step [s]; the increment's standard deviation is ``std * sqrt(dt)``.

        Returns
        -------
        numpy.ndarray, same shape
            Prior; mass that diffuses off the grid is lost (renormalise after).
        """
        return self.step(dt).propagate(density, spacing)


@dataclass(frozen=True)
class Static:
    """No change: the prior is the previous posterior (a static parameter).

    Parameters
    ----------
    n_modes : int, optional
        Number of coefficients O (needed only by :meth:`step`; grid filters
        call :meth:`propagate`, which takes it from the density).
    """

    n_modes: int = 0

    @fill(step=STEP_SECTIONS)
    def step(self, dt, control=None):
        """``F = I``, ``b = 0``, ``C = 0`` whatever ``dt`` (no input).

        {step}
        """
        o = int(self.n_modes)
        return LinearStep(np.eye(o), np.zeros(o), np.zeros((o, o)))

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
