"""Particle filter over POD coefficients: sequential importance resampling, vectorised over the particles.

Each step: ``predict`` moves every particle through the linear-Gaussian
transition with its own noise draw; ``update`` multiplies the weights by the
likelihood of the whitened residual (in log space); when the effective
sample size falls below half the particles, systematic resampling (one
uniform draw, N evenly spaced positions in the cumulative weights) then
roughening (Gordon, Salmond & Smith 1993: Gaussian jitter of standard
deviation ``K E N^(-1/O)`` per coefficient, ``E`` the particles' spread)
keeps the cloud from collapsing.  Every random number comes from the
``numpy.random.Generator`` passed in.
"""

from __future__ import annotations

import numpy as np

from .._docstrings import fill
from ..errors import ConfigError
from ..sensors import MeasurementModel
from .base import FROM_SETTINGS_SECTIONS, PosteriorPoints, RecursiveFilter
from .grid import check_bounds
from .health import GaussianResiduals
from .lattice import chi_square, reweight, weighted_moments

__all__ = ["ParticleFilter", "systematic_resample"]


def systematic_resample(weights, rng: np.random.Generator, n=None):
    """Indices of a systematic resample of ``weights``.

    Parameters
    ----------
    weights : numpy.ndarray, shape (M,)
        Probabilities summing to one.
    rng : numpy.random.Generator
        Gives the one uniform offset.
    n : int, optional
        Number of draws N (default M).

    Returns
    -------
    numpy.ndarray of int, shape (N,)
        Particle ``i`` appears ``floor(N w_i)`` or ``ceil(N w_i)`` times.
    """
    m = weights.size
    n = m if n is None else int(n)
    positions = (rng.random() + np.arange(n)) / n
    cum = np.cumsum(weights)
    cum[-1] = 1.0
    return np.minimum(np.searchsorted(cum, positions, side="right"), m - 1)


class ParticleFilter(RecursiveFilter):
    """Bootstrap particle filter with systematic resampling and roughening.

    Parameters
    ----------
    model : MeasurementModel
        ``predict`` (vectorised over particles) and ``whitener``.
    lower, upper : array_like, shape (O,)
        Bounds of the library's coefficients: the initial particles are
        uniform over them.
    transition : TransitionModel
        Prior over one step.
    rng : numpy.random.Generator
        The source of every random draw (initial cloud, process noise,
        resampling offset, roughening).
    n_particles : int
        Number of particles N.
    roughening : float
        The constant K of the jitter after resampling (0: none).
    resample_below : float
        Resample when the effective sample size is below this fraction of N.
    init_factor : int
        The initial uniform cloud has ``init_factor * N`` particles, cut to N
        at the first update (a broad prior and a narrow likelihood would
        otherwise leave a handful of particles in it).
    residuals : object, optional
        Likelihood of the whitened residuals (``loglik(chi2, dof)``;
        Gaussian by default, :mod:`~lateralline.estimation.health`).

    Attributes
    ----------
    particles_ : numpy.ndarray, shape (N, O)
    weights_ : numpy.ndarray, shape (N,)
        Probabilities.
    resampled_ : int
        Resampling steps since the last reset.
    """

    def __init__(self, model: MeasurementModel, lower, upper, transition, rng: np.random.Generator, n_particles=2000,
                 roughening=0.2, resample_below=0.5, init_factor=20, residuals=None):
        super().__init__(model, transition)
        self.lower_, self.upper_ = check_bounds(model, lower, upper)
        if int(n_particles) < 10:
            raise ConfigError(f"the particle filter needs at least 10 particles, got {n_particles!r}")
        if not roughening >= 0 or not 0 < resample_below <= 1:
            raise ConfigError(f"roughening must be >= 0 and resample_below in (0, 1], got {roughening!r}, {resample_below!r}")
        self.residuals = GaussianResiduals() if residuals is None else residuals
        self.rng = rng
        self.n_particles = int(n_particles)
        self.roughening = float(roughening)
        self.resample_below = float(resample_below)
        self.init_factor = max(int(init_factor), 1)
        self.reset()

    @classmethod
    @fill(sections=FROM_SETTINGS_SECTIONS)
    def from_settings(cls, model, lower, upper, n_points, transition, section, branch=None, residuals=None):
        """``section.particles`` particles, seeded by ``section.seed``, roughened by ``section.roughening``.

        {sections}
        """
        return cls(model, lower, upper, transition, np.random.default_rng(section.seed), n_particles=section.particles,
                   roughening=section.roughening, residuals=residuals)

    def reset(self, prior=None):
        """Start again from particles ``prior`` (shape (N, O), equal weights), or uniform draws over the bounds.

        Parameters
        ----------
        prior : numpy.ndarray, shape (N, O), optional
            Initial particles.
        """
        o = self.model.n_modes
        if prior is None:
            prior = self.lower_ + self.rng.random((self.n_particles * self.init_factor, o)) * (self.upper_ - self.lower_)
        prior = np.asarray(prior, dtype=float)
        if prior.ndim != 2 or prior.shape[1] != o or not np.all(np.isfinite(prior)):
            raise ConfigError(f"initial particles must be a finite array of shape (N, {o})")
        self.particles_ = prior.copy()
        self.weights_ = np.full(prior.shape[0], 1.0 / prior.shape[0])
        self.misfit_, self.dof_, self.resampled_ = float("nan"), 0, 0

    def _propagate(self, step):
        """Move each particle through ``step``, with its own noise draw."""
        x = self.particles_ @ step.matrix.T + step.offset
        if np.any(step.cov):
            lam, vec = np.linalg.eigh(step.cov)
            root = vec * np.sqrt(np.maximum(lam, 0.0))
            x += self.rng.standard_normal(x.shape) @ root.T
        self.particles_ = x

    def _assimilate(self, w, zw, available):
        """Weigh the particles by the likelihood; resample and roughen when the weights degenerate; returns the misfit."""
        chi2 = chi_square(self.model, self.particles_, w, zw)
        self.weights_ = reweight(self.weights_, self.residuals.loglik(chi2, int(w.shape[0])))
        ess = 1.0 / np.sum(self.weights_**2)
        if ess < self.resample_below * self.n_particles or self.weights_.size != self.n_particles:
            self._resample()
        return float(chi2.min())

    def _resample(self):
        idx = systematic_resample(self.weights_, self.rng, self.n_particles)
        x = self.particles_[idx]
        if self.roughening > 0:
            spread = x.max(axis=0) - x.min(axis=0)
            sd = self.roughening * spread * x.shape[0] ** (-1.0 / x.shape[1])
            x = x + self.rng.standard_normal(x.shape) * sd
        self.particles_ = x
        self.weights_ = np.full(x.shape[0], 1.0 / x.shape[0])
        self.resampled_ += 1

    def _summary(self):
        """Weighted mean and covariance; a particle cloud has no density to maximise, so the MAP reported is the mean."""
        mean, cov = weighted_moments(self.particles_, self.weights_)
        out = bool(np.any(mean < self.lower_) or np.any(mean > self.upper_))
        return mean, mean.copy(), mean.copy(), cov, out

    def posterior_points(self):
        """The particles and their weights (point masses).

        Returns
        -------
        PosteriorPoints
        """
        return PosteriorPoints(self.particles_, self.weights_)
