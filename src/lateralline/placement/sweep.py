"""Sweeps of symmetric four-sensor placements (sensors at gamma_1, gamma_2 and their mirror images), as in Fig. 3.4."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .gramian import SurfaceSensitivity, placement_costs, separation_ok

__all__ = ["symmetric_placements", "PlacementSweep", "sweep_symmetric"]


def symmetric_placements(gamma_deg, min_separation_deg):
    """Four sensors at ``gamma_1, gamma_2`` and their mirrors ``360 - gamma`` for a grid of angle pairs.

    Parameters
    ----------
    gamma_deg : array_like, shape (G,)
        Angles of the sensors on one side [deg].
    min_separation_deg : float
        Smallest circular distance between any two of the four [deg].

    Returns
    -------
    angles : numpy.ndarray, shape (G, G, 4)
        ``[gamma_1, gamma_2, 360 - gamma_2, 360 - gamma_1]`` (modulo 360) [deg]
        with ``gamma_1`` along the first axis.
    feasible : numpy.ndarray of bool, shape (G, G)
        Placements honouring the separation (never the diagonal, never a
        sensor within ``min_separation_deg / 2`` of its own mirror).
    """
    g = np.asarray(gamma_deg, float)
    g1, g2 = np.meshgrid(g, g, indexing="ij")
    angles = np.mod(np.stack([g1, g2, 360.0 - g2, 360.0 - g1], axis=-1), 360.0)
    feasible = separation_ok(angles, max(min_separation_deg, 1e-6))
    return angles, feasible


@dataclass(frozen=True, eq=False)
class PlacementSweep:
    """Index maps over the symmetric four-sensor placements (Fig. 3.4).

    Parameters
    ----------
    gamma_deg : numpy.ndarray, shape (G,)
        Sensor angles on one side [deg]; the maps are indexed ``[gamma_1, gamma_2]``.
    maps : dict of str to numpy.ndarray, shape (G, G)
        Costs (lower is better): the thesis' ``I1, I2, I3, Ic`` and the output
        Gramian's ``neg_log_min_eig, log_cond, log_trace_inv``; NaN where the
        separation is violated, ``+inf`` where the Gramian is singular.
    feasible : numpy.ndarray of bool, shape (G, G)
    best, worst : dict of str to tuple or None
        ``(gamma_1, gamma_2, value)`` with ``gamma_1 > gamma_2`` [deg]; None
        if the index is infinite (or NaN) everywhere.
    seconds : float
        Wall time of the sweep [s].
    """

    gamma_deg: np.ndarray
    maps: dict
    feasible: np.ndarray
    best: dict
    worst: dict
    seconds: float


def _extreme(values, feasible, gamma, worst):
    ok = feasible & np.isfinite(values)
    if not ok.any():
        return None
    v = np.where(ok, values, np.inf if not worst else -np.inf)
    k = int(np.argmax(v) if worst else np.argmin(v))
    i, j = np.unravel_index(k, values.shape)
    a, b = sorted((float(gamma[i]), float(gamma[j])), reverse=True)
    return a, b, float(values[i, j])


def sweep_symmetric(sens: SurfaceSensitivity, gamma_deg, min_separation_deg, weights=(1.0, 1.0, 1.0), average="gramian"):
    """Every index for every symmetric placement on a grid of ``(gamma_1, gamma_2)``.

    Parameters
    ----------
    sens : SurfaceSensitivity
        Must hold every ``gamma`` and ``360 - gamma`` on its angle grid.
    gamma_deg : array_like, shape (G,)
        Angles of the sensors on one side [deg].
    min_separation_deg : float
        Sensor size: smallest circular distance between sensors [deg].
    weights : sequence of 3 float
        ``l_1, l_2, l_3`` of ``I_c``.
    average : {"gramian", "cost"}
        How several operating points are combined (:func:`placement_costs`).

    Returns
    -------
    PlacementSweep
    """
    tic = time.perf_counter()
    gamma = np.asarray(gamma_deg, float)
    angles, feasible = symmetric_placements(gamma, min_separation_deg)
    idx = sens.index_of(angles.reshape(-1, 4))
    maps = placement_costs(sens, idx, weights, average)
    maps = {k: np.where(feasible, v.reshape(feasible.shape), np.nan) for k, v in maps.items()}
    best = {k: _extreme(v, feasible, gamma, False) for k, v in maps.items()}
    worst = {k: _extreme(v, feasible, gamma, True) for k, v in maps.items()}
    return PlacementSweep(gamma, maps, feasible, best, worst, time.perf_counter() - tic)
