"""Cost growth of the filters: update latency against mode count and against grid or particle count."""

from __future__ import annotations

import numpy as np

from .common import panels

__all__ = ["plot_cost_growth"]


def plot_cost_growth(by_modes, by_size, axes=None):
    """Two log-scale panels: latency per update against the number of modes, and against the number of nodes or particles.

    Parameters
    ----------
    by_modes : dict of str to tuple
        Filter label -> ``(modes, latency_ms, exponent_text)``: arrays of
        shape (n,) and the fitted growth, e.g. ``"x4.6 per mode"``.
    by_size : dict of str to tuple
        Filter label -> ``(count, latency_ms, exponent_text)``: nodes or
        particles, shape (n,), and e.g. ``"G^0.98 (theory G^1)"``.
    axes : sequence of two matplotlib.axes.Axes, optional
        Draw into these; default: a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = panels(axes, 1, 2, figsize=(11, 4.2))
    left, right = ax[0, 0], ax[0, 1]
    for label, (x, y, text) in by_modes.items():
        left.semilogy(np.asarray(x), np.asarray(y), "o-", label=f"{label}: {text}")
    left.set_xlabel("POD modes O")
    left.set_ylabel("predict + update + estimate [ms]")
    left.set_title("latency against mode count")
    for label, (x, y, text) in by_size.items():
        right.loglog(np.asarray(x), np.asarray(y), "o-", label=f"{label}: {text}")
    right.set_xlabel("grid nodes G or particles N")
    right.set_ylabel("predict + update + estimate [ms]")
    right.set_title("latency against grid or particle count (2 modes)")
    for a in (left, right):
        a.axhline(50.0, color="0.6", lw=0.8, ls="--")
        a.grid(True, which="both", alpha=0.3)
        a.legend(fontsize=7)
    fig.tight_layout()
    return fig
