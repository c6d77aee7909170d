"""Figure of the wake study: true and estimated vorticity at several phases of the shedding cycle."""

from __future__ import annotations

import numpy as np

from .common import panels

__all__ = ["plot_wake_vorticity"]


def plot_wake_vorticity(study, axes=None):
    """True (top row) and estimated (bottom row) vorticity at four phases, with the probes.

    Parameters
    ----------
    study : WakeStudy
        With ``pictures`` (from :func:`~lateralline.studies.wake.run_wake_study`).
    axes : array_like of matplotlib.axes.Axes, optional
        Eight axes (2 x 4); a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.patches import Circle

    pic = study.pictures
    fig, ax = panels(axes, 2, 4, figsize=(15, 4.6), sharex=True, sharey=True)
    ax = np.asarray(ax).reshape(2, 4)
    lim = 3.0
    n, sigma = pic["run"]
    for j in range(4):
        for i, (key, label) in enumerate((("true", "DNS"), ("estimated", f"estimated, {n} probes, sigma {sigma:g} U"))):
            a = ax[i, j]
            m = a.pcolormesh(pic["x"], pic["y"], pic[key][j], cmap="RdBu_r", vmin=-lim, vmax=lim, shading="auto")
            a.add_patch(Circle((0, 0), 0.5, color="0.6"))
            a.plot(pic["probes"].real, pic["probes"].imag, "k.", ms=5)
            a.set_aspect("equal")
            a.set_title(f"{label}\nt = {pic['times'][j]:.1f}, phase {pic['phases'][j]:.0f} deg", fontsize=8)
            if j == 0:
                a.set_ylabel("y / D")
            if i == 1:
                a.set_xlabel("x / D")
    fig.colorbar(m, ax=ax, shrink=0.8, label="vorticity [U/D]")
    return fig
