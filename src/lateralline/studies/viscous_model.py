"""The CFD-trained offline model with cases held out (the viscous study's folds).

The model itself is built by the offline stage
(:func:`lateralline.offline.viscous.build_cfd_model`); this module chooses
which cases train it.
"""

from __future__ import annotations

import numpy as np

from ..flow import SnapshotSet
from ..offline.viscous import TAPS, build_cfd_model, fitted_taps, interpolated_library, training_rectangle

__all__ = ["TAPS", "held_out", "training_rectangle", "interpolated_library", "fitted_taps", "build_cfd_model"]


def held_out(lib: SnapshotSet, alphas_deg=(), speeds=()):
    """Indices of the cases kept for training when the given angles (both signs) and speeds are held out.

    Parameters
    ----------
    lib : SnapshotSet
    alphas_deg : sequence of float
        ``|alpha|`` values held out at every speed [deg] (a case and its mirror
        image go together: the mirror would otherwise give the case back).
    speeds : sequence of float
        Speeds held out at every angle [m/s].

    Returns
    -------
    numpy.ndarray of int
    """
    a = np.abs(np.degrees(lib.alpha))
    out = np.zeros(lib.n_snapshots, bool)
    for v in alphas_deg:
        out |= np.abs(a - abs(v)) < 1e-6
    for q in speeds:
        out |= np.abs(lib.speed - q) < 1e-6
    return np.flatnonzero(~out)
