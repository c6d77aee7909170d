"""The study commands: pod, estimate, control, mapping, cp, place-sensors, reproduce (each calls one ``run_*`` and writes its results)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import List, Optional

import numpy as np
import typer

from ..errors import ConfigError
from ..io.files import atomic_write, write_text
from .app import (
    CONTOUR_HELP, SCENARIO_HELP, SET_HELP, _emit, _friendly, _json_default, _prepare_out, _progress, _save_fig,
    _write_scenario, app,
)

__all__ = []


@app.command()
@_friendly
def pod(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures and results."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """POD of the snapshot library: Ē and energy against the number of modes (Table 3.1, Fig. 3.1)."""
    from ..io.netcdf import save_snapshots
    from ..offline import load_scenario
    from ..studies import run_pod_study
    from ..studies.thesis import TABLE_3_1

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_pod_study(sc)
    other = run_pod_study(sc, "speed" if study.formulation == "components" else "components")
    summary = study.summary(other)
    if out is not None:
        from .. import viz as plotting

        _write_scenario(out, sc)
        save_snapshots(study.snapshots, out / "snapshots.nc")
        for st in (study, other):
            _save_fig(plotting.plot_pod_error_maps(st), out / f"pod_error_maps_{st.formulation}.png")
            _save_fig(plotting.plot_modes(st), out / f"pod_modes_{st.formulation}.png")
        _save_fig(plotting.plot_pod_convergence([study, other]), out / "pod_convergence.png")
    lines = [f"POD of {study.snapshots.n_snapshots} snapshots, {study.snapshots.n_points} fluid points ({sc.name})"]
    lines.append(f"{'modes':>5} | {study.formulation + ' Ē [%]':>16} | {other.formulation + ' Ē [%]':>16} | thesis [%]")
    thesis = {k: f"{v:.2f}" for k, v in TABLE_3_1.items()}
    def cell(values, i):
        return f"{values[i]:>16.4g}" if i < len(values) else f"{'(no energy)':>16}"

    for i in range(max(study.n_modes.size, other.n_modes.size)):
        lines.append(f"{i + 1:>5} | {cell(study.ebar_mean, i)} | {cell(other.ebar_mean, i)} | {thesis.get(i + 1, '')}")
    _emit(summary, as_json, out, lines)


@app.command()
@_friendly
def estimate(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures and results."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Chapter-4 study: the robot rotates in a uniform flow; the filter estimates the field (Tables 4.1/4.2)."""
    from ..io.results import estimation_dataset
    from ..offline import load_scenario
    from ..studies import run_estimation_study

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_estimation_study(sc, progress=_progress("filtering"))
    run = study.run
    summary = study.summary()
    upd_ms = summary["update_ms"]
    if out is not None:
        from .. import viz as plotting

        _write_scenario(out, sc)
        atomic_write(out / "estimate.nc", lambda p: estimation_dataset(study).to_netcdf(p, engine="h5netcdf"))
        _save_fig(plotting.plot_estimated_fields(study), out / "fields.png")
        _save_fig(plotting.plot_estimation_timeseries(study), out / "timeseries.png")
        _save_fig(plotting.plot_alpha_tracking(study), out / "alpha_tracking.png")
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD, {sc.pod.n_modes} modes, {study.model.layout.n_sensors} sensors, "
        f"{run.times.size} samples at {sc.motion.sample_rate_hz:g} Hz",
        f"{'t [s]':>6} | {'alpha [deg]':>11} | {'Ē [%]':>7}",
    ]
    for t in (0.0, 0.5, 1.0, 1.25, 2.5, 3.0, 3.75, 5.0):
        k = int(np.argmin(np.abs(run.times - t)))
        if abs(run.times[k] - t) < 1e-9:
            lines.append(f"{t:>6.2f} | {np.degrees(run.alpha_true[k]):>11.2f} | {run.ebar[k]:>7.2f}")
    med = run.median_ebar(1.0)
    med_text = f"{med:.2f} %" if med is not None else "n/a (run shorter than 1 s)"
    lines.append(f"median Ē over t >= 1 s: {med_text}; median filter update {upd_ms:.2f} ms")
    rmse = run.alpha_rmse(1.0)
    if rmse is not None:
        lines.append(f"alpha RMSE over t >= 1 s ({sc.mapping.kind} mapping): {np.degrees(rmse):.3f} deg")
    if out is not None:
        lines.append(f"wrote figures and results to {out}")
    _emit(summary, as_json, out, lines)


@app.command()
@_friendly
def control(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures and results."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Chapter-5 study: PID regulation of the angle of attack with flow-estimation feedback (Fig. 5.5)."""
    from ..io.results import control_dataset
    from ..offline import load_scenario
    from ..studies import run_control_study

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_control_study(sc, progress=_progress("closed loop"))
    run = study.run
    c = sc.control
    summary = study.summary()
    worst = run.max_abs_error_after(c.settle_after_s)
    settle, upd_ms = summary["settling_time_s"], summary["update_ms"]
    if out is not None:
        from .. import viz as plotting

        _write_scenario(out, sc)
        atomic_write(out / "control.nc", lambda p: control_dataset(study).to_netcdf(p, engine="h5netcdf"))
        _save_fig(plotting.plot_closed_loop(study), out / "closed_loop.png")
    lines = [
        f"{sc.name}: closed loop from {c.alpha0_deg:g} deg to {c.alpha_desired_deg:g} deg, {sc.pod.formulation} POD, "
        f"{sc.pod.n_modes} modes, J = {c.inertia_kg_m2:.4g} kg m^2, PID ({c.kp:g}, {c.ki:g}, {c.kd:g}), "
        f"largest pole magnitude {study.pole_radius:.4f}",
        f"{'t [s]':>6} | {'alpha true [deg]':>16} | {'alpha est [deg]':>15} | {'torque [mN m]':>13}",
    ]
    for t in (0.0, 1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0):
        k = int(np.argmin(np.abs(run.times - t)))
        if abs(run.times[k] - t) < 1e-9:
            lines.append(
                f"{t:>6.1f} | {np.degrees(run.alpha_true[k]):>16.3f} | {np.degrees(run.alpha_est[k]):>15.3f} | {run.torque[k] * 1e3:>13.3f}"
            )
    if worst is not None:
        lines.append(f"max |alpha - alpha_des| for t >= {c.settle_after_s:g} s: {np.degrees(worst):.3f} deg (tolerance {c.tolerance_deg:g} deg)")
    settle_text = f"{settle:.2f} s" if settle is not None else "never"
    lines.append(f"settled within {c.tolerance_deg:g} deg from t = {settle_text}; median step {upd_ms:.2f} ms")
    if out is not None:
        lines.append(f"wrote figures and results to {out}")
    _emit(summary, as_json, out, lines)


@app.command()
@_friendly
def mapping(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures, results and the trained mapping."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Section 3.2: coefficient -> (alpha, Q) networks of each size in mapping.compare_hidden vs the interpolation baseline."""
    from ..io.netcdf import save_mapping
    from ..offline import load_scenario
    from ..studies import run_mapping_study

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    comp = run_mapping_study(sc, progress=_progress("training"))
    summary = comp.summary()
    if out is not None:
        from .. import viz as plotting

        _write_scenario(out, sc)
        _save_fig(plotting.plot_mapping_comparison(comp), out / "mapping.png")
        save_mapping(comp.mapping, out / "mapping.nc", pod=comp.pod)
    lines = [
        f"{sc.name}: {comp.formulation} POD, {comp.n_modes} coefficients -> (alpha, Q); RMS errors "
        f"(validation: held-out library samples; off-library: {comp.n_off_library} random flow conditions)",
        f"{'mapping':>14} | {'val alpha [deg]':>15} | {'val Q [m/s]':>11} | {'off alpha [deg]':>15} | {'off Q [m/s]':>11}",
    ]
    for name, err in comp.errors.items():
        v, o = err["validation"], err["off_library"]
        lines.append(f"{name:>14} | {v['alpha_deg']:>15.3g} | {v['speed_m_s']:>11.3g} | {o['alpha_deg']:>15.3g} | {o['speed_m_s']:>11.3g}")
    if out is not None:
        lines.append(f"wrote figures, results and mapping.nc ({sc.mapping.kind}) to {out}")
    _emit(summary, as_json, out, lines)


@app.command()
@_friendly
def cp(
    contour: str = typer.Argument(..., help=CONTOUR_HELP),
    alpha: float = typer.Option(0.0, "--alpha", help="Angle of attack [deg], counter-clockwise."),
    panels: int = typer.Option(200, "--panels", help="Number of panels."),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for cp.png and summary.json."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Inviscid surface pressure coefficient and lift of any 2-D contour (panel method)."""
    from ..bodies import load_contour, panel_body

    if not np.isfinite(alpha):
        raise ConfigError(f"--alpha must be a finite angle in degrees, got {alpha!r}")
    shape = load_contour(contour).normalized()
    out = _prepare_out(out)
    for fix in shape.fixes:
        typer.echo(f"note: {shape.name}: {fix}", err=True)
    body = panel_body(shape, panels)
    sol = body.solve(np.radians(alpha))
    summary = sol.summary(shape.name, body.kutta, alpha)
    if out is not None:
        from .. import viz as plotting

        _save_fig(plotting.plot_cp(sol, shape.name), out / "cp.png")
    lines = [
        f"{shape.name}: {body.n_panels} panels, alpha = {alpha:g} deg, cl = {sol.cl:.4f} (Kutta-Joukowski), "
        f"{sol.cl_pressure:.4f} (pressure)",
        f"{'x/c':>9} {'y/c':>9} {'cp':>9}",
    ]
    lines += [f"{x:9.5f} {y:9.5f} {c:9.4f}" for x, y, c in zip(sol.z.real, sol.z.imag, sol.cp)]
    if out is not None:
        lines.append(f"wrote cp.png and summary.json to {out}")
    _emit(summary, as_json, out, lines)


@app.command("place-sensors")
@_friendly
def place_sensors(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures and results."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Sensor placement by empirical observability (thesis sec. 3.3), checked by Monte Carlo estimation."""
    from ..io.results import placement_dataset
    from ..offline import load_scenario
    from ..studies import run_placement_study
    from ..studies.thesis import FIG_3_4_OPTIMA_DEG as THESIS_OPTIMA_DEG

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_placement_study(sc, progress=_progress("monte carlo runs"))
    summary = study.summary()
    if out is not None:
        from .. import viz as plotting

        _write_scenario(out, sc)
        atomic_write(out / "placement.nc", lambda p: placement_dataset(study).to_netcdf(p, engine="h5netcdf"))
        marks = dict(THESIS_OPTIMA_DEG)
        _save_fig(plotting.plot_placement_maps({"nominal": study.sweeps["nominal"]}, ["I1", "I2", "I3"], marks,
                                               "thesis indices at the nominal point (Fig. 3.4)"), out / "placement_thesis_nominal.png")
        envelope = {k: v for k, v in study.sweeps.items() if k != "nominal"}
        _save_fig(plotting.plot_placement_maps(envelope, ["I1", "I2", "I3", "Ic"], marks, "thesis indices over the library's flow conditions"),
                  out / "placement_thesis_envelope.png")
        _save_fig(plotting.plot_placement_maps(study.sweeps, ["neg_log_min_eig", "log_cond", "log_trace_inv"]), out / "placement_output.png")
        if study.monte_carlo is not None:
            _save_fig(plotting.plot_placement_errors(study, ["nominal:I1", "envelope_W:Ic", "nominal:log_trace_inv", "envelope_mean:log_trace_inv"]),
                      out / "placement_monte_carlo.png")
    p = sc.placement
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD, {sc.pod.n_modes} modes; nominal Q = {p.nominal_speed_m_s:g} m/s, "
        f"alpha = {p.nominal_alpha_deg:g} deg; {summary['n_placements']} symmetric placements, gamma in "
        f"[{p.gamma_min_deg:g}, {p.gamma_max_deg:g}] deg every {p.angle_step_deg:g} deg, separation >= {p.min_separation_deg:g} deg",
        "best gamma_1 / gamma_2 [deg] by index: " + " | ".join(f"{k:>13}" for k in study.sweeps) + " | thesis",
    ]

    def pair(e):
        return f"{e[0]:g} / {e[1]:g}" if e is not None else "(infinite)"

    for key in study.sweeps["nominal"].maps:
        thesis = THESIS_OPTIMA_DEG.get(key)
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
    if out is not None:
        lines.append(f"wrote figures and results to {out}")
    _emit(summary, as_json, out, lines)


@app.command()
@_friendly
def reproduce(
    out: Path = typer.Option(..., "--out", help="Directory for report.html, results.json and the netCDF results."),
    quick: bool = typer.Option(False, "--quick", help="Reduced grids and durations (a smoke test, well under a minute)."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as JSON on stdout."),
):
    """Every study of the thesis end to end: a self-contained HTML report with the thesis' values beside ours."""
    import time

    from ..viz.reproduce import run_reproduction

    out = _prepare_out(out)
    start = time.perf_counter()

    def progress(k, n, title):
        if k < n:
            typer.echo(f"[{k + 1}/{n}] {title} (t = {time.perf_counter() - start:.0f} s)", err=True)

    rep = run_reproduction(quick=quick, progress=progress)
    for name, ds in rep.datasets.items():
        atomic_write(out / f"{name}.nc", lambda p, ds=ds: ds.to_netcdf(p, engine="h5netcdf"))
    write_text(out / "report.html", rep.report.html())
    text = json.dumps(rep.results, default=_json_default)
    write_text(out / "results.json", text + "\n")
    if as_json:
        typer.echo(text)
    else:
        typer.echo(f"wrote {out / 'report.html'} ({len(rep.report.sections)} sections, {time.perf_counter() - start:.0f} s), results.json and "
                   f"{len(rep.datasets)} netCDF files to {out}")
