"""Incremental POD: Brand's (2002) thin SVD updated one chunk of snapshots at a time.

For snapshot sets that do not fit in memory (or arrive over time): only the
current modes (``D x r``), one chunk of ``c`` snapshots and the right vectors
(``M x r``) are held.  Each update projects the chunk on the modes, splits off
the orthonormal residual, and re-diagonalises the small ``(r + c)`` core:

``[U S, C] = [U, J] [[S, L], [0, K]]``,  ``L = U^T C``,  ``J K = C - U L``

(Brand, "Incremental singular value decomposition of uncertain data with
missing values", ECCV 2002).  Kept to ``rank + buffer`` directions between
updates, so the result is exact when the data's rank is at most that, and
otherwise accurate to the discarded singular values.  Cost
``O(D (r + c)^2)`` per chunk, one read of the data.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .base import Decomposition, orthonormal_rows, resolved

__all__ = ["IncrementalSVD", "incremental_svd"]


class IncrementalSVD:
    """Thin SVD of a matrix whose columns (snapshots) arrive in chunks.

    Parameters
    ----------
    rank : int, optional
        Modes returned (None: every resolved mode, i.e. the exact thin SVD of
        everything seen).
    buffer : int
        Directions kept beyond ``rank`` between updates (accuracy of the
        trailing returned modes when the data is not of low rank).

    Attributes
    ----------
    modes_ : numpy.ndarray, shape (D, k)
        Current orthonormal modes (``k <= rank + buffer``).
    singular_values_ : numpy.ndarray, shape (k,)
    right_ : numpy.ndarray, shape (n, k)
        Right vectors of the n snapshots seen so far.
    total_energy_ : float
        ``||X||_F^2`` of everything seen, kept or not.
    """

    def __init__(self, rank=None, buffer=10):
        if rank is not None and (isinstance(rank, bool) or not isinstance(rank, (int, np.integer)) or rank < 1):
            raise ConfigError(f"incremental POD rank must be a positive integer, got {rank!r}")
        self.rank = rank
        self.buffer = int(buffer)
        self.modes_ = None
        self.singular_values_ = np.zeros(0)
        self.right_ = np.zeros((0, 0))
        self.total_energy_ = 0.0

    def partial_fit(self, columns):
        """Add a chunk of snapshots; returns ``self``.

        Parameters
        ----------
        columns : array_like, shape (D, c)
            The next ``c`` snapshots as columns (read into memory here).

        Returns
        -------
        IncrementalSVD
        """
        c = np.asarray(columns, dtype=float)
        if c.ndim != 2 or (self.modes_ is not None and c.shape[0] != self.modes_.shape[0]):
            want = "(D, c)" if self.modes_ is None else f"({self.modes_.shape[0]}, c)"
            raise ConfigError(f"a chunk of snapshots must have shape {want}, got {c.shape}")
        # everything on the transposes (snapshots and modes as rows): the long axis stays contiguous
        ct = np.ascontiguousarray(c.T)  # (c, D); free for a chunk of snapshots-as-rows storage
        self.total_energy_ += float(np.vdot(ct.ravel(), ct.ravel()))
        if self.modes_ is None:  # the first chunk is an update of an empty basis (no tall SVD)
            self.modes_, self.right_ = np.zeros((c.shape[0], 0)), np.zeros((0, 0))
        ut, s, v = self.modes_.T, self.singular_values_, self.right_
        r, width = s.size, ct.shape[0]
        proj = ut @ ct.T  # (r, c) = U^T C
        resid = ct - proj.T @ ut  # (C - U L)^T
        again = ut @ resid.T  # classical Gram-Schmidt twice: orthogonal to the modes to rounding
        resid -= again.T @ ut
        proj += again
        # the residual's basis; below 1e-13 of s_1 a residual is rounding (the data lies in the modes' span)
        jt = orthonormal_rows(resid, floor=1e-13 * s[0] if s.size else 0.0)
        k = jt @ resid.T
        core = np.zeros((r + jt.shape[0], r + width))
        core[:r, :r] = np.diag(s)
        core[:r, r:] = proj
        core[r:, r:] = k
        uq, sq, vqt = np.linalg.svd(core, full_matrices=False)
        vq = vqt.T
        new_ut = uq[:r].T @ ut + uq[r:].T @ jt  # ([U, J] Uq)^T
        new_v = np.concatenate([v @ vq[:r], vq[r:]], axis=0)  # [[V, 0], [0, I]] @ vq
        self._keep(new_ut.T, sq, new_v)
        return self

    def _keep(self, u, s, v):
        limit = s.size if self.rank is None else self.rank + self.buffer
        keep = resolved(s)
        keep[limit:] = False
        self.modes_, self.singular_values_, self.right_ = u[:, keep], s[keep], v[:, keep]

    def result(self):
        """The decomposition of everything seen, truncated to ``rank``.

        Returns
        -------
        Decomposition
            Method ``"incremental"``.

        Raises
        ------
        ConfigError
            If no snapshot was added.
        """
        if self.modes_ is None:
            raise ConfigError("the incremental POD has seen no snapshots")
        k = self.singular_values_.size if self.rank is None else min(self.rank, self.singular_values_.size)
        return Decomposition(self.modes_[:, :k], self.singular_values_[:k], self.right_[:, :k], self.total_energy_, "incremental")


def incremental_svd(matrix, rank=None, chunk=64, buffer=10):
    """Incremental thin SVD of a matrix read ``chunk`` columns at a time.

    Parameters
    ----------
    matrix : array_like, shape (D, M)
        Snapshots as columns; anything whose ``matrix[:, j0:j1]`` reads into
        memory (numpy, dask, zarr or h5py arrays, memory maps).  Only one
        chunk is in memory at once.
    rank : int, optional
        Modes returned (None: all resolved).
    chunk : int
        Snapshots per update.
    buffer : int
        See :class:`IncrementalSVD`.

    Returns
    -------
    Decomposition

    Raises
    ------
    ConfigError
        If ``chunk`` is not a positive integer.
    """
    if isinstance(chunk, bool) or not isinstance(chunk, (int, np.integer)) or chunk < 1:
        raise ConfigError(f"incremental POD chunk must be a positive integer, got {chunk!r}")
    inc = IncrementalSVD(rank, buffer)
    m = matrix.shape[1]
    for j0 in range(0, m, chunk):
        inc.partial_fit(np.asarray(matrix[:, j0:j0 + chunk]))
    return inc.result()
