"""What the study commands print without ``--json``: a few lines of text per study (presentation only)."""

from __future__ import annotations

import numpy as np

from ..studies.thesis import FIG_3_4_OPTIMA_DEG, TABLE_3_1
from .app import _at_times

__all__ = ["pod_lines", "estimate_lines", "control_lines", "mapping_lines", "cp_lines", "placement_lines", "viscous_placement_lines"]


def pod_lines(study, other):
    """Ē of both formulations against the thesis' Table 3.1.

    Parameters
    ----------
    study, other : PodStudy
        The scenario's formulation and the other one.

    Returns
    -------
    list of str
    """
    snaps = study.snapshots
    lines = [f"POD of {snaps.n_snapshots} snapshots, {snaps.n_points} fluid points ({study.scenario.name})"]
    lines.append(f"{'modes':>5} | {study.formulation + ' Ē [%]':>16} | {other.formulation + ' Ē [%]':>16} | thesis [%]")
    thesis = {k: f"{v:.2f}" for k, v in TABLE_3_1.items()}

    def cell(values, i):
        return f"{values[i]:>16.4g}" if i < len(values) else f"{'(no energy)':>16}"

    for i in range(max(study.n_modes.size, other.n_modes.size)):
        lines.append(f"{i + 1:>5} | {cell(study.ebar_mean, i)} | {cell(other.ebar_mean, i)} | {thesis.get(i + 1, '')}")
    return lines


def estimate_lines(study):
    """Ē at the thesis' instants, median Ē, filter latency and alpha RMSE.

    Parameters
    ----------
    study : EstimationStudy
        The chapter-4 run.

    Returns
    -------
    list of str
    """
    sc, run = study.scenario, study.run
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD, {sc.pod.n_modes} modes, {study.model.layout.n_sensors} sensors, "
        f"{run.times.size} samples at {sc.motion.sample_rate_hz:g} Hz",
        f"{'t [s]':>6} | {'alpha [deg]':>11} | {'Ē [%]':>7}",
    ]
    for t, k in _at_times(run.times, (0.0, 0.5, 1.0, 1.25, 2.5, 3.0, 3.75, 5.0)):
        lines.append(f"{t:>6.2f} | {np.degrees(run.alpha_true[k]):>11.2f} | {run.ebar[k]:>7.2f}")
    med = run.median_ebar(1.0)
    med_text = f"{med:.2f} %" if med is not None else "n/a (run shorter than 1 s)"
    lines.append(f"median Ē over t >= 1 s: {med_text}; median filter update {np.median(run.update_seconds) * 1e3:.2f} ms")
    rmse = run.alpha_rmse(1.0)
    if rmse is not None:
        lines.append(f"alpha RMSE over t >= 1 s ({sc.mapping.kind} mapping): {np.degrees(rmse):.3f} deg")
    return lines


def control_lines(study):
    """The closed loop's alpha and torque over time, its worst error after settling and its settling time.

    Parameters
    ----------
    study : ControlStudy
        The chapter-5 run.

    Returns
    -------
    list of str
    """
    sc, run, c = study.scenario, study.run, study.scenario.control
    lines = [
        f"{sc.name}: closed loop from {c.alpha0_deg:g} deg to {c.alpha_desired_deg:g} deg, {sc.pod.formulation} POD, "
        f"{sc.pod.n_modes} modes, J = {c.inertia_kg_m2:.4g} kg m^2, PID ({c.kp:g}, {c.ki:g}, {c.kd:g}), "
        f"largest pole magnitude {study.pole_radius:.4f}",
        f"{'t [s]':>6} | {'alpha true [deg]':>16} | {'alpha est [deg]':>15} | {'torque [mN m]':>13}",
    ]
    for t, k in _at_times(run.times, (0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0)):
        lines.append(
            f"{t:>6.1f} | {np.degrees(run.alpha_true[k]):>16.3f} | {np.degrees(run.alpha_est[k]):>15.3f} | {run.torque[k] * 1e3:>13.3f}"
        )
    worst = run.max_abs_error_after(c.settle_after_s)
    if worst is not None:
        lines.append(f"max |alpha - alpha_des| for t >= {c.settle_after_s:g} s: {np.degrees(worst):.3f} deg (tolerance {c.tolerance_deg:g} deg)")
    settle = run.settling_time(np.radians(c.tolerance_deg))
    settle_text = f"{settle:.2f} s" if settle is not None else "never"
    lines.append(f"settled within {c.tolerance_deg:g} deg from t = {settle_text}; median step {np.median(run.update_seconds) * 1e3:.2f} ms")
    return lines


def mapping_lines(comp):
    """Validation and off-library RMS errors of every mapping.

    Parameters
    ----------
    comp : MappingComparison
        The comparison.

    Returns
    -------
    list of str
    """
    lines = [
        f"{comp.scenario.name}: {comp.formulation} POD, {comp.n_modes} coefficients -> (alpha, Q); RMS errors "
        f"(validation: held-out library samples; off-library: {comp.n_off_library} random flow conditions)",
        f"{'mapping':>14} | {'val alpha [deg]':>15} | {'val Q [m/s]':>11} | {'off alpha [deg]':>15} | {'off Q [m/s]':>11}",
    ]
    for name, err in comp.errors.items():
        v, o = err["validation"], err["off_library"]
        lines.append(f"{name:>14} | {v['alpha_deg']:>15.3g} | {v['speed_m_s']:>11.3g} | {o['alpha_deg']:>15.3g} | {o['speed_m_s']:>11.3g}")
    return lines


def cp_lines(name, body, sol, alpha_deg):
    """The lift coefficients and Cp at every panel node.

    Parameters
    ----------
    name : str
        The contour's name.
    body : PanelBody
        The panel body.
    sol : PanelSolution
        Its solution at ``alpha_deg``.
    alpha_deg : float
        Angle of attack [deg].

    Returns
    -------
    list of str
    """
    lines = [
        f"{name}: {body.n_panels} panels, alpha = {alpha_deg:g} deg, cl = {sol.cl:.4f} (Kutta-Joukowski), "
        f"{sol.cl_pressure:.4f} (pressure)",
        f"{'x/c':>9} {'y/c':>9} {'cp':>9}",
    ]
    return lines + [f"{x:9.5f} {y:9.5f} {c:9.4f}" for x, y, c in zip(sol.z.real, sol.z.imag, sol.cp)]


def placement_lines(study):
    """Best angles by every index beside the thesis', the optimiser, the Monte Carlo table and the rank correlations.

    Parameters
    ----------
    study : PlacementStudy
        The placement study.

    Returns
    -------
    list of str
    """
    sc, p = study.scenario, study.scenario.placement
    n_placements = int(study.sweeps["nominal"].feasible.sum())
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD, {sc.pod.n_modes} modes; nominal Q = {p.nominal_speed_m_s:g} m/s, "
        f"alpha = {p.nominal_alpha_deg:g} deg; {n_placements} symmetric placements, gamma in "
        f"[{p.gamma_min_deg:g}, {p.gamma_max_deg:g}] deg every {p.angle_step_deg:g} deg, separation >= {p.min_separation_deg:g} deg",
        "best gamma_1 / gamma_2 [deg] by index: " + " | ".join(f"{k:>13}" for k in study.sweeps) + " | thesis",
    ]

    def pair(e):
        return f"{e[0]:g} / {e[1]:g}" if e is not None else "(infinite)"

    for key in study.sweeps["nominal"].maps:
        thesis = FIG_3_4_OPTIMA_DEG.get(key)
        lines.append(f"{key:>38} | " + " | ".join(f"{pair(sw.best[key]):>13}" for sw in study.sweeps.values()) + " | "
                     + (f"{thesis[0]:g} / {thesis[1]:g}" if thesis else ""))
    for name, opt in study.optima.items():
        lines.append(f"optimiser ({name}, {p.criterion}, {opt.method}): {', '.join(f'{a:g}' for a in opt.angles_deg)} deg")
    mc = study.monte_carlo
    if mc is not None:
        lines.append(f"Monte Carlo, {mc.seeds.size} seeds: mean ± sd of median Ē [%] and RMS alpha error [deg]")
        for lab, c, e, a in zip(mc.labels, study.candidates, mc.ebar, mc.alpha_rmse_deg):
            sd = e.std(ddof=1) if e.size > 1 else 0.0
            asd = a.std(ddof=1) if a.size > 1 else 0.0
            lines.append(f"  {', '.join(f'{x:g}' for x in c.angles_deg):>24} | {e.mean():7.2f} ± {sd:5.2f} | {a.mean():6.2f} ± {asd:5.2f} | {lab}")
        lines.append("Spearman rank correlation of index with mean Ē (positive: the index is useful)")
        for key, row in study.correlations.items():
            lines.append(f"  {key:>24}: rho = {row['ebar_rho']:+.2f} (p = {row['ebar_p']:.2g}), alpha rho = {row['alpha_rho']:+.2f}")
    return lines


def viscous_placement_lines(study):
    """Best symmetric angles in potential and viscous flow, the cost of swapping them, and the Monte Carlo table.

    Parameters
    ----------
    study : ViscousPlacementStudy
        From :func:`~lateralline.studies.placement_viscous.run_viscous_placement_study`.

    Returns
    -------
    list of str
    """
    st = study.settings

    def pair(b):
        return "(infinite)" if b is None else f"{b[0]:g} / {b[1]:g}"

    def pct(v):
        return "-" if v is None else f"{v:.1f} %"

    lines = [f"viscous library: {st['cases']} converged cases ({len(study.dropped)} left out), joint POD, {st['n_modes']} modes; "
             f"noise {st['sigma_pa']:g} Pa",
             "scoring | index | potential best | viscous best | potential best in viscous | viscous best in potential (percentiles)"]
    for r in study.comparison():
        lines.append(f"{r['scoring']} | {r['index']} | {pair(r['potential_best'])} | {pair(r['viscous_best'])} | "
                     f"{pct(r['potential_best_in_viscous'])} | {pct(r['viscous_best_in_potential'])}")
    lines.append("sensors [deg] | viscous held-out CFD Ebar [%] | viscous noise-only Ebar [%] | potential Ebar [%] | why")
    for r in study.summary()["monte_carlo"]:
        pot = f"{r['potential_ebar_mean']:.2f}" if "potential_ebar_mean" in r else "-"
        lines.append(f"{', '.join(f'{a:g}' for a in r['angles_deg'])} | {r['viscous_ebar_mean']:.2f} | {r['noise_only_ebar_mean']:.2f} | {pot} | {r['label']}")
    return lines
