"""Figures of the POD study: error maps (Fig. 3.1), convergence (Table 3.1) and modes (Fig. 5.2)."""

from __future__ import annotations

import numpy as np

from ..studies.thesis import TABLE_3_1
from .common import _image, draw_body, panels

__all__ = ["plot_pod_error_maps", "plot_pod_convergence", "plot_modes"]


def plot_pod_error_maps(study, snapshot_index=None, counts=(1, 2, 3, 4), axes=None):
    """Fig. 3.1: ``|Û - U|`` of the speed for one library snapshot and several mode counts.

    Parameters
    ----------
    study : PodStudy
    snapshot_index : int, optional
        Library snapshot to show; default: the one closest to Q = 0.3 m/s, alpha = 10 deg.
    counts : sequence of int
        Mode counts, one panel each (those above the modes available are skipped).
    axes : array_like of matplotlib.axes.Axes, optional
        Axes to draw into (two columns, one row per two counts).

    Returns
    -------
    matplotlib.figure.Figure
    """
    snaps, pod = study.snapshots, study.pod
    if snapshot_index is None:
        snapshot_index = int(np.argmin(np.abs(snaps.speed - 0.3) / 0.3 + np.abs(snaps.alpha - np.radians(10.0))))
    counts = [k for k in counts if k <= pod.n_available]
    errs = [study.speed_error(snapshot_index, k) for k in counts]
    vmax = max(float(np.max(e)) for e, _ in errs) or 1.0
    ncol = 2 if len(counts) > 1 else 1
    nrow = int(np.ceil(len(counts) / ncol))
    fig, axes = panels(axes, nrow, ncol, figsize=(5.2 * ncol, 2.9 * nrow), constrained_layout=True)
    for ax, k, (e, eb) in zip(axes.flat, counts, errs):
        m = _image(ax, snaps, e, cmap="magma", vmin=0, vmax=vmax)
        draw_body(ax, study.body, study.layout)
        ax.set_title(f"{k} mode{'s' if k > 1 else ''}: Ē = {eb:.2f} %")
    for ax in list(axes.flat)[len(counts):]:
        ax.axis("off")
    fig.colorbar(m, ax=axes, label="|Û − U| speed error [m/s]")
    fig.suptitle(
        f"POD error, {study.formulation} formulation, Q = {snaps.speed[snapshot_index]:.2f} m/s, "
        f"α = {np.degrees(snaps.alpha[snapshot_index]):.0f}°"
    )
    return fig


def plot_pod_convergence(studies, axes=None):
    """Table 3.1 as a figure: mean Ē and energy fraction against the mode count.

    Parameters
    ----------
    studies : sequence of PodStudy
        One per formulation.
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes: Ē and energy fraction.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, grid = panels(axes, 1, 2, figsize=(10, 3.6), constrained_layout=True)
    a1, a2 = grid.flat
    for st in studies:
        a1.semilogy(st.n_modes, np.maximum(st.ebar_mean, 1e-14), "o-", label=st.formulation)
        a2.semilogy(st.n_modes, np.maximum(st.energy_fraction, 1e-32), "o-", label=st.formulation)
    a1.semilogy(list(TABLE_3_1), list(TABLE_3_1.values()), "k^--", label="thesis Table 3.1")
    a1.set_xlabel("number of POD modes")
    a1.set_ylabel("mean Ē over the library [%]")
    a2.set_xlabel("mode index")
    a2.set_ylabel("energy fraction σ²/Σσ² [-]")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend()
    return fig


def plot_modes(study, count=4, axes=None):
    """Fig. 5.2: the leading POD modes as speed-like fields (``components``: magnitude of (u, v) mode).

    Parameters
    ----------
    study : PodStudy
        Supplies the fitted POD, the field grid, the body and the sensors.
    count : int
        Number of leading modes to show (capped by the modes available).
    axes : array_like of matplotlib.axes.Axes, optional
        Axes to draw into (two columns).

    Returns
    -------
    matplotlib.figure.Figure
    """
    snaps, pod = study.snapshots, study.pod
    count = min(count, pod.n_available)
    ncol = 2
    nrow = int(np.ceil(count / ncol))
    fig, axes = panels(axes, nrow, ncol, figsize=(10.4, 2.9 * nrow), constrained_layout=True)
    for k, ax in enumerate(axes.flat[:count]):
        mode = pod.modes_[:, k]
        values = pod.speed_of(mode) if pod.formulation == "components" else mode
        label = "|mode| (u, v) [-]" if pod.formulation == "components" else "mode value [-]"
        cmap = "viridis" if pod.formulation == "components" else "RdBu_r"
        lim = float(np.max(np.abs(values)))
        m = _image(ax, snaps, values, cmap=cmap, vmin=0 if pod.formulation == "components" else -lim, vmax=lim)
        draw_body(ax, study.body, study.layout)
        ax.set_title(f"mode {k + 1} (energy {100 * pod.energy_fraction_[k]:.3g} %)")
        fig.colorbar(m, ax=ax, label=label)
    for ax in list(axes.flat)[count:]:
        ax.axis("off")
    return fig
