"""What every decomposition returns (:class:`Decomposition`), and the helpers they share."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["RESOLVED", "Decomposition", "resolved", "squared_norm", "orthonormal_rows"]

#: Singular values resolved by the SVD-based methods, relative to the largest.
RESOLVED = 1e-10


@dataclass(frozen=True, eq=False)
class Decomposition:
    """A thin (possibly truncated) SVD ``X ~ modes @ diag(singular_values) @ right.T``.

    Parameters
    ----------
    modes : numpy.ndarray, shape (D, r)
        Orthonormal left singular vectors.
    singular_values : numpy.ndarray, shape (r,)
        Descending, positive.
    right : numpy.ndarray, shape (M, r)
        Orthonormal right singular vectors.
    total_energy : float
        ``||X||_F^2``, the sum of *all* squared singular values (also those a
        truncated method did not compute) [units of X squared].
    method : str
        The method that computed it (``"auto"`` resolved).
    """

    modes: np.ndarray
    singular_values: np.ndarray
    right: np.ndarray
    total_energy: float
    method: str


def squared_norm(matrix):
    """``||X||_F^2`` of an in-memory matrix without a temporary of its size.

    Parameters
    ----------
    matrix : numpy.ndarray, shape (D, M)

    Returns
    -------
    float
    """
    a = np.asarray(matrix)
    if a.flags.c_contiguous or a.flags.f_contiguous:
        flat = a.ravel(order="K")
        return float(np.vdot(flat, flat))
    return float(np.einsum("ij,ij->", a, a))


def resolved(s):
    """Which singular values are resolved: above :data:`RESOLVED` times the largest.

    Parameters
    ----------
    s : numpy.ndarray, shape (r,)
        Descending singular values.

    Returns
    -------
    numpy.ndarray of bool, shape (r,)
        All False for an all-zero matrix.
    """
    if not (s.size and s[0] > 0):
        return np.zeros(s.shape, dtype=bool)
    return s > s[0] * RESOLVED


def orthonormal_rows(yt, tol=1e-7, floor=0.0):
    """Orthonormal basis of the row space of a wide matrix by two Gram-eigen passes (BLAS-3 only).

    Much faster than Householder QR for ``l x D`` with ``l << D``, and the
    row layout keeps the long axis contiguous; directions whose singular value
    is below ``tol`` times the largest (or below ``floor``) are dropped, so a
    rank-deficient sketch gives fewer rows.

    Parameters
    ----------
    yt : numpy.ndarray, shape (l, D)
    tol : float
        Relative singular-value floor (the Gram matrix resolves down to
        ~1e-8).
    floor : float
        Absolute singular-value floor.

    Returns
    -------
    numpy.ndarray, shape (r, D)
        Orthonormal rows (to rounding), r <= l, spanning the resolved row space
        of ``yt``, the strongest direction first.
    """
    for _ in range(2):  # the second pass restores orthogonality to rounding
        lam, vec = np.linalg.eigh(yt @ yt.T)
        keep = lam > max((tol**2) * lam[-1], floor**2) if lam.size and lam[-1] > 0 else np.zeros(lam.shape, dtype=bool)
        yt = (vec[:, keep] / np.sqrt(lam[keep])).T[::-1] @ yt
    return yt
