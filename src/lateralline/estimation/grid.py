"""Grid (point-mass) recursive Bayesian filter over POD coefficients (eq. 2.10-2.12), on a fixed dense grid.

The density lives on a regular grid over the O coefficients.  Each step:
``predict(dt)`` convolves the posterior with the transition model (Chapman-
Kolmogorov), ``update(z)`` multiplies by the Gaussian likelihood of the
pressure differences, computed in log space and normalised.  The model
prediction ``D_s`` on the grid is fixed, so it is computed (and whitened)
once per set of reporting sensors.

What makes it fast, without changing its numbers: the posterior is kept
exactly zero below ``support`` (1e-30) times its maximum, and every step
works on the bounding box of what is left (plus the diffusion kernel's
reach) instead of the whole grid: a few hundred to two thousand cells of
151^2 at two modes.  The random-walk prediction on the box is one small
banded matrix product per axis (the exact-variance discrete Gaussian kernel
of :func:`~lateralline.estimation.transition.diffuse_axis`, as a matrix built
once per time step).  The misfit, the smallest chi-square over the whole
grid, is the squared distance from the whitened measurement to the nearest
whitened prediction: one exact k-d tree query (a tree per set of reporting
sensors, built once).  What the box leaves out is bounded at every update:

* ``B``, a bound on the density outside the box relative to the kept mass,
  is carried from step to step: a diffusion only averages (it cannot raise
  the bound, the box grows by the kernel's reach), an update multiplies it
  by the largest likelihood anywhere (that of the misfit) over the kept
  evidence, and the cut adds ``support`` times the maximum;
* the mass outside the box is then at most ``n_out B max L / Z``; where that
  could exceed 1e-13 of the kept mass (a measurement that the posterior did
  not expect: the flow jumped), the update is done on the whole grid
  (``full_updates_`` counts them, ``outside_bound_`` is the bound).

tests/estimation/test_filters.py runs the filter beside the dense grid on
the chapter-4 study and checks the same MAP and posterior on every sample
and the dense grid's mass outside the box below 1e-12.  After a jump of the
flow the dense grid's posterior travels through its own tail, far below
1e-30 of its maximum: ``support = 1e-200`` keeps enough of it for the same
MAP on every sample (tested), the default lags for a while (measured in
docs/performance.md).
"""

from __future__ import annotations

import math
import weakref

import numpy as np
from scipy.spatial import cKDTree

from .._docstrings import fill
from ..errors import ConfigError
from ..sensors import MeasurementModel
from .base import FROM_SETTINGS_SECTIONS, PosteriorPoints, RecursiveFilter
from .health import GaussianResiduals
from .lattice import lattice_moments, refine_peak
from .transition import diffuse_axis, discrete_gaussian_kernel

__all__ = ["GridBayesFilter", "check_bounds"]

#: Per measurement model (weakly held) and grid (bounds, shape): its whitened predictions and k-d trees by sensor set.
_SHARED = weakref.WeakKeyDictionary()
_FLOOR = 1e-300  # the prior's floor in log space
_LOG_FLOOR = float(np.log(_FLOOR))
_OUTSIDE = 1e-13  # the largest mass outside the box (relative to the kept mass) an update may leave out


def check_bounds(model, lower, upper):
    """Grid bounds as float arrays of shape (O,), checked.

    Parameters
    ----------
    model : MeasurementModel
        Gives O.
    lower, upper : array_like, shape (O,)
        Bounds per coefficient.

    Returns
    -------
    lower, upper : numpy.ndarray, shape (O,)

    Raises
    ------
    ConfigError
        On a wrong length or ``upper <= lower``.
    """
    lower = np.asarray(lower, dtype=float)
    upper = np.asarray(upper, dtype=float)
    o = model.n_modes
    if lower.shape != (o,) or upper.shape != (o,):
        raise ConfigError(f"grid bounds must have {o} entries, got {lower.shape} and {upper.shape}")
    if np.any(upper <= lower):
        raise ConfigError(f"grid upper bounds {upper.tolist()} must exceed lower bounds {lower.tolist()}")
    return lower, upper




class GridBayesFilter(RecursiveFilter):
    """Point-mass Bayesian filter on a regular coefficient grid.

    Parameters
    ----------
    model : MeasurementModel
        Predicts the outputs (e.g. the pairwise pressure differences) from
        coefficients and whitens their residuals (its noise is the noise the
        likelihood assumes).
    lower, upper : array_like, shape (O,)
        Grid bounds per coefficient.
    n_points : int or array_like of int, shape (O,)
        Grid nodes per coefficient.
    transition : TransitionModel
        Prior over one step: ``step(dt, control)``.
    support : float
        Posterior values below ``support`` times the maximum are set to zero
        (0 keeps the whole grid every step).
    residuals : object, optional
        Likelihood of the squared whitened residual norms,
        ``residuals.loglik(chi2, dof)``, decreasing in ``chi2`` (default
        :class:`~lateralline.estimation.health.GaussianResiduals`, eq. 2.10;
        :class:`~lateralline.estimation.health.StudentTResiduals` is robust to outliers).

    Attributes
    ----------
    axes_ : list of numpy.ndarray
        Node coordinates per coefficient.
    posterior_, prior_ : numpy.ndarray, shape (n_1, ..., n_O)
        Densities (normalised to sum 1) after the last update / prediction.
    box_ : tuple of slice
        Bounding box of the posterior's non-zero values.
    misfit_ : float
        Smallest chi-square ``-2 max log-likelihood`` of the last update over
        the whole grid (NaN if it had no data).
    dof_ : int
        Independent outputs of the last update (rows of the model's whitener):
        N - 1 of the reporting sensors for the exact likelihood of the
        differences, all their pairs for eq. 2.11.
    full_updates_ : int
        Updates that had to use the whole grid since the last reset.
    outside_bound_ : float
        Bound on the mass outside the box that the last update left out,
        relative to the mass kept (below 1e-13, or 0 after a whole-grid update).
    """

    def __init__(self, model: MeasurementModel, lower, upper, n_points, transition, support=1e-30, residuals=None):
        lower, upper = check_bounds(model, lower, upper)
        o = model.n_modes
        n = np.broadcast_to(np.asarray(n_points, dtype=int), (o,))
        if np.any(n < 3):
            raise ConfigError(f"filter grid needs at least 3 nodes per coefficient, got {n.tolist()}")
        if not 0 <= support < 1e-20:
            raise ConfigError(f"grid support threshold must be in [0, 1e-20), got {support!r}")
        super().__init__(model, transition)
        self.support = float(support)
        self.residuals = GaussianResiduals() if residuals is None else residuals
        self.lower_ = lower
        self.axes_ = [np.linspace(lo, hi, k) for lo, hi, k in zip(lower, upper, n)]
        self.spacing_ = (upper - lower) / (n - 1)
        self.shape_ = tuple(int(k) for k in n)
        self.size_ = int(np.prod(self.shape_))
        mesh = np.meshgrid(*self.axes_, indexing="ij")
        self._nodes = np.stack([m.ravel() for m in mesh], axis=1)  # (G, O)
        self._pred = model.predict(self._nodes)  # (G, K)
        self._cell = np.diag(0.5 * self.spacing_)
        self._full = tuple(slice(0, k) for k in self.shape_)
        self._others = [tuple(a for a in range(o) if a != axis) for axis in range(o)]
        self._powers = [np.stack([np.ones(k), np.arange(k), np.arange(k) ** 2.0]) for k in self.shape_]  # (3, n) per axis
        try:  # shared by the grids of this model over the same nodes; a model that cannot be weakly keyed keeps its own
            self._cache = _SHARED.setdefault(model, {}).setdefault((lower.tobytes(), upper.tobytes(), self.shape_), {})
        except TypeError:
            self._cache = {}
        self._kernels = {}
        self.reset()

    @classmethod
    @fill(sections=FROM_SETTINGS_SECTIONS)
    def from_settings(cls, model, lower, upper, n_points, transition, section, branch=None, residuals=None):
        """The dense grid of ``n_points`` nodes over the bounds.

        {sections}
        """
        return cls(model, lower, upper, n_points, transition, residuals=residuals)

    @property
    def nodes(self):
        """All grid nodes, shape (G, O)."""
        return self._nodes

    # ------------------------------------------------------------ the box
    def _box_of(self, sub, region, threshold):
        """Bounding box (inside ``region``, the part of the grid ``sub`` is) of ``sub > threshold``."""
        keep = sub > threshold
        box = []
        for axis, sl in enumerate(region):
            hit = np.flatnonzero(keep.any(axis=self._others[axis]) if keep.ndim > 1 else keep)
            box.append(slice(sl.start + int(hit[0]), sl.start + int(hit[-1]) + 1))
        return tuple(box)

    @staticmethod
    def _write(target, old, new, values):
        """Zero ``target[old]`` (unless ``new`` covers it), then write ``values`` into ``target[new]``."""
        if not all(n.start <= o.start and o.stop <= n.stop for o, n in zip(old, new)):
            target[old] = 0.0
        target[new] = values

    def reset(self, prior=None):
        """Start again from ``prior`` (shape of the grid), or a uniform density."""
        if prior is None:
            prior = np.ones(self.shape_)
        prior = np.asarray(prior, dtype=float)
        if prior.shape != self.shape_ or np.any(prior < 0) or not prior.sum() > 0:
            raise ConfigError(f"prior must be a non-negative array of shape {self.shape_}")
        self.posterior_ = prior / prior.sum()
        self.prior_ = self.posterior_.copy()
        self.box_ = self._prior_box = self._box_of(self.posterior_, self._full, 0.0)  # where the prior is not zero
        self.misfit_, self.dof_ = float("nan"), 0
        self.full_updates_ = 0
        self.outside_bound_ = 0.0
        self._log_out = -np.inf  # log of a bound on the density outside the box (relative to the kept mass): zero there

    # ------------------------------------------------------------ predict
    def _diffusion(self, step):
        """Per axis the diffusion as a banded matrix (None: no spread) and its reach in cells, cached per step."""
        if step not in self._kernels:
            if len(self._kernels) > 16:
                self._kernels.clear()
            mats, reach = [], []
            for n, s in zip(self.shape_, step.diffusion_cells(self.spacing_)):
                if s > 0:  # column j: the response to a unit mass at node j, exactly what diffuse_axis does
                    mats.append(np.ascontiguousarray(diffuse_axis(np.eye(n), float(s), 0)))
                    reach.append(discrete_gaussian_kernel(float(s)).size // 2 if 7.0 * s + 4.0 <= n - 1 else n - 1)
                else:
                    mats.append(None)
                    reach.append(0)
            self._kernels[step] = (mats, reach)
        return self._kernels[step]

    def _propagate(self, step):
        """Propagate the posterior through ``step`` into the prior (normalised, returned), on the box (plus the kernel's reach) for a pure diffusion."""
        o = len(self.shape_)
        if step.matrix.shape != (o, o):
            raise ConfigError(f"the transition model has {step.matrix.shape[0]} coefficients, the filter {o}")
        old = self._prior_box
        if step.is_identity and step.is_diagonal:
            mats, reach = self._diffusion(step)
            src = self.box_
            box = tuple(slice(max(0, b.start - r), min(n, b.stop + r)) for b, r, n in zip(src, reach, self.shape_))
            out = self.posterior_[src]
            for axis, k in enumerate(mats):
                if k is None:
                    continue
                k = k[box[axis], src[axis]]
                if out.ndim == 2:
                    out = k @ out if axis == 0 else out @ k.T
                else:
                    out = np.moveaxis(np.tensordot(k, out, axes=(1, axis)), 0, axis)
        else:  # a moving density: the whole grid (the tail outside the box, below the bound, moves with it)
            box = self._full
            out = step.propagate(self.posterior_, self.spacing_, origin=self.lower_)
        total = out.sum()
        if total > 0:
            out /= total
            self._log_out -= math.log(total)  # outside the box the density is only averaged: the bound holds, renormalised
        else:
            box, out = self._full, np.full(self.shape_, 1.0 / self.size_)
        self._write(self.prior_, old, box, out)
        self._write(self.posterior_, self.box_, box, out)
        self._prior_box = self.box_ = box
        return self.prior_

    # ------------------------------------------------------------ update
    def _whitened(self, available, w):
        """Per sensor set: the whitened predictions (*shape, R), their squared norms (*shape) and a k-d tree of them.

        Shared by the grids of one measurement model over the same nodes (a study makes one filter per run):
        read-only arrays, built once.
        """
        key = available.tobytes()
        if key not in self._cache:
            pw = (self._pred @ w.T).reshape(self.shape_ + (w.shape[0],))
            sq = np.einsum("...r,...r->...", pw, pw)
            tree = cKDTree(pw.reshape(-1, w.shape[0]))
            pw.flags.writeable = sq.flags.writeable = False
            self._cache[key] = (pw, sq, tree)
        return self._cache[key]

    @staticmethod
    def _chi2(pw, sq, zw):
        """``|pw - zw|^2`` over the last axis, as ``|pw|^2 - 2 pw.zw + |zw|^2`` (one matrix-vector product)."""
        chi2 = pw @ zw
        chi2 *= -2.0
        chi2 += sq
        chi2 += float(zw @ zw)
        return chi2

    def _assimilate(self, w, zw, available):
        """Multiply the prior by the likelihood on its box (the whole grid when the box could miss mass); returns the misfit."""
        pw, sq, tree = self._whitened(available, w)
        misfit = float(tree.query(zw)[0]) ** 2  # the nearest whitened prediction over the whole grid
        box = self._prior_box
        while True:
            chi2 = self._chi2(pw[box], sq[box], zw)
            logpost = np.log(np.maximum(self.prior_[box], _FLOOR))
            logpost += self.residuals.loglik(chi2, zw.size)
            peak = float(logpost.max())
            logpost -= peak
            post = np.exp(logpost, out=logpost)
            total = float(post.sum())
            if box == self._full:
                log_out = -np.inf
                self.outside_bound_ = 0.0
                break
            # outside the box: at most the carried bound (or the prior's floor) times the best likelihood anywhere
            log_out = max(self._log_out, _LOG_FLOOR) + float(self.residuals.loglik(misfit, zw.size)) - peak - math.log(total)
            self.outside_bound_ = (self.size_ - post.size) * math.exp(min(log_out, 700.0))
            if self.outside_bound_ < _OUTSIDE:
                break
            box = self._full
            self.full_updates_ += 1
        post /= total
        self._write(self.posterior_, self.box_, box, post)
        self._log_out = log_out
        self.box_ = self._box_of(post, box, self.support / total) if self.support > 0 else box  # the maximum is 1 / total
        if self.box_ != box:  # drop what lies below the support in the margin of the box, and bound it
            keep = self.posterior_[self.box_].copy()
            self.posterior_[box] = 0.0
            self.posterior_[self.box_] = keep
            self._log_out = max(self._log_out, math.log(self.support / total))
        return min(misfit, float(chi2.min()))

    # ------------------------------------------------------------ summary
    def _summary(self):
        """The best node refined by a quadratic, the best node, the moments over the box; on the boundary: the best node on the grid's edge."""
        box = self.box_
        sub = self.posterior_[box]
        local = np.unravel_index(int(np.argmax(sub)), sub.shape)
        idx = tuple(int(i) + b.start for i, b in zip(local, box))
        mean, cov = self._moments(sub, box)
        node = np.array([ax[i] for ax, i in zip(self.axes_, idx)])
        refined = node + refine_peak(self.posterior_, idx) * self.spacing_
        edge = any(i in (0, n - 1) for i, n in zip(idx, self.shape_))
        return refined, node, mean, cov, edge

    def _moments(self, sub, box):
        """Mean and covariance of the posterior on ``box`` (``sub``): for two coefficients from its 3 x 3 power moments
        in cells from the box's corner (two small products), else :func:`~lateralline.estimation.lattice.lattice_moments`."""
        if sub.ndim != 2:
            return lattice_moments(sub, [ax[b] for ax, b in zip(self.axes_, box)])
        m = (self._powers[0][:, : sub.shape[0]] @ sub @ self._powers[1][:, : sub.shape[1]].T).tolist()
        k0, k1 = m[1][0], m[0][1]
        h0, h1 = self.spacing_.tolist()
        mean = np.array([self.axes_[0][box[0].start] + h0 * k0, self.axes_[1][box[1].start] + h1 * k1])
        c01 = (m[1][1] - k0 * k1) * h0 * h1
        return mean, np.array([[(m[2][0] - k0 * k0) * h0 * h0, c01], [c01, (m[0][2] - k1 * k1) * h1 * h1]])

    def posterior_points(self):
        """The grid nodes (the same array every call), their probabilities and the cell half-widths.

        Returns
        -------
        PosteriorPoints
        """
        return PosteriorPoints(self._nodes, self.posterior_.ravel(), self._cell)
