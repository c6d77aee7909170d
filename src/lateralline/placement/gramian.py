"""Sensor placement by empirical observability (thesis sec. 3.3, eq. 3.2-3.7), and beyond.

Two empirical observability Gramians of the static map from POD
coefficients ``Lambda`` (O of them) to what the sensors read, both formed
from central differences ``+-eps_i`` about an operating point ``Lambda_0``:

*thesis* (eq. 3.2-3.3)
    the output is one number, ``Dp_sum = sum_k |D_k|`` (all N(N-1)/2
    pairwise differences), so ``W_ij = dp_i dp_j / (4 eps_i eps_j)`` with
    ``dp_i = Dp_sum(Lambda_0 + eps_i e_i) - Dp_sum(Lambda_0 - eps_i e_i)``:
    a rank-one matrix.  Indices ``I_1 = -log W_11``, ``I_2 = -log W_22``,
    ``I_3 = -log(W_11 + W_22)`` and ``I_c = l_1 I_1 + l_2 I_2 + l_3 I_3``
    (eq. 3.4-3.7); lower is better.
*output* (the standard one)
    the output is the whole measurement vector ``D`` whitened by the
    covariance of the differences, ``W_ij = <R dD_i, R dD_j> / (4 eps_i eps_j)``.
    With independent sensor noise of one standard deviation ``sigma`` the
    whitened differences carry exactly the information of the pressures
    minus their common mode, so ``W = G^T (I - 11^T/N) G / sigma^2`` with
    ``G`` (N, O) the central-difference pressure sensitivities of the N
    sensors: this is how the vectorised sweep evaluates it.  For any
    quadratic model (all of ours: ``D`` is a quadratic form in
    ``[1, Lambda]``) central differences are exact, so ``W = J^T R^T R J``
    for every ``eps``; ``eps`` matters only for the thesis' ``|.|``.

Symmetry: at ``alpha = 0`` the flow past the symmetric foil is mirror
symmetric and the second POD mode is antisymmetric, so for a mirror-symmetric
layout ``Dp_sum`` is an *even* function of ``c_2``: ``dp_2 = 0`` exactly,
``W_22 = 0`` and ``I_2 = +inf`` at every symmetric placement (the whole
vector still observes ``c_2``: the differences across the body change sign).
Values of ``dp`` below ``rtol`` times ``Dp_sum`` are rounding and set to 0.

Several operating points (the envelope): either the Gramian is averaged over
them (information summed; dominated by the fast, high-alpha conditions whose
pressure signals are strongest) or each point's cost is averaged (a placement
blind at some condition pays for it there); see :func:`placement_costs`.

Sign ambiguity: pressure is quadratic in ``Lambda``, so ``D(-Lambda) =
D(Lambda)`` and both Gramians are the same at ``-Lambda_0``; they measure
local observability only (the filter's grid excludes the mirror branch).

Placements are integer index arrays into a grid of candidate polar angles;
everything is vectorised over placements (no Python loop over them).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..constants import WATER_DENSITY
from ..errors import ConfigError
from ..sensors import pair_indices

__all__ = [
    "COSTS",
    "circular_distance_deg", "separation_ok", "empirical_gramian",
    "SurfaceSensitivity", "surface_sensitivity", "thesis_gramians", "output_gramians",
    "placement_costs", "thesis_indices", "gramian_measures", "measure_costs",
]

#: Cost (lower is better) derived from each scalar measure of the output Gramian, by name.
COSTS = {"min_eig": "neg_log_min_eig", "cond": "log_cond", "trace_inv": "log_trace_inv"}

_CHUNK = 2_000_000  # array elements per vectorised block
#: Largest pair table (A*O)^2 kept in memory; beyond it output Gramians loop over the operating points.
PAIR_TABLE_LIMIT = 16_000_000


def circular_distance_deg(a, b):
    """Smallest angle between polar angles, across the 0/360 wrap.

    Parameters
    ----------
    a, b : array_like
        Angles [deg], broadcast together.

    Returns
    -------
    numpy.ndarray
        Distances in [0, 180] [deg].
    """
    return np.abs((np.asarray(a, float) - np.asarray(b, float) + 180.0) % 360.0 - 180.0)


def separation_ok(angles_deg, min_separation_deg):
    """Whether every pair of sensors is at least the minimum separation apart.

    Parameters
    ----------
    angles_deg : array_like, shape (..., N)
        Polar angles of the N sensors of each placement [deg].
    min_separation_deg : float
        Smallest allowed circular distance [deg] (sensor size).

    Returns
    -------
    numpy.ndarray of bool, shape (...)
    """
    a = np.asarray(angles_deg, float)
    i, j = np.triu_indices(a.shape[-1], k=1)
    d = circular_distance_deg(a[..., i], a[..., j])
    return np.all(d >= min_separation_deg - 1e-9, axis=-1)


def empirical_gramian(output, x0, epsilon, whitener=None):
    """Empirical observability Gramian of a static output map (eq. 3.2).

    Parameters
    ----------
    output : callable
        Maps states of shape (M, O) to outputs of shape (M, K) (or (M,) for a
        scalar output such as the thesis' ``Dp_sum``).
    x0 : array_like, shape (O,)
        Operating point.
    epsilon : array_like, shape (O,) or float
        Perturbation of each state, positive.
    whitener : numpy.ndarray, shape (R, K), optional
        Applied to output differences (e.g. :meth:`~lateralline.sensors.PressureDifferences.whitener`).

    Returns
    -------
    numpy.ndarray, shape (O, O)
        ``W_ij = <R dy_i, R dy_j> / (4 eps_i eps_j)`` with
        ``dy_i = y(x0 + eps_i e_i) - y(x0 - eps_i e_i)``; ``H^T R^T R H`` for
        ``y = H x``.
    """
    x0 = np.asarray(x0, float)
    eps = np.broadcast_to(np.asarray(epsilon, float), x0.shape)
    if np.any(~(eps > 0)):
        raise ConfigError(f"perturbations must be positive, got {eps.tolist()}")
    step = np.diag(eps)
    dy = np.asarray(output(x0 + step), float) - np.asarray(output(x0 - step), float)
    dy = dy.reshape(x0.size, -1) / (2.0 * eps[:, None])
    if whitener is not None:
        dy = dy @ np.asarray(whitener, float).T
    return dy @ dy.T


@dataclass(frozen=True, eq=False)
class SurfaceSensitivity:
    """Pressures at candidate surface angles, perturbed about operating points.

    Parameters
    ----------
    theta_deg : numpy.ndarray, shape (A,)
        Candidate circle-plane polar angles [deg].
    coefficients : numpy.ndarray, shape (R, O)
        Operating points ``Lambda_0`` (R = 1: the nominal point).
    epsilon : numpy.ndarray, shape (O,)
        Perturbation of each coefficient.
    pressure_plus, pressure_minus : numpy.ndarray, shape (R, A, O)
        Model pressure at each angle for ``Lambda_0 +- eps_i e_i`` [Pa],
        without the free-stream term ``rho Q^2 / 2`` (common to all sensors, it
        cancels in every difference).
    sigma_pa : float
        Noise standard deviation of each sensor [Pa].
    """

    theta_deg: np.ndarray
    coefficients: np.ndarray
    epsilon: np.ndarray
    pressure_plus: np.ndarray
    pressure_minus: np.ndarray
    sigma_pa: float

    @cached_property
    def gradient(self):
        """Central-difference ``dp/dLambda`` per angle, shape (R, A, O) [Pa per unit coefficient]."""
        return (self.pressure_plus - self.pressure_minus) / (2.0 * self.epsilon)

    @cached_property
    def pair_table(self):
        """``mean_r g_r(a) g_r(b)^T / sigma^2`` for every pair of angles, shape (A, A, O, O), computed once."""
        g = self.gradient
        return np.einsum("rai,rbj->abij", g, g, optimize=True) / (g.shape[0] * self.sigma_pa**2)

    def index_of(self, angles_deg):
        """Grid indices of angles on the grid, shape as ``angles_deg``.

        Parameters
        ----------
        angles_deg : array_like
            Polar angles [deg], taken modulo 360; each must be on the grid.
        """
        a = np.mod(np.asarray(angles_deg, float), 360.0)
        grid = np.mod(self.theta_deg, 360.0)
        order = np.argsort(grid)
        pos = np.searchsorted(grid[order], a)
        near = np.stack([order[(pos - 1) % grid.size], order[pos % grid.size]], axis=-1)
        d = circular_distance_deg(a[..., None], grid[near])
        pick = np.argmin(d, axis=-1)[..., None]
        if np.any(np.take_along_axis(d, pick, -1) > 1e-6):
            raise ConfigError("placement angles must lie on the sensitivity's angle grid")
        return np.take_along_axis(near, pick, -1)[..., 0]


def surface_sensitivity(pod, theta_deg, coefficients, epsilon, sigma_pa, density=WATER_DENSITY):
    """Perturbed model pressures at many surface angles at once.

    Parameters
    ----------
    pod : POD
        Fitted model; its modes are evaluated at the angles by
        :meth:`POD.modes_at` (exact at probes, periodic spline between).
    theta_deg : array_like, shape (A,)
        Candidate polar angles [deg].
    coefficients : array_like, shape (R, O) or (O,)
        Operating points; O is the number of modes used.
    epsilon : array_like, shape (O,)
        Perturbation of each coefficient, positive.
    sigma_pa : float
        Sensor noise standard deviation [Pa], positive.
    density : float
        Fluid density [kg/m^3].

    Returns
    -------
    SurfaceSensitivity
    """
    theta_deg = np.atleast_1d(np.asarray(theta_deg, float))
    lam = np.atleast_2d(np.asarray(coefficients, float))
    o = lam.shape[1]
    eps = np.broadcast_to(np.asarray(epsilon, float), (o,)).copy()
    if np.any(~(eps > 0)) or not sigma_pa > 0:
        raise ConfigError(f"perturbations and noise must be positive, got eps={eps.tolist()}, sigma={sigma_pa!r} Pa")
    rows = pod.modes_at(np.radians(theta_deg), o)  # (A, C, 1+O)
    forms = np.einsum("aci,acj->aij", rows, rows)  # |w|^2 = [1, L] S [1, L]^T
    aug = np.concatenate([np.ones((lam.shape[0], 1)), lam], axis=1)  # (R, 1+O)
    step = np.concatenate([np.zeros((o, 1)), np.diag(eps)], axis=1)  # (O, 1+O)

    def pressure(sign):
        pts = aug[:, None, :] + sign * step[None]  # (R, O, 1+O)
        return -0.5 * density * np.einsum("rob,abc,roc->rao", pts, forms, pts, optimize=True)

    return SurfaceSensitivity(theta_deg, lam, eps, pressure(1.0), pressure(-1.0), float(sigma_pa))


def _blocks(n_ops, per_op):
    size = max(1, _CHUNK // max(per_op, 1))
    return [slice(k, min(k + size, n_ops)) for k in range(0, n_ops, size)]


def _thesis_points(sens, idx, blk, rtol):
    """Per-operating-point thesis Gramians of the points in ``blk``, shape (r, P, O, O)."""
    pairs = pair_indices(idx.shape[1])
    sums = []
    for table in (sens.pressure_plus, sens.pressure_minus):
        x = table[blk][:, idx]  # (r, P, N, O)
        sums.append(np.abs(x[:, :, pairs[:, 0]] - x[:, :, pairs[:, 1]]).sum(axis=2))  # (r, P, O)
    dp = sums[0] - sums[1]
    dp[np.abs(dp) <= rtol * (sums[0] + sums[1])] = 0.0
    d = dp / (2.0 * sens.epsilon)
    return d[..., :, None] * d[..., None, :]


def _output_points(sens, idx, blk):
    """Per-operating-point output Gramians of the points in ``blk``, shape (r, P, O, O)."""
    g = sens.gradient[blk][:, idx]  # (r, P, N, O)
    g = g - g.mean(axis=2, keepdims=True)
    return np.matmul(g.swapaxes(-1, -2), g) / sens.sigma_pa**2


def _point_blocks(sens, idx):
    k = idx.shape[1] * (idx.shape[1] + 1)
    return _blocks(sens.coefficients.shape[0], idx.shape[0] * k * sens.coefficients.shape[1] ** 2)


def thesis_gramians(sens: SurfaceSensitivity, placements, rtol=1e-9):
    """The thesis' Gramian (eq. 3.2-3.3) of many placements, averaged over the operating points.

    Parameters
    ----------
    sens : SurfaceSensitivity
    placements : array_like of int, shape (P, N)
        Indices into ``sens.theta_deg``.
    rtol : float
        ``|dp_i|`` below ``rtol * Dp_sum`` is rounding, set to zero.

    Returns
    -------
    numpy.ndarray, shape (P, O, O)
        ``mean_r dp_i dp_j / (4 eps_i eps_j)`` [Pa^2 per unit coefficient^2].
    """
    idx = np.asarray(placements, int)
    o = sens.coefficients.shape[1]
    w = np.zeros((idx.shape[0], o, o))
    for blk in _point_blocks(sens, idx):
        w += _thesis_points(sens, idx, blk, rtol).sum(axis=0)
    return w / sens.coefficients.shape[0]


def output_gramians(sens: SurfaceSensitivity, placements):
    """Gramian of the whole whitened difference vector, averaged over the operating points.

    Parameters
    ----------
    sens : SurfaceSensitivity
    placements : array_like of int, shape (P, N)
        Indices into ``sens.theta_deg``.

    Returns
    -------
    numpy.ndarray, shape (P, O, O)
        ``mean_r G^T (I - 11^T/N) G / sigma^2``, equal to the empirical
        Gramian of the differences whitened by their exact covariance
        (:meth:`~lateralline.sensors.PressureDifferences.whitener`) [per unit coefficient^2].
    """
    idx = np.asarray(placements, int)
    o = sens.coefficients.shape[1]
    n = idx.shape[1]
    if (sens.theta_deg.size * o) ** 2 <= PAIR_TABLE_LIMIT:
        # W = sum_s C[s, s] - sum_{s,t} C[s, t] / N with C the pair table: independent of the number of operating points
        w = np.empty((idx.shape[0], o, o))
        for blk in _blocks(idx.shape[0], n * n * o * o):
            part = idx[blk]
            c = sens.pair_table[part[:, :, None], part[:, None, :]]  # (p, N, N, O, O)
            w[blk] = np.einsum("pssij->pij", c) - c.sum(axis=(1, 2)) / n
        return w
    w = np.zeros((idx.shape[0], o, o))
    for blk in _point_blocks(sens, idx):
        w += _output_points(sens, idx, blk).sum(axis=0)
    return w / sens.coefficients.shape[0]


def placement_costs(sens: SurfaceSensitivity, placements, weights=(1.0, 1.0, 1.0), average="gramian", thesis=True):
    """Every cost (thesis indices and output-Gramian measures) of many placements.

    Parameters
    ----------
    sens : SurfaceSensitivity
    placements : array_like of int, shape (P, N)
        Indices into ``sens.theta_deg``.
    weights : sequence of 3 float
        ``l_1, l_2, l_3`` of ``I_c``.
    average : {"gramian", "cost"}
        With several operating points: the cost of the Gramians averaged
        over them (``"gramian"``, information summed, dominated by the most
        informative conditions), or the cost averaged over them
        (``"cost"``, a placement blind at some condition pays for it there;
        infinite if it is blind, e.g. ``I_2`` at ``alpha = 0``).
    thesis : bool
        Also compute the thesis' indices (False: only the output-Gramian costs).

    Returns
    -------
    dict of str to numpy.ndarray, shape (P,)
        ``"I1", "I2", "I3", "Ic", "neg_log_min_eig", "log_cond", "log_trace_inv"``; lower is better.
    """
    if average not in ("gramian", "cost"):
        raise ConfigError(f"average must be 'gramian' or 'cost', got {average!r}")
    idx = np.asarray(placements, int)
    if average == "gramian" or sens.coefficients.shape[0] == 1:
        out = measure_costs(output_gramians(sens, idx))
        return {**thesis_indices(thesis_gramians(sens, idx), weights), **out} if thesis else out
    total = None
    for blk in _point_blocks(sens, idx):
        costs = measure_costs(_output_points(sens, idx, blk))
        if thesis:
            costs = {**thesis_indices(_thesis_points(sens, idx, blk, 1e-9), weights), **costs}
        part = {k: v.sum(axis=0) for k, v in costs.items()}
        total = part if total is None else {k: total[k] + part[k] for k in total}
    return {k: v / sens.coefficients.shape[0] for k, v in total.items()}


def _neg_log(x):
    with np.errstate(divide="ignore"):
        return -np.log(np.where(x > 0, x, 0.0))


def thesis_indices(gramians, weights=(1.0, 1.0, 1.0)):
    """Indices ``I_1, I_2, I_3`` and ``I_c`` (eq. 3.4-3.7) of thesis Gramians.

    Parameters
    ----------
    gramians : numpy.ndarray, shape (..., O, O)
        From :func:`thesis_gramians`; only the first two coefficients are used.
    weights : sequence of 3 float
        ``l_1, l_2, l_3`` of ``I_c``; a zero weight drops its index (so an
        infinite index with weight 0 does not make ``I_c`` undefined).

    Returns
    -------
    dict of str to numpy.ndarray, shape (...)
        ``"I1"``, ``"I2"``, ``"I3"``, ``"Ic"``; ``+inf`` where the entry is 0.
    """
    w = np.asarray(gramians, float)
    w11 = w[..., 0, 0]
    w22 = w[..., 1, 1] if w.shape[-1] > 1 else np.zeros_like(w11)
    out = {"I1": _neg_log(w11), "I2": _neg_log(w22), "I3": _neg_log(w11 + w22)}
    if len(weights) != 3:
        raise ConfigError(f"I_c needs three weights l1, l2, l3, got {list(weights)!r}")
    out["Ic"] = sum(float(lam) * out[k] for lam, k in zip(weights, ("I1", "I2", "I3")) if lam != 0)
    out["Ic"] = np.broadcast_to(out["Ic"], w11.shape).astype(float)
    return out


def _eigvalsh(w):
    """Ascending eigenvalues of symmetric matrices; closed form for 2 x 2 (the default, and fast)."""
    if w.shape[-1] != 2:
        return np.linalg.eigvalsh(w)
    mid = 0.5 * (w[..., 0, 0] + w[..., 1, 1])
    rad = np.hypot(0.5 * (w[..., 0, 0] - w[..., 1, 1]), 0.5 * (w[..., 0, 1] + w[..., 1, 0]))
    return np.stack([mid - rad, mid + rad], axis=-1)


def gramian_measures(gramians):
    """Smallest eigenvalue, condition number and trace of the inverse.

    Parameters
    ----------
    gramians : numpy.ndarray, shape (..., O, O)
        Symmetric positive semi-definite.

    Returns
    -------
    dict of str to numpy.ndarray, shape (...)
        ``"min_eig"`` (larger is better; 0 for a singular Gramian),
        ``"cond"`` and ``"trace_inv"`` (smaller is better; ``inf`` for a
        singular Gramian, i.e. smallest eigenvalue below 1e-12 of the largest).
    """
    lam = _eigvalsh(np.asarray(gramians, float))
    lo, hi = lam[..., 0], lam[..., -1]
    singular = ~(lo > 1e-12 * np.maximum(hi, 1e-300))
    with np.errstate(divide="ignore", invalid="ignore"):
        cond = np.where(singular, np.inf, hi / lo)
        tr = np.where(singular, np.inf, np.sum(1.0 / np.where(singular[..., None], 1.0, lam), axis=-1))
    return {"min_eig": np.where(singular, 0.0, lo), "cond": cond, "trace_inv": tr}


def measure_costs(gramians):
    """The measures of :func:`gramian_measures` as costs, lower is better.

    Parameters
    ----------
    gramians : numpy.ndarray, shape (..., O, O)

    Returns
    -------
    dict of str to numpy.ndarray, shape (...)
        ``"neg_log_min_eig"``, ``"log_cond"``, ``"log_trace_inv"``.
    """
    m = gramian_measures(gramians)
    with np.errstate(divide="ignore"):
        return {
            "neg_log_min_eig": _neg_log(m["min_eig"]),
            "log_cond": np.log(m["cond"]),
            "log_trace_inv": np.log(m["trace_inv"]),
        }
