"""Figures of the viscous study: the estimators' alpha errors and closed loops on viscous truth."""

from __future__ import annotations

import numpy as np

from .common import panels

__all__ = ["plot_viscous_gap"]


def plot_viscous_gap(study, axes=None):
    """Alpha error of the rotation, the closed loop, and the alpha RMSE over seeds, for each row of the gap table.

    Parameters
    ----------
    study : ViscousStudy
        From :func:`~lateralline.studies.run_viscous_study` (its ``series``: seed 0 of each gap row).
    axes : sequence of 3 matplotlib.axes.Axes, optional
        Draw into these; default a new figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = panels(axes, 1, 3, figsize=(14, 4.0), constrained_layout=True)
    a0, a1, a2 = ax[0]
    colours = ("tab:blue", "tab:red", "tab:green")
    rows = list(study.series)
    for k, (label, s) in enumerate(study.series.items()):
        col = colours[k % len(colours)]
        a0.plot(s["times"], np.degrees(s["alpha_est"] - s["alpha_true"]), color=col, lw=1.0, label=label)
        a1.plot(s["loop_times"], np.degrees(s["loop_alpha"]), color=col, lw=1.2, label=label)
    a0.axhline(0.0, color="k", lw=0.5)
    m = study.scenario.motion
    a0.set(xlabel="time t [s]", ylabel="α estimated − α true [deg]",
           title=f"rotation α = {m.amplitude_deg:g}° sin(2π {m.frequency_hz:g} t), Q = {m.speed_m_s:g} m/s, seed 0")
    a0.legend(fontsize=7, loc="upper right")
    c = study.scenario.control
    a1.axhspan(-c.tolerance_deg, c.tolerance_deg, color="0.85", label=f"±{c.tolerance_deg:g}° band")
    a1.axvline(c.settle_after_s, color="k", ls=":", lw=0.8)
    a1.set(xlabel="time t [s]", ylabel="true α [deg]", title=f"closed loop from {c.alpha0_deg:g}°, seed 0")
    a1.legend(fontsize=7, loc="upper right")
    for k, label in enumerate(rows):
        vals = [r.alpha_rmse_deg for r in study.runs if r.row == label]
        a2.plot(np.full(len(vals), k) + np.linspace(-0.15, 0.15, len(vals)), vals, "o", color=colours[k % len(colours)], ms=4)
    a2.set_xticks(range(len(rows)), [r.replace(", ", "\n") for r in rows], fontsize=7)
    a2.set(ylabel="α RMSE, t ≥ 1 s [deg]", title="α RMSE per noise seed")
    a2.set_ylim(bottom=0.0)
    return fig
