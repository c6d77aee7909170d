"""Moving point-mass grid: a small lattice aligned with the posterior, re-placed every step (Lagrangian PMF).

The point-mass filter of Šimandl, Královec & Söderström (2006) and Duník
et al., in the Lagrangian form of Matoušek et al. (2023) that Stone Soup's
``PointMassPredictor`` implements.  Each prediction over a step
``Lambda' = F Lambda + b + w``, ``w ~ N(0, C)``:

1. a new lattice, ``n`` nodes per axis, centred on the posterior mean and
   ``sigma_factor`` standard deviations of ``P + F^-1 C F^-T`` (``P`` the
   posterior covariance) wide along each axis; Stone Soup takes the
   eigenvectors of that matrix as axes, we take the frame in which the
   noise ``F^-1 C F^-T`` is the identity and the extent diagonal (the
   joint diagonalisation of both), so that step 4 is separable;
2. the posterior interpolated onto it (multilinear, zero outside the old lattice);
3. the lattice mapped through ``F`` and ``b``: its nodes are the prediction's;
4. the noise ``w`` spread by convolution: on the mapped lattice the
   transition kernel depends only on the index difference, and in this
   frame it is a product of one-dimensional Gaussians of ``1 / delta_j``
   cells (the exact-variance discrete Gaussian, one axis after the other).

The update multiplies by the likelihood at the nodes.  Before the first
prediction the lattice is the dense grid over the library's bounds with
``init_points`` nodes per axis, so that the first (broad-prior) update is
resolved as finely as the dense filter's.
"""

from __future__ import annotations

import numpy as np
from scipy.ndimage import map_coordinates

from .._docstrings import fill
from ..errors import ConfigError
from ..sensors import MeasurementModel
from .base import FROM_SETTINGS_SECTIONS, PosteriorPoints, RecursiveFilter
from .grid import check_bounds
from .health import GaussianResiduals
from .lattice import chi_square, refine_peak, reweight, weighted_moments
from .transition import diffuse_axis

__all__ = ["MovingGridFilter", "default_moving_points"]


def default_moving_points(n_modes):
    """Nodes per axis of the moving grid when ``filter.moving_points = 0``: 41, 25, 11, 7, 5 for 2, 3, 4, 5, >= 6 modes.

    Parameters
    ----------
    n_modes : int
        O.

    Returns
    -------
    int
    """
    return {1: 201, 2: 41, 3: 25, 4: 11, 5: 7}.get(int(n_modes), 5)


class MovingGridFilter(RecursiveFilter):
    """Point-mass filter on a small lattice that follows the posterior.

    Parameters
    ----------
    model : MeasurementModel
        ``predict`` (vectorised over nodes) and ``whitener``.
    lower, upper : array_like, shape (O,)
        Bounds of the library's coefficients: the initial lattice and the
        domain that ``on_boundary`` refers to.
    transition : TransitionModel
        Prior over one step.
    n_points : int
        Nodes per axis of the moving lattice (odd numbers centre a node on the mean).
    init_points : int
        Nodes per axis of the initial lattice over the bounds.
    sigma_factor : float
        Half-width of the moving lattice in standard deviations.
    residuals : object, optional
        Likelihood of the whitened residuals (``loglik(chi2, dof)``;
        Gaussian by default, :mod:`~lateralline.estimation.health`).

    Attributes
    ----------
    weights_ : numpy.ndarray, shape (n_1, ..., n_O)
        Probabilities of the nodes.
    centre_ : numpy.ndarray, shape (O,)
        Node coordinates are ``centre_ + frame_ @ u`` ...
    frame_ : numpy.ndarray, shape (O, O)
        ... with ``u`` on the lattice ``dims_`` (one increasing array per axis).
    """

    def __init__(self, model: MeasurementModel, lower, upper, transition, n_points=41, init_points=151, sigma_factor=5.0,
                 residuals=None):
        super().__init__(model, transition)
        self.lower_, self.upper_ = check_bounds(model, lower, upper)
        if int(n_points) < 3 or int(init_points) < 3:
            raise ConfigError(f"the moving grid needs at least 3 nodes per axis, got {n_points!r} and {init_points!r}")
        if not sigma_factor > 0:
            raise ConfigError(f"moving-grid sigma factor must be positive, got {sigma_factor!r}")
        self.residuals = GaussianResiduals() if residuals is None else residuals
        self.n_points = int(n_points)
        self.init_points = int(init_points)
        self.sigma_factor = float(sigma_factor)
        self.reset()

    @classmethod
    @fill(sections=FROM_SETTINGS_SECTIONS)
    def from_settings(cls, model, lower, upper, n_points, transition, section, branch=None, residuals=None):
        """The moving grid of ``section.moving_points`` nodes (0: :func:`default_moving_points`), first over ``n_points``.

        {sections}
        """
        n = section.moving_points or default_moving_points(model.n_modes)
        return cls(model, lower, upper, transition, n_points=n, init_points=int(np.max(n_points)),
                   sigma_factor=section.sigma_factor, residuals=residuals)

    # ------------------------------------------------------------ lattice
    def _set_lattice(self, centre, frame, half_widths, n):
        self.centre_ = centre
        self.frame_ = frame
        self.dims_ = [np.linspace(-g, g, n) for g in half_widths]
        self.delta_ = np.array([d[1] - d[0] for d in self.dims_])
        mesh = np.meshgrid(*self.dims_, indexing="ij")
        u = np.stack([m.ravel() for m in mesh], axis=1)
        self._nodes = centre + u @ frame.T
        self._cell = frame * (0.5 * self.delta_)[None, :]

    @property
    def nodes(self):
        """The current lattice's nodes, shape (G, O)."""
        return self._nodes

    def reset(self, prior=None):
        """Start again from a uniform density on the initial lattice over the bounds, or ``prior`` on it.

        Parameters
        ----------
        prior : numpy.ndarray, shape (init_points,) * O, optional
            Non-negative weights of the initial lattice's nodes.
        """
        o = self.model.n_modes
        centre = 0.5 * (self.lower_ + self.upper_)
        self._set_lattice(centre, np.eye(o), 0.5 * (self.upper_ - self.lower_), self.init_points)
        shape = (self.init_points,) * o
        prior = np.ones(shape) if prior is None else np.asarray(prior, dtype=float)
        if prior.shape != shape or np.any(prior < 0) or not prior.sum() > 0:
            raise ConfigError(f"prior must be a non-negative array of shape {shape}")
        self.weights_ = prior / prior.sum()
        self.misfit_, self.dof_ = float("nan"), 0

    def _propagate(self, step):
        """Re-place the lattice for the prediction through ``step`` and spread the transition noise over it."""
        f, c = step.matrix, step.cov
        o = f.shape[0]
        if not np.any(c) and not np.any(step.offset) and np.array_equal(f, np.eye(o)):
            return  # nothing moves (dt = 0): re-placing the lattice would only blur the posterior by interpolation
        mean, cov = weighted_moments(self._nodes, self.weights_.ravel())
        f_inv = np.linalg.inv(f)
        q = f_inv @ c @ f_inv.T  # the noise, mapped back before the transition
        extent = cov + q
        # (1) the frame x = mean + V u in which both the noise (identity) and the extent (diag(mu)) are
        # diagonal: V = L U, L L^T = q (regularised), U the eigenvectors of L^-1 (P + q) L^-T
        root = np.linalg.cholesky(q + 1e-9 * extent + 1e-300 * np.eye(o))
        root_inv = np.linalg.inv(root)
        mu, rot = np.linalg.eigh(root_inv @ extent @ root_inv.T)
        frame = root @ rot
        old = (self.centre_, self.frame_, self.dims_, self.delta_, self.weights_)
        self._set_lattice(mean, frame, self.sigma_factor * np.sqrt(np.maximum(mu, 1.0)), self.n_points)
        # (2) the posterior at the new nodes, in the old lattice's index coordinates
        to_index = np.linalg.inv(old[1]).T / old[3][None, :]
        index = ((self._nodes - old[0]) @ to_index - np.array([d[0] for d in old[2]]) / old[3]).T
        shape = (self.n_points,) * o
        dens = map_coordinates(old[4], index, order=1, mode="constant", cval=0.0).reshape(shape)
        # (3) the lattice through the transition
        self.centre_, self.frame_ = f @ mean + step.offset, f @ frame
        self._nodes = self._nodes @ f.T + step.offset
        self._cell = self.frame_ * (0.5 * self.delta_)[None, :]
        # (4) the noise: unit variance along every u axis, i.e. 1 / delta cells, one axis after the other
        if np.any(c):
            for axis, h in enumerate(self.delta_):
                dens = diffuse_axis(dens, 1.0 / h, axis)
        total = dens.sum()
        self.weights_ = dens / total if total > 0 else np.full(shape, 1.0 / dens.size)

    def _assimilate(self, w, zw, available):
        """Multiply by the likelihood at the nodes and normalise; returns the misfit."""
        chi2 = chi_square(self.model, self._nodes, w, zw)
        self.weights_ = reweight(self.weights_.ravel(), self.residuals.loglik(chi2, int(w.shape[0]))).reshape(self.weights_.shape)
        return float(chi2.min())

    def _summary(self):
        """The best node refined by a quadratic in lattice coordinates, the best node, the moments; on the boundary: outside the bounds."""
        flat = self.weights_.ravel()
        mean, cov = weighted_moments(self._nodes, flat)
        k = int(np.argmax(flat))
        idx = np.unravel_index(k, self.weights_.shape)
        node = self._nodes[k].copy()
        refined = node + self.frame_ @ (refine_peak(self.weights_, idx) * self.delta_)
        out = bool(np.any(refined < self.lower_) or np.any(refined > self.upper_))
        return refined, node, mean, cov, out

    def posterior_points(self):
        """The lattice's nodes (a new array after each prediction), their probabilities and cells.

        Returns
        -------
        PosteriorPoints
        """
        return PosteriorPoints(self._nodes, self.weights_.ravel(), self._cell)
