"""The filter's posterior over POD coefficients pushed through a mapping to (alpha, Q).

The grid filter's nodes never move, so the mapping is evaluated once per node;
each instant then costs one weighted histogram and one weighted quantile per
parameter (Fig. 5.5: the marginal density of the angle of attack over time).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import ConfigError

__all__ = ["ParameterSummary", "ParameterPosterior"]


@dataclass(frozen=True, eq=False)
class ParameterSummary:
    """Distribution of the flow parameters at one instant.

    Parameters
    ----------
    alpha_density : numpy.ndarray, shape (B,)
        Marginal probability density of the angle of attack on the bins
        [1/rad] (integrates to the posterior mass inside the bins).
    speed_density : numpy.ndarray, shape (S,)
        Marginal density of the flow speed on its bins [s/m].
    alpha_interval : numpy.ndarray, shape (2,)
        Equal-tailed credible interval of alpha [rad].
    speed_interval : numpy.ndarray, shape (2,)
        Equal-tailed credible interval of the speed [m/s].
    alpha_median, speed_median : float
        Posterior medians [rad], [m/s].
    """

    alpha_density: np.ndarray
    speed_density: np.ndarray
    alpha_interval: np.ndarray
    speed_interval: np.ndarray
    alpha_median: float
    speed_median: float


class ParameterPosterior:
    """Marginals of alpha and Q under a filter's grid posterior.

    Parameters
    ----------
    nodes : numpy.ndarray, shape (G, O)
        The filter's grid nodes (``GridBayesFilter.nodes``).
    mapping : object
        Has ``predict(coefficients) -> (alpha [rad], speed [m/s])``.
    alpha_edges : numpy.ndarray, shape (B + 1,)
        Bin edges for the angle-of-attack density [rad], increasing.
    speed_edges : numpy.ndarray, shape (S + 1,)
        Bin edges for the speed density [m/s], increasing.
    credibility : float
        Probability inside the credible intervals (default 0.95).

    Attributes
    ----------
    node_alpha_, node_speed_ : numpy.ndarray, shape (G,)
        The mapping at every node.
    """

    def __init__(self, nodes, mapping, alpha_edges, speed_edges, credibility=0.95):
        if not 0 < credibility < 1:
            raise ConfigError(f"credibility must lie strictly between 0 and 1, got {credibility!r}")
        self.alpha_edges = self._edges(alpha_edges, "alpha_edges")
        self.speed_edges = self._edges(speed_edges, "speed_edges")
        self.credibility = float(credibility)
        a, q = mapping.predict(np.asarray(nodes, dtype=float))
        self.node_alpha_ = np.asarray(a, dtype=float).ravel()
        self.node_speed_ = np.asarray(q, dtype=float).ravel()
        # distinct values (nodes on a grid line share one) and each node's index among them
        self._uniq_a, self._inv_a = np.unique(self.node_alpha_, return_inverse=True)
        self._uniq_q, self._inv_q = np.unique(self.node_speed_, return_inverse=True)
        self._bin_a = np.digitize(self.node_alpha_, self.alpha_edges) - 1
        self._bin_q = np.digitize(self.node_speed_, self.speed_edges) - 1

    @staticmethod
    def _edges(edges, name):
        e = np.asarray(edges, dtype=float)
        if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0):
            raise ConfigError(f"{name} must be at least two increasing values, got shape {e.shape}")
        return e

    @staticmethod
    def _density(weights, bins, edges):
        inside = (bins >= 0) & (bins < edges.size - 1)
        mass = np.bincount(bins[inside], weights=weights[inside], minlength=edges.size - 1)
        return mass / np.diff(edges)

    @staticmethod
    def _quantiles(weights, uniq, inverse, probs):
        w = np.bincount(inverse, weights=weights, minlength=uniq.size)
        cdf = np.cumsum(w) - 0.5 * w  # mid-point rule: each value's mass centred on it
        cdf /= cdf[-1] + 0.5 * w[-1]
        return np.interp(probs, cdf, uniq)

    def summarise(self, posterior):
        """Marginal densities, medians and credible intervals.

        Parameters
        ----------
        posterior : numpy.ndarray, shape (G,) or the grid's shape
            Node probabilities (summing to one).

        Returns
        -------
        ParameterSummary
        """
        w = np.asarray(posterior, dtype=float).ravel()
        if w.size != self.node_alpha_.size:
            raise ConfigError(f"posterior has {w.size} nodes, the mapping was evaluated on {self.node_alpha_.size}")
        tail = 0.5 * (1.0 - self.credibility)
        probs = np.array([tail, 0.5, 1.0 - tail])
        qa = self._quantiles(w, self._uniq_a, self._inv_a, probs)
        qq = self._quantiles(w, self._uniq_q, self._inv_q, probs)
        return ParameterSummary(
            alpha_density=self._density(w, self._bin_a, self.alpha_edges),
            speed_density=self._density(w, self._bin_q, self.speed_edges),
            alpha_interval=qa[[0, 2]],
            speed_interval=qq[[0, 2]],
            alpha_median=float(qa[1]),
            speed_median=float(qq[1]),
        )
