"""Figures of the estimation and closed-loop studies: fields (Figs. 4.2 / 4.3), Ē and coefficients, alpha tracking (Fig. 5.4), the closed loop (Fig. 5.5)."""

from __future__ import annotations

import numpy as np

from .common import _alpha_panel, _image, draw_body, panels

__all__ = ["plot_estimated_fields", "plot_estimation_timeseries", "plot_alpha_tracking", "plot_closed_loop"]


def plot_estimated_fields(study, axes=None):
    """Figs. 4.2 / 4.3: true (left) and estimated (right) speed fields at the instants the run kept.

    Parameters
    ----------
    study : EstimationStudy
        Its run keeps the fields at :data:`~lateralline.studies.estimation.FIELD_TIMES_S`
        (those within the run).
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes per kept instant (rows), true then estimated.

    Returns
    -------
    matplotlib.figure.Figure
        One row per instant: the true speed field and the POD reconstruction
        of the MAP estimate [m/s].
    """
    run, model = study.run, study.model
    snaps = model.snapshots
    rows = len(run.frame_index)
    vmax = float(np.max(run.speed_true_frames))
    fig, axes = panels(axes, rows, 2, figsize=(9.5, 2.3 * rows + 0.6), constrained_layout=True)
    for row, k in enumerate(run.frame_index):
        for col, (vals, what) in enumerate(((run.speed_true_frames[row], "true"), (run.speed_est_frames[row], "estimated"))):
            ax = axes[row, col]
            m = _image(ax, snaps, vals, cmap="viridis", vmin=0, vmax=vmax)
            draw_body(ax, model.body, model.layout)
            title = f"t = {run.times[k]:.2f} s, α = {np.degrees(run.alpha_true[k]):+.2f}°: {what}"
            if col == 1:
                title += f" (Ē = {run.ebar[k]:.2f} %)"
            ax.set_title(title, fontsize=9)
    fig.colorbar(m, ax=axes, label="speed |u| [m/s]", shrink=0.6)
    return fig


def plot_estimation_timeseries(study, axes=None):
    """Ē(t), the true angle of attack, and true vs estimated coefficients with 2σ bands.

    Parameters
    ----------
    study : EstimationStudy
        The run to draw.
    axes : array_like of matplotlib.axes.Axes, optional
        ``2 + O`` axes, one above the other.

    Returns
    -------
    matplotlib.figure.Figure
    """
    run = study.run
    o = run.coeff_map.shape[1]
    fig, grid = panels(axes, 2 + o, 1, figsize=(8, 2.0 * (2 + o)), sharex=True, constrained_layout=True)
    axes = grid[:, 0]
    axes[0].semilogy(run.times, run.ebar, label="estimate (MAP)")
    floor = 1e-3
    axes[0].semilogy(run.times, np.maximum(run.ebar_projection, floor), "--", label=f"projection of true field (clipped at {floor:g} %)")
    axes[0].set_ylim(bottom=floor / 2)
    axes[0].set_ylabel("Ē [%]")
    axes[0].legend(fontsize=8)
    axes[1].plot(run.times, np.degrees(run.alpha_true), "k")
    axes[1].set_ylabel("α true [deg]")
    for j in range(o):
        ax = axes[2 + j]
        sd = np.sqrt(np.maximum(run.coeff_cov[:, j, j], 0))
        ax.fill_between(run.times, run.coeff_mean[:, j] - 2 * sd, run.coeff_mean[:, j] + 2 * sd, alpha=0.25, label="mean ± 2σ")
        ax.plot(run.times, run.coeff_true[:, j], "k", label="true (projection)")
        ax.plot(run.times, run.coeff_map[:, j], "r.", ms=2, label="MAP")
        ax.set_ylabel(f"c{j + 1} [m/s·√P]")
    axes[2].legend(fontsize=8, loc="upper right")
    axes[-1].set_xlabel("time t [s]")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    return fig


def plot_alpha_tracking(study, axes=None):
    """Fig. 5.4 equivalent: true and estimated angle of attack over time, over the posterior density of alpha.

    Parameters
    ----------
    study : EstimationStudy
        The run to draw (alpha, its posterior density and interval).
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes: alpha over its density, and the error.

    Returns
    -------
    matplotlib.figure.Figure
    """
    run = study.run
    fig, grid = panels(axes, 2, 1, figsize=(8, 5.5), sharex=True, constrained_layout=True, height_ratios=[3, 1.3])
    axes = grid[:, 0]
    ax = _alpha_panel(fig, axes[0], run, "estimated α (mapping of MAP)")
    ax.plot(run.times, np.degrees(run.alpha_interval), color="white", lw=0.6, ls=":")
    rmse = run.alpha_rmse(1.0)
    ax.set_title(
        f"{study.scenario.name}: α tracking, RMSE {np.degrees(rmse):.2f}° for t ≥ 1 s (dotted: credible interval)"
        if rmse is not None else f"{study.scenario.name}: α tracking", fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper right")
    axes[1].plot(run.times, np.degrees(run.alpha_est - run.alpha_true), "k", lw=0.8)
    axes[1].axhline(0.0, color="0.6", lw=0.5)
    axes[1].set_ylabel("error [deg]")
    axes[1].set_xlabel("time t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return fig


def plot_closed_loop(study, axes=None):
    """Fig. 5.5 equivalent (alpha with its posterior density) and the controller torque.

    Parameters
    ----------
    study : ControlStudy
        The run to draw.
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes: alpha over its density, and the torque.

    Returns
    -------
    matplotlib.figure.Figure
    """
    run = study.run
    sc = study.scenario.control
    fig, grid = panels(axes, 2, 1, figsize=(8, 6), sharex=True, constrained_layout=True, height_ratios=[3, 1.5])
    axes = grid[:, 0]
    ax = _alpha_panel(fig, axes[0], run, "estimated α (fed back)")
    tol = sc.tolerance_deg
    des = np.degrees(run.alpha_desired)
    for sign in (-1, 1):
        ax.axhline(des + sign * tol, color="w", lw=0.7, ls="--")
    ax.axvline(sc.settle_after_s, color="w", lw=0.7, ls=":")
    worst = run.max_abs_error_after(sc.settle_after_s)
    worst_text = f"max |α − α_des| after {sc.settle_after_s:g} s: {np.degrees(worst):.2f}°" if worst is not None else ""
    ax.set_title(
        f"{study.scenario.name}: closed loop from {sc.alpha0_deg:g}°, {study.scenario.pod.formulation} POD, "
        f"{run.coeff_map.shape[1]} modes; {worst_text} (dashed: ±{tol:g}°)", fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper right")
    axes[1].step(run.times, run.torque * 1e3, where="post", color="k", lw=0.8)
    axes[1].set_ylabel("control torque T_c [mN·m]")
    axes[1].set_xlabel("time t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return fig
