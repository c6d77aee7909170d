"""The decompositions behind the POD: a snapshot matrix in, orthonormal modes, singular values and right vectors out.

The algorithms know nothing of flows, formulations or storage: they take a
``D x M`` matrix with the snapshots as columns (a numpy array, or for the
streamed and distributed methods anything that slices like one: a dask,
zarr or h5py array, a memory map).

``"svd"``
    LAPACK's thin SVD (``numpy.linalg.svd``): exact, every mode; cost
    ``O(D M min(D, M))``.
``"snapshots"``
    Sirovich's method of snapshots: eigendecomposition of the ``M x M`` Gram
    matrix ``X^T X`` (``O(D M^2)``, a third of the SVD's work for tall data),
    resolving singular values only down to ~3e-7 of the largest.
``"randomized"``
    Halko, Martinsson and Tropp's (2011) randomized range finder with power
    iterations (:func:`randomized_svd`): the ``rank`` leading modes in
    ``2 + 2 q`` passes over the data, ``O(D M (rank + oversample))`` each.
``"incremental"``
    Brand's (2002) incremental SVD over chunks of snapshots
    (:mod:`~lateralline.pod.incremental`): one pass, memory ``O(D rank)``
    beside one chunk, for snapshot sets that do not fit in memory.
``"dask"``
    The same on a dask array chunked along space, on a ``dask.distributed``
    cluster (:mod:`~lateralline.pod.cluster`): exact (TSQR) or randomized
    (``svd_compressed``) when ``rank`` asks for a few modes.
``"auto"``
    :func:`choose_method`: ``"svd"`` up to :data:`EXACT_LIMIT` matrix entries
    (every built-in scenario), a dask array to ``"dask"``, otherwise
    ``"randomized"`` when few modes are asked for, ``"snapshots"`` for tall or
    wide data, ``"svd"`` else.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..scenario import CHOICES
from .base import Decomposition, orthonormal_rows, resolved, squared_norm

__all__ = ["METHODS", "EXACT_LIMIT", "Decomposition", "choose_method", "decompose", "randomized_svd", "thin_pod"]

#: Decomposition methods by name (``pod.method`` of a scenario).
METHODS = CHOICES[("pod", "method")]
#: Largest matrix (entries ``D * M``) that ``"auto"`` decomposes by the exact thin SVD: 2**24, 128 MiB of float64.
EXACT_LIMIT = 2**24
def choose_method(shape, rank=None, lazy=False):
    """The decomposition ``"auto"`` uses for a matrix.

    Parameters
    ----------
    shape : tuple of int
        ``(D, M)``.
    rank : int, optional
        Leading modes wanted (None: all).
    lazy : bool
        The matrix is a dask array (not in memory).

    Returns
    -------
    str
        ``"dask"`` for a dask array; ``"svd"`` up to :data:`EXACT_LIMIT`
        entries; else ``"randomized"`` if ``rank + 10`` is at most half of
        ``min(D, M)``, ``"snapshots"`` if one side is at least 8 times the
        other, ``"svd"`` otherwise.
    """
    d, m = (int(n) for n in shape)
    if lazy:
        return "dask"
    if d * m <= EXACT_LIMIT:
        return "svd"
    small = min(d, m)
    if rank is not None and rank + 10 <= small // 2:
        return "randomized"
    return "snapshots" if max(d, m) >= 8 * small else "svd"


def _is_dask(matrix):
    return type(matrix).__module__.startswith("dask.")


def decompose(matrix, method="auto", *, rank=None, seed=0, oversample=10, power_iterations=1, chunk=None, scheduler=None):
    """Thin SVD of a snapshot matrix by the chosen method.

    Parameters
    ----------
    matrix : array_like, shape (D, M)
        Snapshots as columns: a numpy array, or (``"incremental"``,
        ``"dask"``) a dask, zarr or h5py array.
    method : str
        One of :data:`METHODS` (see the module docstring).
    rank : int, optional
        Leading modes wanted.  The truncated methods (``"randomized"``,
        ``"incremental"``, ``"dask"``, which forms only these modes) compute
        this many (required by ``"randomized"``); the exact ones return every
        resolved mode.
    seed : int
        Seed of the random test matrices (randomized methods).
    oversample : int
        Extra sketch columns of the randomized methods.
    power_iterations : int
        Power iterations of the randomized methods (each is two passes).
    chunk : int, optional
        Snapshots per chunk of ``"incremental"`` (default: 64), field points
        per chunk of ``"dask"`` for an in-memory matrix (default: about
        2**22 entries).
    scheduler : str or distributed.Client, optional
        ``"dask"`` only: the address of a ``dask.distributed`` scheduler, or a
        client; default a local cluster started for the call.

    Returns
    -------
    Decomposition
        Modes whose singular value is resolved (above 1e-10 of the largest
        for the SVD-based methods, above ~3e-7 for ``"snapshots"``), at most
        ``rank`` for a truncated method.

    Raises
    ------
    ConfigError
        For an unknown method, or ``"randomized"`` without a valid rank.
    """
    if method not in METHODS:
        raise ConfigError(f"unknown POD method {method!r}; use one of {', '.join(repr(m) for m in METHODS)}")
    if rank is not None and (isinstance(rank, bool) or not isinstance(rank, (int, np.integer)) or rank < 1):
        raise ConfigError(f"POD rank must be a positive integer, got {rank!r}")
    lazy = _is_dask(matrix)
    if method == "auto":
        method = choose_method(matrix.shape, rank, lazy)
    if method == "dask":
        from .cluster import dask_svd

        return dask_svd(matrix, rank=rank, seed=seed, power_iterations=power_iterations, chunk=chunk, scheduler=scheduler)
    if method == "incremental":
        from .incremental import incremental_svd

        return incremental_svd(matrix, rank=rank, chunk=chunk or 64)
    matrix = np.asarray(matrix, dtype=float)
    if method == "randomized":
        if rank is None:
            raise ConfigError("the randomized POD needs the number of modes (rank)")
        return randomized_svd(matrix, rank, oversample=oversample, power_iterations=power_iterations, rng=np.random.default_rng(seed))
    modes, s, right = _exact(matrix, method)
    # the exact methods' energy is that of the resolved modes (the rest is rounding noise), as it always was
    return Decomposition(modes, s, right, float(np.sum(s**2)), method)


def _exact(matrix, method):
    if method == "svd":
        modes, s, vt = np.linalg.svd(matrix, full_matrices=False)
        keep = resolved(s)
        return modes[:, keep], s[keep], vt[keep].T
    gram = matrix.T @ matrix
    lam, vec = np.linalg.eigh(gram)
    order = np.argsort(lam)[::-1]
    lam, vec = lam[order], vec[:, order]
    # eigh of X^T X resolves s only down to ~sqrt(eps) s_1: keep what is above that floor
    keep = lam > lam[0] * 1e-13 if lam[0] > 0 else np.zeros_like(lam, dtype=bool)
    s = np.sqrt(lam[keep])
    return matrix @ vec[:, keep] / s, s, vec[:, keep]


def thin_pod(matrix, method="svd"):
    """POD basis of an in-memory snapshot matrix without forming ``X X^T`` (exact methods).

    Parameters
    ----------
    matrix : numpy.ndarray, shape (D, M)
        Snapshots as columns.
    method : {"svd", "snapshots"}
        Thin SVD, or Sirovich's method of snapshots (eigendecomposition of
        ``X^T X``; faster for D >> M, less accurate for tiny singular values).

    Returns
    -------
    modes : numpy.ndarray, shape (D, r)
        Orthonormal modes whose singular value is resolved (above 1e-10 of the
        largest for ``"svd"``, above ~3e-7 for ``"snapshots"``, whose Gram
        matrix squares the condition number), r <= min(D, M); directions
        without resolved energy are dropped, since their modes (and their
        extension to probes) would be rounding noise.
    singular_values : numpy.ndarray, shape (r,)
        Descending.
    right : numpy.ndarray, shape (M, r)
        Right singular vectors.

    Raises
    ------
    ConfigError
        For a method other than ``"svd"`` and ``"snapshots"``.
    """
    if method not in ("svd", "snapshots"):
        raise ConfigError(f"unknown exact POD method {method!r}; use 'svd' or 'snapshots' (or decompose() for the others)")
    return _exact(np.asarray(matrix, dtype=float), method)


def randomized_svd(matrix, rank, *, oversample=10, power_iterations=1, rng):
    """Leading singular triplets by a randomized range finder (Halko, Martinsson & Tropp 2011, algs. 4.4 and 5.1).

    For a tall matrix: ``Y = X Omega`` with a Gaussian ``M x l`` test matrix
    (``l = rank + oversample``), ``q`` power iterations ``Y <- X (X^T Y)``
    re-orthonormalised between the products, ``Q = orth(Y)``, then the small
    SVD of ``Q^T X``.  The data is read ``2 + 2 q`` times, each a matrix
    product with ``l`` columns, plus once for ``||X||_F``; no ``D x D`` or
    ``D x M`` temporary is made.  Everything is computed on the transposes
    (``Y^T = Omega^T X^T``, ...) so that the long axis stays contiguous for
    the snapshots-as-rows layout of a :class:`~lateralline.flow.SnapshotSet`.
    A wide matrix is treated through its transpose.

    If the data's rank is below ``l`` the sketch holds its whole range: the
    result is exact to rounding, the power iterations are skipped, and
    ``Q^T X`` is solved from about ``8 l`` rows of X instead of a second
    pass (accepted if the energy ``||Q^T X||_F^2`` equals ``||X||_F^2`` to 1e-10,
    else the second pass is made): one product pass and one read in all.  A
    potential-flow speed library has rank <= its number of distinct angles
    of attack, since the speed scales with Q: 21 for the thesis' library.

    Parameters
    ----------
    matrix : numpy.ndarray, shape (D, M)
    rank : int
        Modes returned (at most ``min(D, M)``).
    oversample : int
        Extra sketch columns (accuracy of the trailing returned modes).
    power_iterations : int
        Each sharpens the spectrum by a power of ``(s_k / s_1)^2``.
    rng : numpy.random.Generator
        Draws the test matrix.

    Returns
    -------
    Decomposition
        ``rank`` modes (fewer if the matrix has fewer resolved directions).
    """
    x = matrix if matrix.shape[0] >= matrix.shape[1] else matrix.T  # tall, D x M
    m = x.shape[1]
    width = min(rank + max(int(oversample), 0), m)
    qt = orthonormal_rows(rng.standard_normal((width, m)) @ x.T)  # (l, D): orth(X Omega)^T
    energy = squared_norm(matrix)
    # a rank-deficient sketch (fewer than l directions above 1e-7 of the largest) already spans the data's
    # whole range (X has rank < l): no power iteration can improve it, and Q^T X follows from a few rows of X
    b = _from_rows(x, qt, energy, rng) if qt.shape[0] < width else None
    if b is None:
        for _ in range(max(int(power_iterations), 0)):
            z, _ = np.linalg.qr((qt @ x).T)  # (M, l): orth(X^T Q)
            qt = orthonormal_rows(z.T @ x.T)
        b = qt @ x  # Q^T X, (l, M): the second pass
    ub, s, vt = np.linalg.svd(b, full_matrices=False)  # Q^T X = Ub S V^T
    keep = resolved(s)
    keep[rank:] = False
    modes, s, right = (ub[:, keep].T @ qt).T, s[keep], vt[keep].T
    if x is not matrix:
        modes, right = right, modes
    return Decomposition(modes, s, right, energy, "randomized")


def _from_rows(x, qt, energy, rng):
    """``Q^T X`` without a second pass when ``X = Q Q^T X``: least squares on a few rows of X, or None.

    With the range exact, ``X[rows] = Q[rows] B`` for ``B = Q^T X``, so a few
    rows determine B.  They are drawn with probabilities proportional to the
    leverage scores of Q (its squared row norms: flow modes concentrate near
    the body, where uniformly drawn rows would leave ``Q[rows]`` ill
    conditioned; Drineas, Mahoney & Muthukrishnan 2008), 8 l draws.  Accepted
    only if ``Q[rows]`` is well conditioned and ``||B||_F^2`` accounts for
    ``||X||_F^2`` to 1e-10 (the energy outside the range would be missing);
    else None (the caller makes the second pass).
    """
    lev = np.einsum("ij,ij->j", qt, qt)
    rows = np.unique(rng.choice(x.shape[0], size=8 * qt.shape[0], replace=True, p=lev / lev.sum()))
    q_rows = qt[:, rows].T  # (s, r)
    sv = np.linalg.svd(q_rows, compute_uv=False)
    if not sv.size or sv[-1] < 1e-6 * sv[0]:
        return None
    b = np.linalg.lstsq(q_rows, x[rows], rcond=None)[0]  # (r, M)
    return b if abs(squared_norm(b) - energy) <= 1e-10 * energy else None
