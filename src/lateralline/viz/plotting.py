"""Figures, as free functions over result objects (no numerical class plots itself).

Every function returns a :class:`matplotlib.figure.Figure`; axes carry units,
colour maps carry a colour bar, and the body (with its sensors) is drawn in.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "draw_body",
    "plot_pod_error_maps",
    "plot_pod_convergence",
    "plot_modes",
    "plot_estimated_fields",
    "plot_estimation_timeseries",
    "plot_alpha_tracking",
    "plot_closed_loop",
    "plot_mapping_comparison",
    "plot_cp",
    "plot_placement_maps",
    "plot_placement_errors",
]


def _plt():
    import matplotlib

    if matplotlib.get_backend().lower() not in ("agg", "pdf", "svg") and not _interactive():
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _interactive():
    import os

    return bool(os.environ.get("DISPLAY"))


def draw_body(ax, body, layout=None):
    """Fill the body outline and mark the sensors (white dots) on ``ax``.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        Axes to draw on; its aspect is set equal and x, y are labelled [m].
    body : ConformalBody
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


def plot_pod_error_maps(study, snapshot_index=None, counts=(1, 2, 3, 4)):
    """Fig. 3.1: ``|Û - U|`` of the speed for one library snapshot and several mode counts.

    Parameters
    ----------
    study : PodStudy
    snapshot_index : int, optional
        Library snapshot to show; default: the one closest to Q = 0.3 m/s, alpha = 10 deg.
    counts : sequence of int
    """
    plt = _plt()
    snaps, pod = study.snapshots, study.pod
    if snapshot_index is None:
        snapshot_index = int(np.argmin(np.abs(snaps.speed - 0.3) / 0.3 + np.abs(snaps.alpha - np.radians(10.0))))
    counts = [k for k in counts if k <= pod.n_available]
    vec = pod.field_vectors(snaps.u[snapshot_index], snaps.v[snapshot_index])
    true = snaps.speed_field[snapshot_index]
    recons = [pod.reconstruct_speed(pod.transform(vec, k)) for k in counts]
    errs = [np.abs(r - true) for r in recons]
    vmax = max(float(np.max(e)) for e in errs) or 1.0
    ncol = 2 if len(counts) > 1 else 1
    nrow = int(np.ceil(len(counts) / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 2.9 * nrow), squeeze=False, constrained_layout=True)
    from .pod import percent_error

    for ax, k, e, r in zip(axes.flat, counts, errs, recons):
        m = _image(ax, snaps, e, cmap="magma", vmin=0, vmax=vmax)
        draw_body(ax, study.body, study.layout)
        eb = percent_error(true, r)
        ax.set_title(f"{k} mode{'s' if k > 1 else ''}: Ē = {eb:.2f} %")
    for ax in list(axes.flat)[len(counts):]:
        ax.axis("off")
    fig.colorbar(m, ax=axes, label="|Û − U| speed error [m/s]")
    fig.suptitle(
        f"POD error, {study.formulation} formulation, Q = {snaps.speed[snapshot_index]:.2f} m/s, "
        f"α = {np.degrees(snaps.alpha[snapshot_index]):.0f}°"
    )
    return fig


def plot_pod_convergence(studies):
    """Table 3.1 as a figure: mean Ē and energy fraction against the mode count.

    Parameters
    ----------
    studies : sequence of PodStudy
        One per formulation.
    """
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 3.6), constrained_layout=True)
    for st in studies:
        a1.semilogy(st.n_modes, np.maximum(st.ebar_mean, 1e-14), "o-", label=st.formulation)
        a2.semilogy(st.n_modes, np.maximum(st.energy_fraction, 1e-32), "o-", label=st.formulation)
    a1.semilogy([1, 2, 3, 4], [2.57, 0.18, 0.16, 0.07], "k^--", label="thesis Table 3.1")
    a1.set_xlabel("number of POD modes")
    a1.set_ylabel("mean Ē over the library [%]")
    a2.set_xlabel("mode index")
    a2.set_ylabel("energy fraction σ²/Σσ² [-]")
    for a in (a1, a2):
        a.grid(True, which="both", alpha=0.3)
        a.legend()
    return fig


def plot_modes(study, count=4):
    """Fig. 5.2: the leading POD modes as speed-like fields (``components``: magnitude of (u, v) mode).

    Parameters
    ----------
    study : PodStudy
        Supplies the fitted POD, the field grid, the body and the sensors.
    count : int
        Number of leading modes to show (capped by the modes available).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    snaps, pod = study.snapshots, study.pod
    count = min(count, pod.n_available)
    ncol = 2
    nrow = int(np.ceil(count / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(10.4, 2.9 * nrow), squeeze=False, constrained_layout=True)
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


def plot_estimated_fields(study, times=None):
    """Figs. 4.2 / 4.3: true (left) and estimated (right) speed fields at several instants.

    Parameters
    ----------
    study : EstimationStudy
    times : sequence of float, optional
        Instants to show [s], each matched to the nearest sample; instants
        after the end of the run are skipped.  Default: 0, 1.25, 2.5, 3.75
        and 5 s.

    Returns
    -------
    matplotlib.figure.Figure
        One row per instant: the true speed field and the POD reconstruction
        of the MAP estimate [m/s].
    """
    plt = _plt()
    run, snaps, pod = study.run, study.snapshots, study.pod
    if times is None:
        times = [0.0, 1.25, 2.5, 3.75, 5.0]
    idx = [int(np.argmin(np.abs(run.times - t))) for t in times if t <= run.times[-1] + 1e-9]
    from .study import TrueFlow

    flow = TrueFlow(study.body, snaps.points(), study.layout.theta, study.scenario.body.circulation_m2_s if not study.body.kutta else 0.0)
    pairs = []
    for k in idx:
        u, v = flow.field(run.speed_true[k], run.alpha_true[k])
        pairs.append((np.hypot(u, v), pod.reconstruct_speed(run.coeff_map[k])))
    vmax = max(float(np.max(p[0])) for p in pairs)
    fig, axes = plt.subplots(len(idx), 2, figsize=(9.5, 2.3 * len(idx) + 0.6), squeeze=False, constrained_layout=True)
    for row, (k, (true, est)) in enumerate(zip(idx, pairs)):
        for col, (vals, what) in enumerate(((true, "true"), (est, "estimated"))):
            ax = axes[row, col]
            m = _image(ax, snaps, vals, cmap="viridis", vmin=0, vmax=vmax)
            draw_body(ax, study.body, study.layout)
            title = f"t = {run.times[k]:.2f} s, α = {np.degrees(run.alpha_true[k]):+.2f}°: {what}"
            if col == 1:
                title += f" (Ē = {run.ebar[k]:.2f} %)"
            ax.set_title(title, fontsize=9)
    fig.colorbar(m, ax=axes, label="speed |u| [m/s]", shrink=0.6)
    return fig


def plot_estimation_timeseries(study):
    """Ē(t), the true angle of attack, and true vs estimated coefficients with 2σ bands."""
    plt = _plt()
    run = study.run
    o = run.coeff_map.shape[1]
    fig, axes = plt.subplots(2 + o, 1, figsize=(8, 2.0 * (2 + o)), sharex=True, constrained_layout=True)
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


def plot_alpha_tracking(study):
    """Fig. 5.4 equivalent: true and estimated angle of attack over time, over the posterior density of alpha.

    Parameters
    ----------
    study : EstimationStudy
        A run made with a mapping (``run.alpha_est`` and ``run.alpha_density`` set).

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    run = study.run
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True, constrained_layout=True, height_ratios=[3, 1.3])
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


def plot_closed_loop(study):
    """Fig. 5.5 equivalent (alpha with its posterior density) and the controller torque.

    Parameters
    ----------
    study : ControlStudy

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    run = study.run
    sc = study.scenario.control
    fig, axes = plt.subplots(2, 1, figsize=(8, 6), sharex=True, constrained_layout=True, height_ratios=[3, 1.5])
    ax = _alpha_panel(fig, axes[0], run, "estimated α (fed back)")
    tol = sc.tolerance_deg
    des = np.degrees(run.alpha_desired)
    for sign in (-1, 1):
        ax.axhline(des + sign * tol, color="w", lw=0.7, ls="--")
    ax.axvline(sc.settle_after_s, color="w", lw=0.7, ls=":")
    worst = run.max_abs_error_after(sc.settle_after_s)
    worst_text = f"max |α − α_des| after {sc.settle_after_s:g} s: {np.degrees(worst):.2f}°" if worst is not None else ""
    ax.set_title(
        f"{study.scenario.name}: closed loop from {sc.alpha0_deg:g}°, {study.pod.formulation} POD, "
        f"{run.coeff_map.shape[1]} modes; {worst_text} (dashed: ±{tol:g}°)", fontsize=9,
    )
    ax.legend(fontsize=8, loc="upper right")
    axes[1].step(run.times, run.torque * 1e3, where="post", color="k", lw=0.8)
    axes[1].set_ylabel("control torque T_c [mN·m]")
    axes[1].set_xlabel("time t [s]")
    for a in axes:
        a.grid(True, alpha=0.3)
    return fig


def plot_mapping_comparison(comparison):
    """Off-library and validation RMS errors of alpha and Q for each network size and the interpolation baseline.

    Parameters
    ----------
    comparison : MappingComparison

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    names = list(comparison.errors)
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.5), constrained_layout=True)
    x = np.arange(len(names))
    for ax, key, label in ((axes[0], "alpha_deg", "α RMS error [deg]"), (axes[1], "speed_m_s", "Q RMS error [m/s]")):
        for off, split in ((-0.2, "validation"), (0.2, "off_library")):
            vals = [comparison.errors[n].get(split, {}).get(key, np.nan) for n in names]
            ax.bar(x + off, np.maximum(vals, 1e-12), width=0.4, label=split.replace("_", "-"))
        ax.set_yscale("log")
        ax.set_xticks(x, names, rotation=30, fontsize=8)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"coefficient → (α, Q) mapping, {comparison.formulation} POD, {comparison.n_modes} modes", fontsize=10)
    return fig


def plot_cp(solution, name=""):
    """Surface pressure coefficient against x/c, suction up (the Cp axis is inverted), with the contour below.

    Parameters
    ----------
    solution : PanelSolution
        A panel-method solution whose nodes are chord-normalised (x/c from 0 to 1).
    name : str
        Body name for the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(7, 5.2), sharex=True, height_ratios=[3, 1], constrained_layout=True)
    z, cp = solution.z, solution.cp
    half = int(np.argmin(z.real))
    a1.plot(z.real[: half + 1], cp[: half + 1], "-", color="C3", label="upper side (trailing edge to head)")
    a1.plot(z.real[half:], cp[half:], "-", color="C0", label="lower side")
    a1.invert_yaxis()
    a1.set_ylabel("pressure coefficient Cp [-] (axis inverted: suction up)")
    a1.axhline(0.0, color="0.6", lw=0.6)
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title(f"{name}: α = {np.degrees(solution.alpha):.3g}°, cl = {solution.cl:.4f}, {z.size - 1} panels")
    a2.fill(z.real, z.imag, color="0.35")
    a2.set_aspect("equal")
    a2.set_xlabel("x/c [-]")
    a2.set_ylabel("y/c [-]")
    return fig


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


def plot_placement_maps(sweeps, names, marks=None, title=None):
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

    Returns
    -------
    matplotlib.figure.Figure
        Separation-violating placements are blank; a panel whose index is
        infinite everywhere says so.
    """
    plt = _plt()
    rows = list(sweeps.items())
    fig, axes = plt.subplots(len(rows), len(names), figsize=(4.3 * len(names), 3.7 * len(rows) + 0.4), squeeze=False)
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


def plot_placement_errors(study, names):
    """Estimation error of each candidate placement against its index, one panel per index.

    Parameters
    ----------
    study : PlacementStudy
        With a Monte Carlo table.
    names : sequence of str
        Candidate index keys (e.g. ``"envelope:Ic"``).

    Returns
    -------
    matplotlib.figure.Figure
        Top row: mean Ē over the seeds (bars: standard deviation) [%]; bottom
        row: RMS alpha error [deg] if available; Spearman rho in the titles.
    """
    plt = _plt()
    mc = study.monte_carlo
    have_alpha = np.isfinite(mc.alpha_rmse_deg).any()
    nrow = 2 if have_alpha else 1
    fig, axes = plt.subplots(nrow, len(names), figsize=(3.8 * len(names), 3.3 * nrow + 0.4), squeeze=False)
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
