"""Grid (point-mass) recursive Bayesian filter over POD coefficients (eq. 2.10-2.12).

The density lives on a regular grid over the O coefficients.  Each step:
``predict(dt)`` convolves the posterior with the transition model (Chapman-
Kolmogorov), ``update(z)`` multiplies by the Gaussian likelihood of the
pressure differences, computed in log space and normalised.  The model
prediction ``D_s`` on the grid is fixed, so it is computed once.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..sensors import MeasurementModel
from .base import FilterEstimate
from .health import GaussianResiduals

__all__ = ["GridBayesFilter"]


class GridBayesFilter:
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
        Prior over one step: ``propagate(density, spacing, dt)``.
    residuals : object, optional
        Likelihood of the squared whitened residual norms,
        ``residuals.loglik(chi2, dof)`` (default
        :class:`~lateralline.estimation.health.GaussianResiduals`, eq. 2.10).

    Attributes
    ----------
    axes_ : list of numpy.ndarray
        Node coordinates per coefficient.
    posterior_, prior_ : numpy.ndarray, shape (n_1, ..., n_O)
        Densities (normalised to sum 1) after the last update / prediction.
    log_likelihood_ : numpy.ndarray or None
        Log-likelihood of the last measurement on the grid.
    misfit_ : float
        Smallest chi-square ``-2 max log_likelihood_`` of the last update
        (NaN if it had no data).
    dof_ : int
        Independent outputs of the last update (rows of the model's whitener):
        N - 1 of the reporting sensors for the exact likelihood of the
        differences, all their pairs for eq. 2.11.
    """

    def __init__(self, model: MeasurementModel, lower, upper, n_points, transition, residuals=None):
        lower = np.asarray(lower, dtype=float)
        upper = np.asarray(upper, dtype=float)
        o = model.n_modes
        if lower.shape != (o,) or upper.shape != (o,):
            raise ConfigError(f"grid bounds must have {o} entries, got {lower.shape} and {upper.shape}")
        if np.any(upper <= lower):
            raise ConfigError(f"grid upper bounds {upper.tolist()} must exceed lower bounds {lower.tolist()}")
        n = np.broadcast_to(np.asarray(n_points, dtype=int), (o,))
        if np.any(n < 3):
            raise ConfigError(f"filter grid needs at least 3 nodes per coefficient, got {n.tolist()}")
        self.model = model
        self.transition = transition
        self.residuals = GaussianResiduals() if residuals is None else residuals
        self.axes_ = [np.linspace(lo, hi, k) for lo, hi, k in zip(lower, upper, n)]
        self.spacing_ = (upper - lower) / (n - 1)
        self.shape_ = tuple(int(k) for k in n)
        mesh = np.meshgrid(*self.axes_, indexing="ij")
        self._nodes = np.stack([m.ravel() for m in mesh], axis=1)  # (G, O)
        self._pred = model.predict(self._nodes)  # (G, K)
        self._cache = {}
        self.reset()

    @property
    def nodes(self):
        """All grid nodes, shape (G, O)."""
        return self._nodes

    def reset(self, prior=None):
        """Start again from ``prior`` (shape of the grid), or a uniform density."""
        if prior is None:
            prior = np.ones(self.shape_)
        prior = np.asarray(prior, dtype=float)
        if prior.shape != self.shape_ or np.any(prior < 0) or not prior.sum() > 0:
            raise ConfigError(f"prior must be a non-negative array of shape {self.shape_}")
        self.posterior_ = prior / prior.sum()
        self.prior_ = self.posterior_.copy()
        self.log_likelihood_ = None
        self.misfit_, self.dof_ = float("nan"), 0

    def predict(self, dt):
        """Propagate the posterior over ``dt`` seconds into the prior."""
        if not dt >= 0:
            raise ConfigError(f"time step must be non-negative, got {dt!r} s")
        prior = self.transition.propagate(self.posterior_, self.spacing_, dt)
        total = prior.sum()
        self.prior_ = prior / total if total > 0 else np.full(self.shape_, 1.0 / prior.size)
        self.posterior_ = self.prior_.copy()
        return self.prior_

    def _whitened(self, available):
        key = available.tobytes()
        if key not in self._cache:
            w = self.model.whitener(available)
            self._cache[key] = (w, self._pred @ w.T)
        return self._cache[key]

    def update(self, z):
        """Assimilate one measurement vector.

        Parameters
        ----------
        z : numpy.ndarray, shape (K,) or None
            The model's outputs (``model.observe`` of the readings, e.g.
            pressure differences [Pa]); NaN entries are missing.  ``None`` (or
            all missing) skips the update, leaving the posterior equal to the prior.

        Returns
        -------
        FilterEstimate
        """
        self.misfit_, self.dof_ = float("nan"), 0
        if z is not None:
            z = np.asarray(z, dtype=float)
            if z.shape != (self.model.n_outputs,):
                raise ConfigError(f"measurement must have {self.model.n_outputs} outputs, got shape {z.shape}")
            w, pred_w = self._whitened(np.isfinite(z))
            if w.shape[0]:
                resid = pred_w - w @ np.nan_to_num(z)
                chi2 = np.einsum("gr,gr->g", resid, resid)
                loglik = self.residuals.loglik(chi2, w.shape[0]).reshape(self.shape_)  # the likelihood of the whitened residuals
                self.log_likelihood_ = loglik
                self.misfit_ = float(chi2.min())
                self.dof_ = int(w.shape[0])
                logpost = np.log(np.maximum(self.prior_, 1e-300)) + loglik
                logpost -= logpost.max()
                post = np.exp(logpost)
                self.posterior_ = post / post.sum()
        return self.estimate()

    def estimate(self):
        """MAP, mean, covariance and misfit of the current posterior.

        Returns
        -------
        FilterEstimate
            ``on_boundary`` is True when the best node lies on the edge of the grid.
        """
        post = self.posterior_
        flat = post.ravel()
        mean = flat @ self._nodes
        dev = self._nodes - mean
        cov = (dev * flat[:, None]).T @ dev
        idx = np.unravel_index(int(np.argmax(flat)), self.shape_)
        node = np.array([ax[i] for ax, i in zip(self.axes_, idx)])
        refined = node + self._refine_peak(post, idx) * self.spacing_
        edge = any(i in (0, n - 1) for i, n in zip(idx, self.shape_))
        return FilterEstimate(map=refined, map_node=node, mean=mean, cov=cov, misfit=self.misfit_, dof=self.dof_, on_boundary=edge)

    def _refine_peak(self, post, idx):
        """Offset (in cells) of the peak of a quadratic fitted around node ``idx``."""
        o = len(idx)
        if any(i == 0 or i == n - 1 for i, n in zip(idx, self.shape_)):
            return np.zeros(o)
        offsets = np.stack(np.meshgrid(*([np.arange(-1, 2)] * o), indexing="ij"), axis=-1).reshape(-1, o)
        window = post[tuple(slice(i - 1, i + 2) for i in idx)]
        logp = np.log(np.maximum(window.reshape(-1), 1e-300))
        iu = np.triu_indices(o)
        design = np.concatenate(
            [np.ones((offsets.shape[0], 1)), offsets, offsets[:, iu[0]] * offsets[:, iu[1]]], axis=1
        )
        coef, *_ = np.linalg.lstsq(design, logp, rcond=None)
        grad = coef[1 : 1 + o]
        hess = np.zeros((o, o))
        hess[iu] = coef[1 + o :]
        hess = hess + hess.T  # diagonal doubled: d2/dx2 of a x^2 is 2a
        try:
            eig = np.linalg.eigvalsh(hess)
            if np.all(eig < 0):
                step = -np.linalg.solve(hess, grad)
                if np.all(np.abs(step) <= 1.0):
                    return step
        except np.linalg.LinAlgError:
            pass
        return np.zeros(o)
