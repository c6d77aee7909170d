"""Values at points between scattered data points: local thin-plate-spline interpolation with a stated error.

CFD cell centres, spectral-element nodes and PIV vectors are scattered, so a
value at a sensor that is not a data point is interpolated from the data
points around it: a thin-plate-spline radial basis function with a linear
polynomial (:class:`scipy.interpolate.RBFInterpolator`) through the
``neighbours`` nearest points, which reproduces linear fields exactly and is
second-order accurate on smooth ones.  Its error is estimated where it is
used: each of the few data points nearest the target is interpolated from
its own neighbours without itself (leave one out), and the root mean square
of those misfits is the stated error.
"""

from __future__ import annotations

import numpy as np

from ..errors import GeometryError

__all__ = ["interpolate_scattered", "unique_points"]


def unique_points(points, tolerance=1e-9):
    """Indices of the first of each group of coincident points (spectral elements repeat shared nodes).

    Parameters
    ----------
    points : numpy.ndarray of complex, shape (P,)
        Positions [m].
    tolerance : float
        Points closer than ``tolerance`` times the extent of the cloud are one point.

    Returns
    -------
    numpy.ndarray of int, shape (U,)
        Sorted indices of the distinct points.
    """
    z = np.asarray(points, dtype=complex).ravel()
    span = max(np.ptp(z.real), np.ptp(z.imag), 1e-300)
    key = np.round(np.column_stack([z.real, z.imag]) / (tolerance * span)).astype(np.int64)
    _, first = np.unique(key, axis=0, return_index=True)
    return np.sort(first)


def _local_fit(coords, values, at):
    from scipy.interpolate import RBFInterpolator

    centre = coords.mean(axis=0)
    scale = np.max(np.abs(coords - centre)) or 1.0
    rbf = RBFInterpolator((coords - centre) / scale, values, kernel="thin_plate_spline", degree=1)
    return rbf((np.atleast_2d(at) - centre) / scale)


def interpolate_scattered(points, values, targets, neighbours=24, checks=4):
    """Values of scattered data at target points, with an error estimate.

    Parameters
    ----------
    points : numpy.ndarray of complex, shape (P,)
        Data points ``x + iy`` [m] (coincident repeats allowed: the first is used).
    values : numpy.ndarray, shape (P, K)
        K values per data point (any units).
    targets : array_like of complex, shape (N,)
        Where the values are wanted [m].
    neighbours : int
        Data points in each local interpolation (at least 6).
    checks : int
        Nearest data points interpolated without themselves for the error estimate.

    Returns
    -------
    values : numpy.ndarray, shape (N, K)
        Interpolated values; exact at a target within 1e-9 of the cloud's
        extent of a data point.
    error : numpy.ndarray, shape (N, K)
        Leave-one-out RMS misfit at the ``checks`` data points nearest each
        target (0 where the target is a data point): the interpolation error
        to expect there, in the units of ``values``.

    Raises
    ------
    GeometryError
        If there are fewer data points than ``neighbours`` or a target lies
        outside the bounding box of its neighbours (extrapolation).
    """
    from scipy.spatial import cKDTree

    z = np.asarray(points, dtype=complex).ravel()
    vals = np.asarray(values, dtype=float).reshape(z.size, -1)
    keep = unique_points(z)
    z, vals = z[keep], vals[keep]
    if z.size < max(neighbours, 6):
        raise GeometryError(f"{z.size} distinct data points cannot feed a {neighbours}-point interpolation")
    coords = np.column_stack([z.real, z.imag])
    tree = cKDTree(coords)
    tz = np.atleast_1d(np.asarray(targets, dtype=complex)).ravel()
    out = np.empty((tz.size, vals.shape[1]))
    err = np.zeros_like(out)
    span = max(np.ptp(z.real), np.ptp(z.imag))
    for i, t in enumerate(tz):
        at = np.array([t.real, t.imag])
        dist, idx = tree.query(at, k=neighbours)
        if dist[0] <= 1e-9 * span:
            out[i] = vals[idx[0]]
            continue
        lo, hi = coords[idx].min(axis=0), coords[idx].max(axis=0)
        if np.any(at < lo) or np.any(at > hi):
            raise GeometryError(f"point ({t.real:g}, {t.imag:g}) m is outside the data (nearest data point {dist[0]:.3g} m away)")
        out[i] = _local_fit(coords[idx], vals[idx], at)[0]
        misfit = []
        for j in idx[:checks]:
            _, nb = tree.query(coords[j], k=neighbours + 1)
            nb = nb[nb != j][:neighbours]
            misfit.append(_local_fit(coords[nb], vals[nb], coords[j])[0] - vals[j])
        err[i] = np.sqrt(np.mean(np.square(misfit), axis=0))
    return out, err
