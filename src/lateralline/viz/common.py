"""What every figure shares: the headless matplotlib set-up, new-or-given axes, the body drawing and the field image.

Every plotting function of :mod:`lateralline.viz` draws a result object
(never computing physics), returns a :class:`matplotlib.figure.Figure` and
takes ``axes=None``: given axes (as many as the figure has panels), it draws
into them, as python-control's plots do; otherwise it makes a new figure.
Axes carry units, colour maps carry a colour bar, and the body (with its
sensors) is drawn in.
"""

from __future__ import annotations

import numpy as np

__all__ = ["draw_body", "panels"]


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") and not _interactive():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _interactive():
    import os

    return bool(os.environ.get("DISPLAY"))


def panels(axes, nrows, ncols, **kw):
    """A figure with ``nrows x ncols`` panels, or the figure of the given ``axes``.

    Parameters
    ----------
    axes : array_like of matplotlib.axes.Axes or None
        ``nrows * ncols`` axes to draw into; None: make a new figure.
    nrows, ncols : int
        Panel layout.
    **kw
        Passed to :func:`matplotlib.pyplot.subplots` for a new figure.

    Returns
    -------
    fig : matplotlib.figure.Figure
    axes : numpy.ndarray of matplotlib.axes.Axes, shape (nrows, ncols)
    """
    if axes is None:
        return _plt().subplots(nrows, ncols, squeeze=False, **kw)
    grid = np.asarray(axes, dtype=object).reshape(nrows, ncols)
    return grid.flat[0].figure, grid


def draw_body(ax, body, layout=None):
    """Fill the body outline and mark the sensors (white dots) on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes to draw on; its aspect is set equal and x, y are labelled [m].
    body : Body
        Body whose outline is filled.
    layout : SensorLayout, optional
        Sensors to mark; none are drawn if omitted.
    """
    z = body.outline(400)
    ax.fill(z.real, z.imag, color="0.35", zorder=3)
    if layout is not None:
        ax.plot(layout.z.real, layout.z.imag, "o", ms=4, mfc="white", mec="k", mew=0.6, zorder=4)
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _image(ax, snapshots, values, **kw):
    img = snapshots.to_image(values)
    x, y = snapshots.x, snapshots.y
    return ax.pcolormesh(x, y, img, shading="nearest", **kw)


def _density_image(ax, times, edges, density, cmap="viridis"):
    """Posterior density of alpha over time as a colour map (degrees on the axis, density per degree)."""
    dt = np.diff(times).mean() if times.size > 1 else 1.0
    t_edges = np.concatenate([times - 0.5 * dt, [times[-1] + 0.5 * dt]])
    per_deg = density * (np.pi / 180.0)
    return ax.pcolormesh(t_edges, np.degrees(edges), per_deg.T, cmap=cmap, shading="flat", rasterized=True)


def _alpha_panel(fig, ax, run, est_label):
    """Posterior density of alpha with its colour bar, the true and the estimated alpha."""
    m = _density_image(ax, run.times, run.alpha_edges, run.alpha_density)
    fig.colorbar(m, ax=ax, label="posterior density of α [1/deg]")
    ax.plot(run.times, np.degrees(run.alpha_true), color="tab:blue", lw=1.8, label="true α")
    ax.plot(run.times, np.degrees(run.alpha_est), color="tab:red", lw=1.0, label=est_label)
    _alpha_axes_limits(ax, run.alpha_true, run.alpha_est)
    ax.set_ylabel("angle of attack α [deg]")
    return ax


def _alpha_axes_limits(ax, *series):
    lo = min(float(np.min(np.degrees(s))) for s in series)
    hi = max(float(np.max(np.degrees(s))) for s in series)
    pad = max(0.5, 0.15 * (hi - lo))
    ax.set_ylim(lo - pad, hi + pad)
