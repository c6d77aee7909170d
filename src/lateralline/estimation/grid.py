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
reach) instead of the whole grid.  A density that small moves no sum in
float64 (each sum carries ~1e-16 relative rounding), so the estimates are
those of the full grid to rounding.  The one case where the dropped tail
could matter, a measurement whose likelihood is more than ~1e-260 times
larger outside the box than anywhere inside it, is detected (the best
chi-square over the whole grid is computed every update, it is the misfit
anyway) and that update is then done on the whole grid.  The search for the
best chi-square uses float32 whitened predictions (half the memory
traffic); the misfit reported is recomputed in float64 at the node found.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..sensors import MeasurementModel
from .._docstrings import fill
from .base import FROM_SETTINGS_SECTIONS, PosteriorPoints, RecursiveFilter
from .health import GaussianResiduals
from .lattice import lattice_moments, refine_peak
from .transition import diffuse_axis, discrete_gaussian_kernel

__all__ = ["GridBayesFilter", "check_bounds"]

_FLOOR = 1e-300  # the prior's floor in log space
_LOG_FLOOR = float(np.log(_FLOOR))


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
        ``residuals.loglik(chi2, dof)`` (default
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
        self._cache = {}
        self._reach = (None, None, None)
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
    def _box_of(self, density, region, relative):
        """Bounding box (inside ``region``) of ``density[region] > relative * max``."""
        sub = density[region]
        keep = sub > relative * sub.max()
        box = []
        for axis, sl in enumerate(region):
            other = tuple(a for a in range(keep.ndim) if a != axis)
            hit = np.flatnonzero(keep.any(axis=other) if other else keep)
            box.append(slice(sl.start + int(hit[0]), sl.start + int(hit[-1]) + 1))
        return tuple(box)

    def _write(self, target, old, new, values):
        """Zero ``target[old]``, then write ``values`` into ``target[new]``."""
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

    def _propagate(self, step):
        """Propagate the posterior through ``step`` into the prior (normalised, returned), on the box (plus the kernel's reach) for a pure diffusion."""
        o = len(self.shape_)
        if step.matrix.shape != (o, o):
            raise ConfigError(f"the transition model has {step.matrix.shape[0]} coefficients, the filter {o}")
        old = self._prior_box
        if step.is_identity and step.is_diagonal:
            if self._reach[0] is not step:  # a transition model returns the same step for the same dt
                sig = step.diffusion_cells(self.spacing_)
                self._reach = (step, sig, [(discrete_gaussian_kernel(float(s)).size // 2 if s > 0 else 0) for s in sig])
            sig, reach = self._reach[1:]
            box = tuple(slice(max(0, b.start - r), min(n, b.stop + r)) for b, r, n in zip(self.box_, reach, self.shape_))
            out = self.posterior_[box]
            for axis, s in enumerate(sig):
                out = diffuse_axis(out, s, axis)
        else:
            box = self._full
            out = step.propagate(self.posterior_, self.spacing_, origin=self.lower_)
        total = out.sum()
        if total > 0:
            out = out / total
        else:
            box, out = self._full, np.full(self.shape_, 1.0 / self.size_)
        self._write(self.prior_, old, box, out)
        self._write(self.posterior_, self.box_, box, out)
        self._prior_box = self.box_ = box
        return self.prior_

    def _whitened(self, available, w):
        key = available.tobytes()
        if key not in self._cache:
            pw = np.ascontiguousarray((self._pred @ w.T).T)  # (R, G)
            half = 0.5 * np.einsum("rg,rg->g", pw, pw)
            self._cache[key] = (pw.reshape((w.shape[0],) + self.shape_), pw.astype(np.float32), half.astype(np.float32))
        return self._cache[key]

    def _assimilate(self, w, zw, available):
        """Multiply the prior by the likelihood on its box (the whole grid when the box could miss the peak); returns the misfit."""
        pw, pw32, half32 = self._whitened(available, w)
        # the best node over the whole grid: max of zw.pw - |pw|^2/2 in float32, its chi-square in float64
        best = int(np.argmax(zw.astype(np.float32) @ pw32 - half32))
        r = pw.reshape(zw.size, -1)[:, best] - zw
        misfit = float(r @ r)
        box = self._prior_box
        for attempt in range(2):
            chi2 = None
            for k in range(zw.size):  # the squared whitened residual, one output at a time over the box
                d = pw[(k,) + box] - zw[k]
                d *= d
                chi2 = d if chi2 is None else np.add(chi2, d, out=chi2)
            logpost = np.log(np.maximum(self.prior_[box], _FLOOR))
            logpost += self.residuals.loglik(chi2, zw.size)
            peak = logpost.max()
            outside = self.size_ - logpost.size
            # a node outside the box holds the floor prior and at most the likelihood of the misfit (+1: the float32 search)
            best_loglik = float(self.residuals.loglik(np.array([misfit]), zw.size)[0])
            if outside == 0 or np.log(outside) + _LOG_FLOOR + best_loglik + 1.0 - peak < np.log(1e-18):
                break
            box = self._full
            self.full_updates_ += 1
        logpost -= peak
        post = np.exp(logpost, out=logpost)
        post /= post.sum()
        self._write(self.posterior_, self.box_, box, post)
        self.box_ = self._box_of(self.posterior_, box, self.support) if self.support > 0 else box
        if self.box_ != box:  # drop what lies below the support in the margin of the box
            keep = self.posterior_[self.box_].copy()
            self._write(self.posterior_, box, self.box_, keep)
        return misfit

    def _summary(self):
        """The best node refined by a quadratic, the best node, the moments over the box; on the boundary: the best node on the grid's edge."""
        box = self.box_
        sub = self.posterior_[box]
        local = np.unravel_index(int(np.argmax(sub)), sub.shape)
        idx = tuple(int(i) + b.start for i, b in zip(local, box))
        mean, cov = lattice_moments(sub, [ax[b] for ax, b in zip(self.axes_, box)])
        node = np.array([ax[i] for ax, i in zip(self.axes_, idx)])
        refined = node + refine_peak(self.posterior_, idx) * self.spacing_
        edge = any(i in (0, n - 1) for i, n in zip(idx, self.shape_))
        return refined, node, mean, cov, edge

    def posterior_points(self):
        """The grid nodes (the same array every call), their probabilities and the cell half-widths.

        Returns
        -------
        PosteriorPoints
        """
        return PosteriorPoints(self._nodes, self.posterior_.ravel(), self._cell)
