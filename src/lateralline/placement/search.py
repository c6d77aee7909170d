"""Placing N sensors on the body under a minimum separation: exhaustive or greedy with exchange.

The optimiser is independent of what is optimised: it takes a *vectorised*
cost ``cost(placements) -> values`` over integer placements of shape (P, N)
into a list of candidate polar angles (lower is better), e.g.
``lambda idx: measure_costs(output_gramians(sens, idx))["log_trace_inv"]``.
The separation is measured along the circle (across the 0/360 wrap) and is
strictly enforced by every method.
"""

from __future__ import annotations

from dataclasses import dataclass
from math import comb

import numpy as np

from ..errors import ConfigError
from .gramian import circular_distance_deg

__all__ = ["PlacementOptimum", "feasible_combinations", "optimise_placement"]

#: Largest move of each sensor in a two-sensor exchange, in candidate spacings.
PAIR_WINDOW = 8


@dataclass(frozen=True, eq=False)
class PlacementOptimum:
    """The best placement found.

    Parameters
    ----------
    angles_deg : numpy.ndarray, shape (N,)
        Sensor polar angles, ascending [deg].
    indices : numpy.ndarray of int, shape (N,)
        Their indices into the candidate angles.
    cost : float
        Cost of the placement (lower is better).
    method : str
        ``"exhaustive"`` or ``"greedy+exchange"``.
    evaluations : int
        Number of placements whose cost was computed.
    """

    angles_deg: np.ndarray
    indices: np.ndarray
    cost: float
    method: str
    evaluations: int


def _conflict(angles_deg, min_separation_deg):
    """(A, A) True where two candidates are closer than the separation (or the same)."""
    d = circular_distance_deg(angles_deg[:, None], angles_deg[None, :])
    return d < min_separation_deg - 1e-9 if min_separation_deg > 0 else np.eye(angles_deg.size, dtype=bool) | (d < 1e-9)


def feasible_combinations(angles_deg, n_sensors, min_separation_deg, max_count=1_000_000):
    """All sets of ``n_sensors`` candidates that honour the separation.

    Parameters
    ----------
    angles_deg : array_like, shape (A,)
        Candidate polar angles [deg].
    n_sensors : int
        Sensors per placement.
    min_separation_deg : float
        Smallest circular distance between two sensors [deg].
    max_count : int
        Give up (return None) when more sets than this would be built.

    Returns
    -------
    numpy.ndarray of int, shape (P, n_sensors), or None
        Ascending candidate indices per set.
    """
    a = np.asarray(angles_deg, float)
    clash = _conflict(a, min_separation_deg)
    combos = np.arange(a.size)[:, None]
    block = max(1, 4_000_000 // (a.size * n_sensors))
    for _ in range(n_sensors - 1):
        grown, count = [], 0
        for k in range(0, len(combos), block):  # in blocks, giving up as soon as there are too many
            part = combos[k:k + block]
            ok = (np.arange(a.size)[None, :] > part[:, -1:]) & ~clash[part].any(axis=1)
            rows, cols = np.nonzero(ok)
            count += rows.size
            if count > max_count:
                return None
            grown.append(np.concatenate([part[rows], cols[:, None]], axis=1))
        combos = np.concatenate(grown) if grown else np.zeros((0, combos.shape[1] + 1), int)
    return combos


def _evaluate(cost, placements, chunk):
    return np.concatenate([np.asarray(cost(placements[k:k + chunk]), float) for k in range(0, len(placements), chunk)])


def optimise_placement(cost, angles_deg, n_sensors, min_separation_deg, method="auto", max_combinations=1_000_000, chunk=200_000,
                       starts=8, rng=None, random_starts=8):
    """Place ``n_sensors`` sensors among candidate angles to minimise a cost.

    Parameters
    ----------
    cost : callable
        Vectorised cost: integer array (P, n) of candidate indices -> (P,)
        values, lower is better; non-finite values count as infeasible.
    angles_deg : array_like, shape (A,)
        Candidate polar angles [deg].
    n_sensors : int
        Number of sensors, at least 2.
    min_separation_deg : float
        Smallest circular distance between two sensors [deg], non-negative.
    method : {"auto", "exhaustive", "greedy"}
        ``"auto"``: exhaustive when at most ``max_combinations`` feasible sets
        exist (always the case for N <= 2 on ordinary grids), else greedy:
        from a starting set, add the sensor that lowers the cost most, one at
        a time, then run exchange passes (move one sensor to any feasible
        candidate) until no move improves the cost; the best result over
        several starting sets is kept and polished by moves of two sensors
        at once, each by up to :data:`PAIR_WINDOW` candidate spacings (a
        local search of single moves stalls where only moving several
        sensors together helps).
    max_combinations : int
        Largest number of sets enumerated by the exhaustive search.
    chunk : int
        Placements per call of ``cost``.
    starts : int
        Greedy: start from each of the ``starts`` best feasible pairs.
    rng : numpy.random.Generator, optional
        Greedy: source of ``random_starts`` further random feasible starting
        placements (none without it).
    random_starts : int
        Number of random starting placements.

    Returns
    -------
    PlacementOptimum

    Raises
    ------
    ConfigError
        If the sensors cannot be placed with that separation, the method is
        unknown or no placement has a finite cost.
    """
    a = np.asarray(angles_deg, float)
    if n_sensors < 2:
        raise ConfigError(f"at least two sensors are needed, got {n_sensors}")
    if method not in ("auto", "exhaustive", "greedy"):
        raise ConfigError(f"unknown placement method {method!r}; use 'auto', 'exhaustive' or 'greedy'")
    if not min_separation_deg >= 0:
        raise ConfigError(f"minimum separation must be non-negative, got {min_separation_deg!r} deg")
    if method != "greedy":
        limit = max_combinations if method == "auto" else max(max_combinations, comb(a.size, n_sensors))
        combos = feasible_combinations(a, n_sensors, min_separation_deg, limit)
        if combos is not None:
            if not len(combos):
                raise ConfigError(f"{n_sensors} sensors {min_separation_deg:g} deg apart do not fit on the candidate angles")
            values = _evaluate(cost, combos, chunk)
            return _result(a, combos, values, "exhaustive", len(combos))
        if method == "exhaustive":
            raise ConfigError(f"more than {max_combinations} feasible placements: use the greedy method")
    return _greedy(cost, a, n_sensors, min_separation_deg, chunk, starts, rng, random_starts)


def _result(a, combos, values, method, evaluations):
    values = np.where(np.isfinite(values), values, np.inf)
    k = int(np.argmin(values))
    if not np.isfinite(values[k]):
        raise ConfigError("no placement has a finite cost (every Gramian is singular)")
    idx = combos[k][np.argsort(a[combos[k]])]
    return PlacementOptimum(a[idx], idx, float(values[k]), method, int(evaluations))


def _random_placement(clash, n_sensors, rng):
    members = []
    for j in rng.permutation(clash.shape[0]):
        if not members or not clash[members, j].any():
            members.append(int(j))
            if len(members) == n_sensors:
                return members
    return None


def _greedy(cost, a, n_sensors, min_sep, chunk, starts, rng, random_starts):
    clash = _conflict(a, min_sep)
    pairs = feasible_combinations(a, 2, min_sep, max_count=np.iinfo(np.int64).max)
    if not len(pairs):
        raise ConfigError(f"two sensors {min_sep:g} deg apart do not fit on the candidate angles")
    values = _evaluate(cost, pairs, chunk)
    order = np.argsort(np.where(np.isfinite(values), values, np.inf), kind="stable")
    inits = [list(pairs[k]) for k in order[:starts]]
    if rng is not None:
        inits += [m for m in (_random_placement(clash, n_sensors, rng) for _ in range(random_starts)) if m is not None]
    count, best, best_value = len(pairs), None, np.inf
    for init in inits:
        members, value, n = _local_search(cost, clash, init, n_sensors, chunk)
        count += n
        if members is not None and value < best_value:
            best, best_value = members, value
    if best is None or not np.isfinite(best_value):
        raise ConfigError(f"{n_sensors} sensors {min_sep:g} deg apart do not fit on the candidate angles, "
                          "or no placement has a finite cost")
    while True:  # polish the best: move two sensors at once, then single sensors again, until nothing helps
        moved, value, n = _pair_exchange(cost, clash, best, best_value, chunk, min_sep, a)
        count += n
        if moved is None:
            break
        best, best_value, n = _local_search(cost, clash, moved, n_sensors, chunk)
        count += n
    return _result(a, np.array(best)[None, :], np.array([best_value]), "greedy+exchange", count)


def _pair_exchange(cost, clash, current, value, chunk, min_sep, a, window=PAIR_WINDOW):
    """The best move of two sensors, each by at most ``window`` candidate spacings, if it lowers the cost."""
    best, best_value, count = None, value, 0
    n = len(current)
    step = np.median(np.diff(np.sort(a))) if a.size > 1 else 1.0
    for s in range(n):
        for t in range(s + 1, n):
            others = [m for k, m in enumerate(current) if k not in (s, t)]
            free = np.flatnonzero(~clash[others].any(axis=0)) if others else np.arange(a.size)
            near = [free[circular_distance_deg(a[free], a[current[k]]) <= window * step + 1e-9] for k in (s, t)]
            duo = np.stack(np.meshgrid(near[0], near[1], indexing="ij"), axis=-1).reshape(-1, 2)
            duo = duo[~clash[duo[:, 0], duo[:, 1]]]
            if not len(duo):
                continue
            trial = np.concatenate([np.repeat([others], len(duo), axis=0).reshape(len(duo), n - 2), duo], axis=1)
            v = _evaluate(cost, trial, chunk)
            count += len(duo)
            v = np.where(np.isfinite(v), v, np.inf)
            k = int(np.argmin(v))
            if v[k] < best_value - 1e-12 * max(1.0, abs(best_value)):
                best, best_value = [int(x) for x in trial[k]], float(v[k])
    return best, best_value, count


def _local_search(cost, clash, start, n_sensors, chunk):
    """Add the best sensor until there are ``n_sensors``, then exchange single sensors until no move helps."""
    count = 0

    def best_addition(members):
        nonlocal count
        free = np.flatnonzero(~clash[members].any(axis=0))
        if not free.size:
            return None, np.inf
        trial = np.concatenate([np.repeat([members], free.size, axis=0), free[:, None]], axis=1)
        v = _evaluate(cost, trial, chunk)
        count += free.size
        v = np.where(np.isfinite(v), v, np.inf)
        k = int(np.argmin(v))
        return int(free[k]), float(v[k])

    current = list(start)
    best = float(np.where(np.isfinite(v := _evaluate(cost, np.array([current]), chunk)), v, np.inf)[0])
    while len(current) < n_sensors:
        j, best = best_addition(current)
        if j is None:
            return None, np.inf, count
        current.append(j)
    for _ in range(100):  # exchange passes; each accepted move strictly lowers the cost
        improved = False
        for s in range(n_sensors):
            others = current[:s] + current[s + 1:]
            j, value = best_addition(others)
            if j is not None and value < best - 1e-12 * max(1.0, abs(best)):
                current = others[:s] + [j] + others[s:]
                best, improved = value, True
        if not improved:
            break
    return current, best, count
