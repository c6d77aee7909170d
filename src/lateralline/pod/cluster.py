"""POD of a dask array (chunked along space) on a ``dask.distributed`` cluster.

Optional dependencies (the ``scale`` extra: dask, distributed, zarr), imported
only when this path runs.  Two passes over the data, each streaming the
chunks from their store, so the workers never hold more than a few chunks:

1. the ``M x M`` triangular factor ``R`` of the tall-skinny QR ``X = Q R``
   (dask's TSQR: a QR per chunk, then a QR of the stacked factors), with
   ``||X||_F^2``; the SVD of ``R = U_R S V^T`` gives the singular values and
   right vectors exactly (no Gram matrix, no squared condition number);
2. the modes ``U = X (V S^-1)``, one matrix product per chunk.

With a ``rank`` well below the snapshot count, dask's randomized
``svd_compressed`` (the range finder of
:func:`~lateralline.pod.decompose.randomized_svd`) is used instead.
"""

from __future__ import annotations

import os
from contextlib import contextmanager

import numpy as np

from ..errors import ConfigError
from .base import Decomposition, resolved

__all__ = ["dask_svd", "dask_client"]


def _import_dask():
    try:
        import dask
        import dask.array as da
        import distributed
    except ImportError:  # pragma: no cover - depends on the environment
        raise ConfigError("the dask POD needs the optional dependencies: pip install 'lateralline[scale]'") from None
    return dask, da, distributed


@contextmanager
def dask_client(scheduler=None):
    """A ``distributed.Client`` for the computation, closed afterwards (the cluster it connects to is left running).

    Parameters
    ----------
    scheduler : str or distributed.Client, optional
        The scheduler's address (``"tcp://host:8786"``), or a client (used
        as it is and not closed); default: a local in-process cluster of one
        worker with one thread per core, started and stopped here.

    Yields
    ------
    distributed.Client
    """
    _, _, distributed = _import_dask()
    if isinstance(scheduler, distributed.Client):
        yield scheduler
        return
    if scheduler is None:
        with distributed.LocalCluster(n_workers=1, threads_per_worker=os.cpu_count() or 1, processes=False,
                                      dashboard_address=None) as cluster, distributed.Client(cluster) as client:
            yield client
        return
    if not isinstance(scheduler, str):
        raise ConfigError(f"scheduler must be an address string or a distributed.Client, got {scheduler!r}")
    try:
        client = distributed.Client(scheduler, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"cannot connect to the dask scheduler at {scheduler!r}: {exc}") from None
    with client:
        yield client


def _as_dask(matrix, chunk, da):
    if type(matrix).__module__.startswith("dask."):
        x = matrix
    else:
        a = np.asarray(matrix, dtype=float)
        rows = chunk or max(1, 2**22 // max(1, a.shape[1]))
        x = da.from_array(a, chunks=(rows, a.shape[1]))
    if x.ndim != 2:
        raise ConfigError(f"the snapshot matrix must be 2-D (D, M), got shape {x.shape}")
    if x.numblocks[1] != 1:  # TSQR (and our per-chunk products) want whole snapshots in a chunk row
        x = x.rechunk({1: -1})
    return x.astype(float)


#: Largest snapshot count for the exact TSQR route (its M x M factor is then at most 128 MiB).
TSQR_MAX_SNAPSHOTS = 4096


def dask_svd(matrix, rank=None, *, seed=0, power_iterations=1, chunk=None, scheduler=None, algorithm="auto"):
    """Thin SVD of a tall matrix on a dask cluster.

    Parameters
    ----------
    matrix : dask.array.Array or array_like, shape (D, M)
        Snapshots as columns, chunked along D (rechunked to one chunk along
        M if needed); an in-memory array is wrapped in chunks of ``chunk``
        rows.
    rank : int, optional
        Modes formed (the ``D x rank`` modes are what the client receives);
        None: every resolved mode.
    seed : int
        Seed of the randomized route.
    power_iterations : int
        Power iterations of the randomized route.
    chunk : int, optional
        Rows per chunk for an in-memory ``matrix``.
    scheduler : str or distributed.Client, optional
        See :func:`dask_client`.
    algorithm : {"auto", "tsqr", "compressed"}
        ``"tsqr"``: exact singular values and right vectors from the TSQR
        factor, then the modes in a second pass; ``"compressed"``: dask's
        randomized ``svd_compressed`` for ``rank`` modes.  ``"auto"``: TSQR up
        to :data:`TSQR_MAX_SNAPSHOTS` snapshots (or without a rank).

    Returns
    -------
    Decomposition
        Method ``"dask"``; modes with singular values above 1e-10 of the
        largest, as in-memory numpy arrays.

    Raises
    ------
    ConfigError
        If dask is missing, the scheduler unreachable, the algorithm unknown,
        or the matrix wide (``D < M``: decompose its transpose instead).
    """
    _, da, _ = _import_dask()
    if algorithm not in ("auto", "tsqr", "compressed"):
        raise ConfigError(f"unknown dask POD algorithm {algorithm!r}; use 'auto', 'tsqr' or 'compressed'")
    x = _as_dask(matrix, chunk, da)
    d, m = x.shape
    if d < m:
        raise ConfigError(f"the dask POD is for tall matrices (points >= snapshots), got {d} x {m}")
    if algorithm == "auto":
        algorithm = "tsqr" if rank is None or m <= TSQR_MAX_SNAPSHOTS else "compressed"
    if algorithm == "compressed" and rank is None:
        raise ConfigError("the randomized dask POD needs the number of modes (rank)")
    with dask_client(scheduler) as client:
        energy = (x * x).sum()
        if algorithm == "compressed":
            u, s, vt = da.linalg.svd_compressed(x, k=int(rank), n_power_iter=int(power_iterations), seed=int(seed))
            u, s, vt, energy = client.compute([u, s, vt, energy], sync=True)
            right = vt.T
        else:  # pass 1: R and the energy, one read of each chunk; pass 2: the modes
            _, r = da.linalg.tsqr(x)
            r, energy = client.compute([r, energy], sync=True)
            _, s, vt = np.linalg.svd(r)
            keep = resolved(s)
            keep[(m if rank is None else int(rank)):] = False
            s, right = s[keep], vt[keep].T
            u = client.compute(x @ (right / s), sync=True)
    return Decomposition(np.asarray(u), np.asarray(s), np.asarray(right), float(energy), "dask")
