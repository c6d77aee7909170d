"""The filter's posterior over POD coefficients pushed through a mapping to (alpha, Q).

Every filter describes its posterior by weighted points
(:class:`~lateralline.estimation.base.PosteriorPoints`); the dense grid's
nodes never move, so the mapping is evaluated once per node and each instant
then costs one weighted histogram and one weighted quantile per parameter
(Fig. 5.5: the marginal density of the angle of attack over time); points
that move are mapped anew each step.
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


class _BoxMixture:
    """CDF of a mixture of uniform densities on fixed intervals, with per-call weights.

    Each grid cell of the filter maps to an interval of the parameter (its
    image under the mapping, to first order); the events (interval ends) are
    sorted once, so each call is one cumulative sum over them.  Events of
    points with zero weight add exact zeros to both sums, so only the span
    from the first to the last event of a weighted point is summed; before it
    the sums are the (signed) zeros of an empty mixture, after it the slope is
    constant: the same floating-point operations in the same order as the
    sums over every event, at the cost of the weighted span (the dense
    grid's posterior is zero outside a small box).
    """

    def __init__(self, centre, half_width):
        scale = max(float(np.abs(centre).max()), 1.0)
        half = np.maximum(half_width, 1e-12 * scale)
        pos = np.concatenate([centre - half, centre + half])
        self.order = np.argsort(pos, kind="stable")
        self.x = pos[self.order]
        n = centre.size
        node = np.concatenate([np.arange(n), np.arange(n)])[self.order]
        sign = np.concatenate([np.ones(n), -np.ones(n)])[self.order]
        self.node = node
        self.gain = sign / (2.0 * half[node])  # slope change per unit weight
        self.dx = np.diff(self.x)
        rank = np.empty(2 * n, dtype=np.intp)
        rank[self.order] = np.arange(2 * n)
        self._first, self._last = rank[:n], rank[n:]  # sorted positions of each point's two events
        # the two sums of an empty mixture (all weights +0) are signed zeros: the head of every call's sums
        zero_slope = np.cumsum(self.gain * 0.0)
        self._zero_slope = np.signbit(zero_slope)
        self._zero_cdf = np.flatnonzero(np.signbit(np.concatenate([[0.0], np.cumsum(zero_slope[:-1] * self.dx)])))
        self._exact_zeros = bool(np.all(np.isfinite(self.gain)) and np.all(self.dx >= 0))

    def _full(self, weights):
        slope = np.cumsum(self.gain * weights[self.node])
        cdf = np.concatenate([[0.0], np.cumsum(slope[:-1] * self.dx)])
        return cdf / cdf[-1]

    def _span(self, weights, hit):
        """The normalised CDF, summing over the weighted points' span of events only; None where that would not be exact."""
        if not self._exact_zeros or hit.size == 0 or np.signbit(weights).any():
            return None
        pos = np.sort(np.concatenate([self._first[hit], self._last[hit]]))  # the weighted events, in sorted order
        terms = self.gain[pos] * weights[self.node[pos]]
        i0, m = int(pos[0]), self.x.size
        if i0 > 0:  # continue the empty mixture's sum: the same additions in the same order
            terms = np.concatenate([[-0.0 if self._zero_slope[i0 - 1] else 0.0], terms])
        level = np.cumsum(terms)[1 if i0 > 0 else 0:]  # the slope after each weighted event
        if not np.all(level != 0):  # a zero's sign would depend on the unweighted events after it
            return None
        cdf = np.empty(m)
        cdf[:i0 + 1] = 0.0
        cdf[self._zero_cdf[self._zero_cdf <= i0]] = -0.0
        # zero weights add exact zeros: from i0 to event m - 2 the slope is the level of the last weighted event
        steps = cdf[i0 + 1:]
        np.multiply(np.repeat(level, np.diff(np.append(pos, m - 1))), self.dx[i0:], out=steps)
        if i0 > 0 and steps[0] == 0:  # the sum would start from the signed zero cdf[i0]
            return None
        np.cumsum(steps, out=steps)
        cdf /= cdf[-1]
        return cdf

    def cdf(self, weights, hit=None):
        """The mixture's CDF at the sorted events ``x`` for ``weights`` (P,); ``hit``: ``np.flatnonzero(weights)``."""
        cdf = self._span(weights, np.flatnonzero(weights != 0) if hit is None else hit)
        return self._full(weights) if cdf is None else cdf


class ParameterPosterior:
    """Marginals of alpha and Q under a filter's posterior, given as weighted points.

    Each point's probability is spread uniformly over the image of its cell
    (to first order: ``+-sum_j |d param / d c . e_j|`` around the point's
    value, with ``e_j`` the cell's half-edge vectors), so a grid density has
    no gaps between the discrete values of the nodes and the quantiles
    interpolate between them; points without a cell (particles, a
    Gaussian's quadrature points) are point masses.

    The mapping is evaluated once per set of points: a filter whose points
    do not move (the dense grid) returns the same array every step, so each
    instant then costs one weighted cumulative sum per parameter; points
    that move are mapped at each step.

    Parameters
    ----------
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
    node_alpha_, node_speed_ : numpy.ndarray, shape (P,)
        The mapping at the points of the last summary.
    """

    def __init__(self, mapping, alpha_edges, speed_edges, credibility=0.95):
        if not 0 < credibility < 1:
            raise ConfigError(f"credibility must lie strictly between 0 and 1, got {credibility!r}")
        self.mapping = mapping
        self.alpha_edges = self._edges(alpha_edges, "alpha_edges")
        self.speed_edges = self._edges(speed_edges, "speed_edges")
        self.credibility = float(credibility)
        self._key = None

    def _prepare(self, points, cell):
        """Map the points (and their cells' corners along each edge) and sort the mixture events."""
        nodes = np.asarray(points, dtype=float)
        a, q = self.mapping.predict(nodes)
        self.node_alpha_ = np.asarray(a, dtype=float).ravel()
        self.node_speed_ = np.asarray(q, dtype=float).ravel()
        half_a = np.zeros_like(self.node_alpha_)
        half_q = np.zeros_like(self.node_speed_)
        if cell is not None:
            cell = np.asarray(cell, dtype=float)
            if cell.shape != (nodes.shape[1], nodes.shape[1]):
                raise ConfigError(f"cell must be {nodes.shape[1]} x {nodes.shape[1]} half-edge vectors, got shape {cell.shape}")
            for j in range(cell.shape[1]):
                a_hi, q_hi = self.mapping.predict(nodes + cell[:, j])
                a_lo, q_lo = self.mapping.predict(nodes - cell[:, j])
                half_a += 0.5 * np.abs(np.ravel(a_hi) - np.ravel(a_lo))
                half_q += 0.5 * np.abs(np.ravel(q_hi) - np.ravel(q_lo))
        self._alpha = _BoxMixture(self.node_alpha_, half_a)
        self._speed = _BoxMixture(self.node_speed_, half_q)

    @staticmethod
    def _edges(edges, name):
        e = np.asarray(edges, dtype=float)
        if e.ndim != 1 or e.size < 2 or np.any(np.diff(e) <= 0):
            raise ConfigError(f"{name} must be at least two increasing values, got shape {e.shape}")
        return e

    def _marginal(self, mix, weights, hit, edges, probs):
        cdf = mix.cdf(weights, hit)
        density = np.diff(np.interp(edges, mix.x, cdf)) / np.diff(edges)
        # the CDF is non-decreasing; a probability strictly between two levels falls in one rising segment
        quant = np.interp(probs, cdf, mix.x)
        return density, quant

    def summarise(self, posterior):
        """Marginal densities, medians and credible intervals.

        Parameters
        ----------
        posterior : PosteriorPoints
            A filter's ``posterior_points()``: points (P, O), probabilities
            (P,) summing to one, and the cell half-edges or None.

        Returns
        -------
        ParameterSummary
        """
        points, cell = posterior.points, posterior.cell
        if self._key is None or self._key[0] is not points or self._key[1] is not cell:
            self._prepare(points, cell)
            self._key = (points, cell)
        w = np.asarray(posterior.weights, dtype=float).ravel()
        if w.size != self.node_alpha_.size:
            raise ConfigError(f"posterior has {w.size} weights for {self.node_alpha_.size} points")
        tail = 0.5 * (1.0 - self.credibility)
        probs = np.array([tail, 0.5, 1.0 - tail])
        hit = np.flatnonzero(w != 0)
        da, qa = self._marginal(self._alpha, w, hit, self.alpha_edges, probs)
        dq, qq = self._marginal(self._speed, w, hit, self.speed_edges, probs)
        return ParameterSummary(
            alpha_density=da, speed_density=dq, alpha_interval=qa[[0, 2]], speed_interval=qq[[0, 2]],
            alpha_median=float(qa[1]), speed_median=float(qq[1]),
        )
