"""What the dense and the moving point-mass grids share: the sub-cell peak of a lattice density and weighted moments."""

from __future__ import annotations

import numpy as np

__all__ = ["refine_peak", "weighted_moments", "lattice_moments", "reweight", "chi_square"]

_DESIGNS = {}


def _design_pinv(o):
    """Pseudo-inverse of the quadratic design on the 3^O window, and the window offsets (computed once per O)."""
    if o not in _DESIGNS:
        offsets = np.stack(np.meshgrid(*([np.arange(-1, 2)] * o), indexing="ij"), axis=-1).reshape(-1, o)
        iu = np.triu_indices(o)
        design = np.concatenate([np.ones((offsets.shape[0], 1)), offsets, offsets[:, iu[0]] * offsets[:, iu[1]]], axis=1)
        _DESIGNS[o] = (np.linalg.pinv(design), iu)
    return _DESIGNS[o]


def refine_peak(density, idx):
    """Offset (in cells) of the peak of a quadratic fitted to ``log density`` around node ``idx``.

    Parameters
    ----------
    density : numpy.ndarray, shape (n_1, ..., n_O)
        Non-negative density on a lattice.
    idx : tuple of int
        The node with the largest density.

    Returns
    -------
    numpy.ndarray, shape (O,)
        The offset of the fitted maximum, zero on the lattice's edge, where
        the fit is not concave, or where the maximum lies more than one cell away.
    """
    o = len(idx)
    if any(i == 0 or i == n - 1 for i, n in zip(idx, density.shape)):
        return np.zeros(o)
    pinv, iu = _design_pinv(o)
    window = density[tuple(slice(i - 1, i + 2) for i in idx)]
    logp = np.log(np.maximum(window.reshape(-1), 1e-300))
    coef = pinv @ logp  # the least-squares quadratic (the design has full column rank)
    if o <= 2:  # the same test and step in closed form (no LAPACK call for a 1 x 1 or 2 x 2 system)
        return _small_step(coef.tolist(), o)
    grad = coef[1 : 1 + o]
    hess = np.zeros((o, o))
    hess[iu] = coef[1 + o :]
    hess = hess + hess.T  # diagonal doubled: d2/dx2 of a x^2 is 2a
    try:
        np.linalg.cholesky(-hess)  # raises unless the fit is concave (negative definite)
        step = -np.linalg.solve(hess, grad)
        if np.all(np.abs(step) <= 1.0):
            return step
    except np.linalg.LinAlgError:
        pass
    return np.zeros(o)


def _small_step(coef, o):
    """The Newton step of a 1-D or 2-D quadratic ``coef`` (constant, gradient, upper Hessian terms), or zeros."""
    if o == 1:
        h = 2.0 * coef[2]
        step = [-coef[1] / h] if h < 0 else [0.0]
    else:
        g0, g1, h00, h01, h11 = coef[1], coef[2], 2.0 * coef[3], coef[4], 2.0 * coef[5]
        det = h00 * h11 - h01 * h01
        step = [-(h11 * g0 - h01 * g1) / det, -(h00 * g1 - h01 * g0) / det] if h00 < 0 and det > 0 else [0.0, 0.0]
    return np.array(step) if all(abs(v) <= 1.0 for v in step) else np.zeros(o)


def weighted_moments(points, weights):
    """Mean and covariance of weighted points.

    Parameters
    ----------
    points : numpy.ndarray, shape (P, O)
        The points.
    weights : numpy.ndarray, shape (P,)
        Probabilities (summing to one).

    Returns
    -------
    mean : numpy.ndarray, shape (O,)
    cov : numpy.ndarray, shape (O, O)
    """
    mean = weights @ points
    dev = points - mean
    return mean, (dev * weights[:, None]).T @ dev


def lattice_moments(density, axes):
    """Mean and covariance of a density on a tensor lattice, from its one- and two-coefficient marginals.

    Parameters
    ----------
    density : numpy.ndarray, shape (n_1, ..., n_O)
        Probabilities (summing to one) of the nodes.
    axes : list of numpy.ndarray
        Node coordinates along each axis, shapes (n_j,).

    Returns
    -------
    mean : numpy.ndarray, shape (O,)
    cov : numpy.ndarray, shape (O, O)
        Central moments (computed about the mean, without cancellation).
    """
    o = density.ndim
    everything = tuple(range(o))
    mean = np.empty(o)
    dev = []
    for j, ax in enumerate(axes):
        marg = density.sum(axis=everything[:j] + everything[j + 1:]) if o > 1 else density
        mean[j] = marg @ ax
        dev.append((ax - mean[j], marg))
    cov = np.empty((o, o))
    for j in range(o):
        cov[j, j] = dev[j][1] @ dev[j][0] ** 2
        for k in range(j + 1, o):
            pair = density.sum(axis=tuple(a for a in everything if a not in (j, k))) if o > 2 else density
            cov[j, k] = cov[k, j] = dev[j][0] @ pair @ dev[k][0]
    return mean, cov


def reweight(weights, loglik):
    """Bayes' rule on weighted points in log space: ``w_i L_i``, normalised.

    Parameters
    ----------
    weights : numpy.ndarray, shape (P,)
        Prior probabilities.
    loglik : numpy.ndarray, shape (P,)
        Log-likelihood of the measurement at each point (``-chi2 / 2`` for
        Gaussian residuals, see :mod:`lateralline.estimation.health`).

    Returns
    -------
    numpy.ndarray, shape (P,)
        Posterior probabilities (a prior weight below 1e-300 counts as 1e-300).
    """
    logw = np.log(np.maximum(weights, 1e-300)) + loglik
    post = np.exp(logw - logw.max())
    return post / post.sum()


def chi_square(model, points, w, zw):
    """Squared whitened residual ``|W predict(x) - W z|^2`` of a measurement at each point.

    Parameters
    ----------
    model : MeasurementModel
        Its ``predict`` (vectorised over points).
    points : numpy.ndarray, shape (P, O)
        Coefficients.
    w : numpy.ndarray, shape (R, K)
        The whitener of the outputs that reported.
    zw : numpy.ndarray, shape (R,)
        The whitened measurement.

    Returns
    -------
    numpy.ndarray, shape (P,)
    """
    resid = model.predict(points) @ w.T - zw
    return np.einsum("pr,pr->p", resid, resid)
