"""Figures of study C (the wake from surface pressure taps) and of placement in viscous flow."""

from __future__ import annotations

import numpy as np

from .common import panels

__all__ = ["plot_wake_taps", "plot_wake_taps_series", "plot_viscous_placement"]

_STYLE = {"observability": ("-", "o"), "leading pair": (":", "^"), "even": ("--", "s")}
_TAP_COLOUR = {"observability": "C3", "leading pair": "C2", "even": "0.3"}
_OFFSET = {"observability": -0.2, "leading pair": 0.0, "even": 0.2}


def plot_wake_taps(study, axes=None):
    """Coefficient error, phase error and Ē against the number of taps, and the layouts.

    Parameters
    ----------
    study : WakeTapStudy
        From :func:`~lateralline.studies.wake_taps.run_wake_taps_study`.
    axes : array_like of matplotlib.axes.Axes, optional
        Four axes (2 x 2); a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = panels(axes, 2, 2, figsize=(11, 8))
    ax = np.asarray(ax).reshape(2, 2)
    from matplotlib.ticker import MaxNLocator

    rows = study.table()
    levels = sorted({r[2] for r in rows})
    dashes = dict(zip(levels, ["-", "--", ":", "-."] * 4))
    for lv in levels:
        for kind, (_, mk) in _STYLE.items():
            sel = [r for r in rows if r[0] == kind and r[2] == lv]
            if not sel:
                continue
            n = [r[1] for r in sel]
            for a, col in ((ax[0, 0], 3), (ax[0, 1], 5), (ax[1, 0], 7)):
                a.errorbar(n, [r[col] for r in sel], yerr=[r[col + 1] for r in sel], ls=dashes[lv], marker=mk, color=_TAP_COLOUR[kind], ms=4,
                           capsize=2, lw=1.2, label=f"{kind}, noise {100 * lv:g} % of ½ρU²")
    ax[1, 0].axhline(study.floor_ebar, color="k", lw=0.8, ls=":", label="projection floor")
    for a, label in ((ax[0, 0], "coefficient error [%]"), (ax[0, 1], "median |phase error|, leading pair [deg]"),
                     (ax[1, 0], "median Ē of the speed [%]")):
        a.set_xlabel("taps N")
        a.set_ylabel(label)
        a.grid(alpha=0.3)
        a.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax[0, 0].legend(fontsize=6, ncol=2)
    ax[1, 0].legend(handles=[ax[1, 0].lines[-1]], fontsize=7)
    a = ax[1, 1]
    for (kind, n), lay in sorted(study.layouts.items()):
        ls, mk = _STYLE[kind]
        a.plot(np.mod(np.array(lay.angles_deg) + 180.0, 360.0) - 180.0, np.full(len(lay.angles_deg), n + _OFFSET[kind]), mk,
               mfc="none" if kind == "even" else _TAP_COLOUR[kind], mec=_TAP_COLOUR[kind], ms=5,
               label=kind if n == min(k[1] for k in study.layouts) else None)
    a.set_xlim(-180, 180)
    a.set_xticks(np.arange(-180, 181, 45))
    a.set_xlabel("tap angle from the rear stagnation point, counter-clockwise [deg]")
    a.set_ylabel("taps N")
    a.yaxis.set_major_locator(MaxNLocator(integer=True))
    a.legend(fontsize=7)
    a.grid(alpha=0.3)
    fig.tight_layout()
    return fig


def plot_wake_taps_series(study, axes=None):
    """The leading coefficient pair over the test period: true and estimated by both layouts.

    Parameters
    ----------
    study : WakeTapStudy
        With ``series`` (the run of ``settings["picture"]``).
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes (1 x 2); a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = panels(axes, 1, 2, figsize=(12, 3.4), sharex=True)
    ax = np.asarray(ax).ravel()
    s = study.series
    n, lv = study.settings["picture"]
    for k in range(2):
        ax[k].plot(s["times"], s["true"][:, k], "k-", lw=1.5, label="CFD, projected")
        for kind, (ls, _) in _STYLE.items():
            if kind in s:
                ax[k].plot(s["times"], s[kind][:, k], ls, color=_TAP_COLOUR[kind], lw=1.2, label=f"{kind} taps")
        ax[k].set_xlabel("time [s] (D = 1 m, U = 1 m/s)")
        ax[k].set_ylabel(f"coefficient c{k + 1} [joint POD units]")
        ax[k].set_title(f"N = {n}, noise {100 * lv:g} % of ½ρU², seed {study.settings['seeds'][0]}", fontsize=9)
        ax[k].grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    return fig


def plot_viscous_placement(study, key="log_trace_inv", scoring="nominal", axes=None):
    """One index over the symmetric placements, potential flow beside viscous flow, with each world's optimum.

    Parameters
    ----------
    study : ViscousPlacementStudy
        From :func:`~lateralline.studies.placement_viscous.run_viscous_placement_study`.
    key : str
        Index (a key of the sweeps' maps).
    scoring : str
        ``"nominal"``, ``"envelope_W"`` or ``"envelope_mean"``.
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes; a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = panels(axes, 1, 2, figsize=(11, 4.4))
    ax = np.asarray(ax).ravel()
    for a, (world, sweep) in zip(ax, (("potential flow", study.potential.sweeps[scoring]), ("viscous (SST)", study.sweeps[scoring]))):
        g = sweep.gamma_deg
        v = np.where(np.isfinite(sweep.maps[key]), sweep.maps[key], np.nan)
        m = a.pcolormesh(g, g, v.T, shading="auto", cmap="viridis")
        fig.colorbar(m, ax=a, label=f"{key} (lower is better)")
        for other, mk, col in ((study.potential.sweeps[scoring], "o", "w"), (study.sweeps[scoring], "x", "r")):
            b = other.best[key]
            if b is not None:
                a.plot([b[0], b[1]], [b[1], b[0]], mk, color=col, ms=8, mew=2)
        a.set_xlabel("γ₁ [deg] (180 = nose)")
        a.set_ylabel("γ₂ [deg]")
        a.set_title(f"{world}, {scoring}: white o potential optimum, red x viscous", fontsize=9)
    fig.tight_layout()
    return fig
