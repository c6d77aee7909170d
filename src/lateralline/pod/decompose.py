"""The decompositions behind the POD: a snapshot matrix in, orthonormal modes, singular values and right vectors out.

The algorithms know nothing of flows, formulations or storage: they take a
``D x M`` matrix with the snapshots as columns.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError

__all__ = ["METHODS", "thin_pod"]

#: Decomposition methods by name (``pod.method`` of a scenario).
METHODS = ("svd", "snapshots")


def thin_pod(matrix, method="svd"):
    """POD basis of a snapshot matrix without forming ``X X^T``.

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
    """
    if method == "svd":
        modes, s, vt = np.linalg.svd(matrix, full_matrices=False)
        keep = s > s[0] * 1e-10 if s.size and s[0] > 0 else np.zeros(s.shape, dtype=bool)
        return modes[:, keep], s[keep], vt[keep].T
    if method == "snapshots":
        gram = matrix.T @ matrix
        lam, vec = np.linalg.eigh(gram)
        order = np.argsort(lam)[::-1]
        lam, vec = lam[order], vec[:, order]
        # eigh of X^T X resolves s only down to ~sqrt(eps) s_1: keep what is above that floor
        keep = lam > lam[0] * 1e-13 if lam[0] > 0 else np.zeros_like(lam, dtype=bool)
        s = np.sqrt(lam[keep])
        return matrix @ vec[:, keep] / s, s, vec[:, keep]
    raise ConfigError(f"unknown POD method {method!r}; use 'svd' or 'snapshots'")
