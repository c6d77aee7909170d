"""Figures of the sensor-placement study: index maps (Fig. 3.4) and estimation error against index."""

from __future__ import annotations

import numpy as np

from .common import draw_body, panels

__all__ = ["PLACEMENT_LABELS", "plot_placement_maps", "plot_placement_errors", "plot_placement_layout"]


#: Colour-bar labels of the placement indices (all costs: lower is better).
PLACEMENT_LABELS = {
    "I1": "I₁ = log W_O(1,1)⁻¹",
    "I2": "I₂ = log W_O(2,2)⁻¹",
    "I3": "I₃ = log tr(W_O)⁻¹",
    "Ic": "I_c = l₁I₁ + l₂I₂ + l₃I₃",
    "neg_log_min_eig": "−log λ_min(W) (full vector)",
    "log_cond": "log cond(W) (full vector)",
    "log_trace_inv": "log tr(W⁻¹) (full vector)",
}


def plot_placement_maps(sweeps, names, marks=None, title=None, axes=None):
    """Fig. 3.4: index maps over the symmetric placements ``(gamma_1, gamma_2)``, optimum marked.

    Parameters
    ----------
    sweeps : dict of str to PlacementSweep
        One row of panels per sweep (e.g. ``{"nominal": ..., "envelope": ...}``).
    names : sequence of str
        One column per index (keys of ``PlacementSweep.maps``).
    marks : dict of str to tuple, optional
        Extra points ``(gamma_1, gamma_2)`` [deg] per index, drawn as crosses
        (the thesis' optima).
    title : str, optional
        Figure title.
    axes : array_like of matplotlib.axes.Axes, optional
        One row per sweep, one column per index.

    Returns
    -------
    matplotlib.figure.Figure
        Separation-violating placements are blank; a panel whose index is
        infinite everywhere says so.
    """
    rows = list(sweeps.items())
    new = axes is None
    fig, axes = panels(axes, len(rows), len(names), figsize=(4.3 * len(names), 3.7 * len(rows) + 0.4))
    if new:
        fig.subplots_adjust(left=0.06, right=0.97, bottom=0.1, top=0.88 if title else 0.93, wspace=0.35, hspace=0.35)
    for r, (row, sweep) in enumerate(rows):
        g = sweep.gamma_deg
        for c, name in enumerate(names):
            ax = axes[r, c]
            values = sweep.maps[name]
            finite = np.isfinite(values)
            ax.set_xlabel("γ₁ [deg]")
            ax.set_ylabel("γ₂ [deg]")
            ax.set_aspect("equal")
            ax.set_title(f"{row}: {name}", fontsize=10)
            ax.set_xlim(g[0], g[-1])
            ax.set_ylim(g[0], g[-1])
            if not finite.any():
                ax.text(0.5, 0.5, f"{name} = +∞ at every placement\n(a Gramian entry is 0 at an operating point)", ha="center", va="center", transform=ax.transAxes)
                continue
            m = ax.pcolormesh(g, g, np.where(finite, values, np.nan).T, shading="nearest", cmap="viridis")
            fig.colorbar(m, ax=ax, label=PLACEMENT_LABELS.get(name, name), shrink=0.85)
            best = sweep.best[name]
            if best is not None:
                ax.plot([best[0], best[1]], [best[1], best[0]], "w*", ms=11, mec="k", label=f"best ({best[0]:g}°, {best[1]:g}°)")
            if marks and name in marks:
                ax.plot(*marks[name], "rx", ms=9, mew=2, label=f"thesis ({marks[name][0]:g}°, {marks[name][1]:g}°)")
            ax.legend(fontsize=7, loc="lower left")
    if title:
        fig.suptitle(title)
    return fig


def plot_placement_errors(study, names, axes=None):
    """Estimation error of each candidate placement against its index, one panel per index.

    Parameters
    ----------
    study : PlacementStudy
        With a Monte Carlo table.
    names : sequence of str
        Candidate index keys (e.g. ``"envelope:Ic"``).
    axes : array_like of matplotlib.axes.Axes, optional
        One column per index; two rows (Ē, alpha) if alpha errors exist, else one.

    Returns
    -------
    matplotlib.figure.Figure
        Top row: mean Ē over the seeds (bars: standard deviation) [%]; bottom
        row: RMS alpha error [deg] if available; Spearman rho in the titles.
    """
    mc = study.monte_carlo
    have_alpha = np.isfinite(mc.alpha_rmse_deg).any()
    nrow = 2 if have_alpha else 1
    new = axes is None
    fig, axes = panels(axes, nrow, len(names), figsize=(3.8 * len(names), 3.3 * nrow + 0.4))
    if new:
        fig.subplots_adjust(left=0.07, right=0.98, bottom=0.12, top=0.86, wspace=0.35, hspace=0.45)
    rows = [("ebar", mc.ebar, "median Ē, t ≥ 1 s [%]")]
    if have_alpha:
        rows.append(("alpha", mc.alpha_rmse_deg, "RMS α error, t ≥ 1 s [deg]"))
    for c, name in enumerate(names):
        x = np.array([cand.indices[name] for cand in study.candidates])
        for r, (key, err, label) in enumerate(rows):
            ax = axes[r, c]
            ok = np.isfinite(x)
            ax.errorbar(x[ok], err.mean(axis=1)[ok], yerr=err.std(axis=1, ddof=1)[ok] if err.shape[1] > 1 else None, fmt="o", ms=4, capsize=2)
            ax.set_yscale("log")
            ax.set_xlabel(f"{name} (lower = better)")
            ax.set_ylabel(label)
            rho = study.correlations.get(name, {}).get(f"{key}_rho", np.nan)
            ax.set_title(f"Spearman ρ = {rho:+.2f}", fontsize=10)
            ax.grid(True, alpha=0.3)
    fig.suptitle(f"{len(study.candidates)} candidate placements, {mc.seeds.size} seeds each")
    return fig


def plot_placement_layout(study, axes=None):
    """The chosen sensors on the body: the scenario's layout, the optimiser's and the Monte Carlo's best.

    Parameters
    ----------
    study : PlacementStudy
        From :func:`~lateralline.studies.run_placement_study`.
    axes : matplotlib.axes.Axes, optional
        Where to draw.

    Returns
    -------
    matplotlib.figure.Figure
        The body outline in its frame (x, y [m], the free stream from -x at
        alpha = 0) with one marker set per layout, each labelled with its
        polar angles [deg] and, with a Monte Carlo, its mean Ē [%].
    """
    fig, ax = panels(axes, 1, 1, figsize=(8.0, 3.8), layout="constrained")
    ax = np.ravel(ax)[0] if isinstance(ax, np.ndarray) else ax
    body = study.body
    z = body.outline()
    draw_body(ax, body)
    mc = study.monte_carlo
    ebar = {} if mc is None else {lab: float(e.mean()) for lab, e in zip(mc.labels, mc.ebar)}
    layouts = [("scenario layout", study.candidates[0].angles_deg, study.candidates[0].label)]
    layouts += [(f"optimiser ({name}, {study.scenario.placement.criterion})", opt.angles_deg, None) for name, opt in study.optima.items()]
    if ebar:
        best = min(study.candidates, key=lambda c: ebar.get(c.label, np.inf))
        layouts.append(("lowest Monte Carlo Ē", best.angles_deg, best.label))
    markers, size = ["o", "s", "D", "*"], [70, 55, 45, 120]
    span = np.ptp(z.real)
    for k, (name, angles, label) in enumerate(layouts):
        p = body.surface_point(np.radians(np.asarray(angles, dtype=float)))
        text = f"{name}: {', '.join(f'{a:g}' for a in angles)} deg"
        if label in ebar:
            text += f", Ē {ebar[label]:.2f} %"
        ax.scatter(p.real, p.imag, s=size[k % 4], marker=markers[k % 4], zorder=3 + k, label=text,
                   facecolors="none" if k == 0 else None, edgecolors="k" if k == 0 else None)
    ax.annotate("", xy=(z.real.min() - 0.02 * span, 0.0), xytext=(z.real.min() - 0.2 * span, 0.0),
                arrowprops={"arrowstyle": "->", "color": "0.4"})
    ax.text(z.real.min() - 0.2 * span, 0.02 * span, "flow at alpha = 0", color="0.4", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlim(z.real.min() - 0.25 * span, z.real.max() + 0.05 * span)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"{study.scenario.name}: sensor layouts on the body")
    (fig.legend if axes is None else ax.legend)(loc="outside lower center" if axes is None else "best", fontsize=8, frameon=False)
    return fig
