"""Command-line interface: parse, load the scenario, call the API, write results.

Errors that lateralline raises on purpose are printed as one line on stderr
with exit status 2; nothing is written to ``--out`` unless the whole study
succeeded, and every file is written under a temporary name and renamed.
"""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path
from typing import List, Optional

import numpy as np
import typer

from .errors import ConfigError, LateralLineError, StreamError

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, help="POD-based flow sensing from body pressure sensors.")
config_app = typer.Typer(no_args_is_help=True, help="Inspect scenarios.")
app.add_typer(config_app, name="config")

SCENARIO_HELP = "'circle', 'joukowski', 'naca0012', 'fish' or a scenario TOML file."
CONTOUR_HELP = "Coordinate file (Selig, Lednicer or CSV x,y), NACA 4-digit code (NACA0012, naca2412), 'circle', 'joukowski' or 'fish'."
SET_HELP = "Override a scenario value, e.g. --set sensors.noise_fraction=0.05 (repeatable)."


def _friendly(func):
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except LateralLineError as exc:
            typer.echo(f"error: {exc}", err=True)
            raise typer.Exit(2) from None
        except OSError as exc:
            typer.echo(f"error: {exc.strerror or exc}: {exc.filename!r}" if exc.filename else f"error: {exc}", err=True)
            raise typer.Exit(2) from None

    return wrapper


def _progress(desc):
    from tqdm import tqdm

    bar = tqdm(desc=desc, unit="sample", disable=None, file=sys.stderr, leave=False)

    def update(k, n):
        if bar.total != n:
            bar.total = n
        bar.n = k
        bar.refresh()
        if k == n:
            bar.close()

    return update


def _write(path: Path, writer):
    tmp = path.with_name(path.name + ".part")
    writer(tmp)
    tmp.replace(path)


def _write_text(path: Path, text: str):
    _write(path, lambda p: p.write_text(text))


def _save_fig(fig, path: Path):
    import matplotlib.pyplot as plt

    _write(path, lambda p: fig.savefig(p, dpi=130, format="png"))
    plt.close(fig)


def _prepare_out(out: Optional[Path]):
    if out is None:
        return None
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {str(out)!r} exists and is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    return out


def _emit(summary, as_json: bool, out: Optional[Path], lines):
    text = json.dumps(summary, indent=None)
    if out is not None:
        _write_text(out / "summary.json", text + "\n")
    if as_json:
        typer.echo(text)
    else:
        for line in lines:
            typer.echo(line)


@app.command()
@_friendly
def pod(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures and results."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """POD of the snapshot library: Ē and energy against the number of modes (Table 3.1, Fig. 3.1)."""
    from .pipeline import run_pod_study
    from .scenario import load_scenario, scenario_to_toml

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_pod_study(sc)
    other = run_pod_study(sc, "speed" if study.formulation == "components" else "components")
    summary = {
        "scenario": sc.name,
        "formulation": study.formulation,
        "n_modes": study.n_modes.tolist(),
        "ebar_percent": study.ebar_mean.tolist(),
        "ebar_max_percent": study.ebar_max.tolist(),
        "energy_fraction": study.energy_fraction.tolist(),
        "other_formulation": {
            "formulation": other.formulation,
            "ebar_percent": other.ebar_mean.tolist(),
            "energy_fraction": other.energy_fraction.tolist(),
        },
        "n_snapshots": int(study.snapshots.n_snapshots),
        "n_fluid_points": int(study.snapshots.n_points),
        "field_grid_m": [sc.field.x_min_m, sc.field.x_max_m, sc.field.y_min_m, sc.field.y_max_m, sc.field.nx, sc.field.ny],
        "thesis_table_3_1_percent": [2.57, 0.18, 0.16, 0.07],
    }
    if out is not None:
        from . import plotting

        _write_text(out / "scenario.toml", scenario_to_toml(sc))
        study.snapshots.save(out / "snapshots.nc")  # already written atomically
        for st in (study, other):
            _save_fig(plotting.plot_pod_error_maps(st), out / f"pod_error_maps_{st.formulation}.png")
            _save_fig(plotting.plot_modes(st), out / f"pod_modes_{st.formulation}.png")
        _save_fig(plotting.plot_pod_convergence([study, other]), out / "pod_convergence.png")
    lines = [f"POD of {study.snapshots.n_snapshots} snapshots, {study.snapshots.n_points} fluid points ({sc.name})"]
    lines.append(f"{'modes':>5} | {study.formulation + ' Ē [%]':>16} | {other.formulation + ' Ē [%]':>16} | thesis [%]")
    from .reproduce import THESIS

    thesis = {k: f"{v:.2f}" for k, v in THESIS["table_3_1"].items()}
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
    from .pipeline import run_estimation_study
    from .results import estimation_dataset
    from .scenario import load_scenario, scenario_to_toml

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_estimation_study(sc, progress=_progress("filtering"))
    run = study.run
    upd_ms = float(np.median(run.update_seconds) * 1e3)
    summary = {
        "scenario": sc.name,
        "formulation": sc.pod.formulation,
        "n_modes": sc.pod.n_modes,
        "times_s": run.times.tolist(),
        "alpha_true_deg": np.degrees(run.alpha_true).tolist(),
        "ebar_percent": run.ebar.tolist(),
        "ebar_projection_percent": run.ebar_projection.tolist(),
        "coeff_map": run.coeff_map.tolist(),
        "coeff_true": run.coeff_true.tolist(),
        "median_ebar_after_1s_percent": run.median_ebar(1.0),
        "update_ms": upd_ms,
        "sensor_xy_m": [[float(z.real), float(z.imag)] for z in study.layout.z],
        "seed": sc.run.seed,
        "mapping": sc.mapping.kind,
        "alpha_est_deg": np.degrees(run.alpha_est).tolist(),
        "alpha_interval_deg": np.degrees(run.alpha_interval).tolist(),
        "speed_est": run.speed_est.tolist(),
        "speed_interval_m_s": run.speed_interval.tolist(),
        "alpha_rmse_after_1s_deg": _deg_or_none(run.alpha_rmse(1.0)),
    }
    if out is not None:
        from . import plotting

        _write_text(out / "scenario.toml", scenario_to_toml(sc))
        _write(out / "estimate.nc", lambda p: estimation_dataset(study).to_netcdf(p, engine="h5netcdf"))
        _save_fig(plotting.plot_estimated_fields(study), out / "fields.png")
        _save_fig(plotting.plot_estimation_timeseries(study), out / "timeseries.png")
        _save_fig(plotting.plot_alpha_tracking(study), out / "alpha_tracking.png")
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD, {sc.pod.n_modes} modes, {study.layout.n_sensors} sensors, "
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


def _deg_or_none(value):
    return None if value is None else float(np.degrees(value))


@app.command()
@_friendly
def control(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    out: Optional[Path] = typer.Option(None, "--out", help="Directory for figures and results."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Chapter-5 study: PID regulation of the angle of attack with flow-estimation feedback (Fig. 5.5)."""
    from .results import control_dataset
    from .scenario import load_scenario, scenario_to_toml
    from .studies import run_control_study

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_control_study(sc, progress=_progress("closed loop"))
    run = study.run
    c = sc.control
    worst = run.max_abs_error_after(c.settle_after_s)
    settle = run.settling_time(np.radians(c.tolerance_deg))
    upd_ms = float(np.median(run.update_seconds) * 1e3)
    summary = {
        "scenario": sc.name,
        "formulation": sc.pod.formulation,
        "n_modes": sc.pod.n_modes,
        "mapping": sc.mapping.kind,
        "inertia_kg_m2": c.inertia_kg_m2,
        "gains": {"kp": c.kp, "ki": c.ki, "kd": c.kd},
        "pole_radius": study.pole_radius,
        "times_s": run.times.tolist(),
        "alpha_true_deg": np.degrees(run.alpha_true).tolist(),
        "alpha_est_deg": np.degrees(run.alpha_est).tolist(),
        "alpha_interval_deg": np.degrees(run.alpha_interval).tolist(),
        "speed_est": run.speed_est.tolist(),
        "torque_n_m": run.torque.tolist(),
        "max_abs_alpha_error_after_deg": _deg_or_none(worst),
        "settle_after_s": c.settle_after_s,
        "settling_time_s": settle,
        "tolerance_deg": c.tolerance_deg,
        "within_tolerance": bool(worst is not None and np.degrees(worst) <= c.tolerance_deg),
        "update_ms": upd_ms,
        "seed": sc.run.seed,
    }
    if out is not None:
        from . import plotting

        _write_text(out / "scenario.toml", scenario_to_toml(sc))
        _write(out / "control.nc", lambda p: control_dataset(study).to_netcdf(p, engine="h5netcdf"))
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
    from .scenario import load_scenario, scenario_to_toml
    from .studies import run_mapping_study

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    comp = run_mapping_study(sc, progress=_progress("training"))
    summary = {
        "scenario": sc.name, "formulation": comp.formulation, "n_modes": comp.n_modes,
        "errors": comp.errors, "epochs": comp.epochs, "n_off_library": comp.n_off_library,
    }
    if out is not None:
        from . import plotting

        _write_text(out / "scenario.toml", scenario_to_toml(sc))
        _save_fig(plotting.plot_mapping_comparison(comp), out / "mapping.png")
        comp.mapping.save(out / "mapping.nc", pod=comp.pod)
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
    from .contour import load_contour
    from .panel import panel_body

    if not np.isfinite(alpha):
        raise ConfigError(f"--alpha must be a finite angle in degrees, got {alpha!r}")
    shape = load_contour(contour).normalized()
    out = _prepare_out(out)
    for fix in shape.fixes:
        typer.echo(f"note: {shape.name}: {fix}", err=True)
    body = panel_body(shape, panels)
    sol = body.solve(np.radians(alpha))
    summary = {
        "contour": shape.name,
        "alpha_deg": alpha,
        "n_panels": body.n_panels,
        "trailing_edge": bool(body.kutta),
        "x": sol.z.real.tolist(),
        "y": sol.z.imag.tolist(),
        "cp": sol.cp.tolist(),
        "cl": sol.cl,
        "cl_pressure": sol.cl_pressure,
        "note": "x, y chord-normalised (x/c from 0 at the head to 1 at the tail); cp = 1 - |u|^2/Q^2 at the panel nodes, "
                "counter-clockwise from the trailing edge; cl from Kutta-Joukowski, cl_pressure from integrated cp",
    }
    if out is not None:
        from . import plotting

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
    from .placement import THESIS_OPTIMA_DEG
    from .placement_study import placement_summary, run_placement_study
    from .results import placement_dataset
    from .scenario import load_scenario, scenario_to_toml

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run_placement_study(sc, progress=_progress("monte carlo runs"))
    summary = placement_summary(study)
    if out is not None:
        from . import plotting

        _write_text(out / "scenario.toml", scenario_to_toml(sc))
        _write(out / "placement.nc", lambda p: placement_dataset(study).to_netcdf(p, engine="h5netcdf"))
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

    from .reproduce import run_reproduction

    out = _prepare_out(out)
    start = time.perf_counter()

    def progress(k, n, title):
        if k < n:
            typer.echo(f"[{k + 1}/{n}] {title} (t = {time.perf_counter() - start:.0f} s)", err=True)

    rep = run_reproduction(quick=quick, progress=progress)
    for name, ds in rep.datasets.items():
        _write(out / f"{name}.nc", lambda p, ds=ds: ds.to_netcdf(p, engine="h5netcdf"))
    _write_text(out / "report.html", rep.report.html())
    text = json.dumps(rep.results, default=_json_default)
    _write_text(out / "results.json", text + "\n")
    if as_json:
        typer.echo(text)
    else:
        typer.echo(f"wrote {out / 'report.html'} ({len(rep.report.sections)} sections, {time.perf_counter() - start:.0f} s), results.json and "
                   f"{len(rep.datasets)} netCDF files to {out}")


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


@config_app.command("show")
@_friendly
def config_show(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
):
    """Print the fully resolved scenario as TOML."""
    from .scenario import load_scenario, scenario_to_toml

    typer.echo(scenario_to_toml(load_scenario(scenario, set_)), nl=False)


@app.command()
@_friendly
def init(
    directory: Path = typer.Argument(..., metavar="DIR", help="Directory for scenario.toml (created if needed)."),
):
    """Write DIR/scenario.toml: every scenario key with its unit, meaning and default, to describe your robot."""
    from .scenario import scenario_template

    path = directory / "scenario.toml"
    if path.exists():
        raise ConfigError(f"{str(path)!r} already exists; remove it or choose another directory")
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"{str(directory)!r} exists and is not a directory")
    directory.mkdir(parents=True, exist_ok=True)
    _write_text(path, scenario_template())
    typer.echo(f"wrote {path}: describe your robot in it, then run: lateralline build {path} --out model.nc")


@app.command()
@_friendly
def build(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    out: Path = typer.Option(..., "--out", metavar="FILE", help="The model file to write (netCDF-4, e.g. model.nc)."),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
):
    """Offline stage, once per robot: snapshot library, POD, mode selection, mapping; saves one model file for `track`."""
    import time

    from .model_file import build_model, load_model, save_model
    from .scenario import load_scenario

    sc = load_scenario(scenario, set_)
    if out.is_dir():
        raise ConfigError(f"--out {str(out)!r} is a directory; give the model file name, e.g. {str(out / 'model.nc')!r}")
    if not out.parent.is_dir():
        raise ConfigError(f"--out {str(out)!r}: directory {str(out.parent)!r} does not exist")
    tic = time.perf_counter()
    model = build_model(sc, progress=_progress("training the mapping"))
    save_model(model, out)
    load_model(out, sc)  # the file just written must pass every check of `track`
    seconds = time.perf_counter() - tic
    energy = float(np.sum(model.singular_values[: model.n_modes] ** 2) / np.sum(model.singular_values**2))
    errors = getattr(model.mapping, "errors_", {})
    summary = {
        "scenario": sc.name, "model_file": str(out), "bytes": out.stat().st_size, "seconds": seconds,
        "formulation": sc.pod.formulation, "n_modes": model.n_modes, "energy_fraction": energy,
        "n_sensors": model.n_sensors, "sensor_xy_m": [[float(z.real), float(z.imag)] for z in model.layout.z],
        "noise_pa": model.noise.sigma.tolist(), "filter_points": model.filter_points.tolist(),
        "mapping": model.mapping.kind, "mapping_errors": errors, "lateralline_version": model.version,
    }
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD of {model.library_alpha.size} snapshots, {model.n_modes} modes "
        f"({energy * 100:.6g} % of the energy), {model.n_sensors} sensors, noise {model.noise.sigma[0]:.3g} Pa, "
        f"filter grid {' x '.join(str(n) for n in model.filter_points)}, {model.mapping.kind} mapping",
    ]
    if "validation" in errors:
        lines.append(f"mapping RMS error on held-out library samples: {errors['validation']['alpha_deg']:.3g} deg, "
                     f"{errors['validation']['speed_m_s']:.3g} m/s")
    lines.append(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB) in {seconds:.1f} s; next: lateralline track {out} --input pressures.csv")
    _emit(summary, as_json, None, lines)


def _parse_sample(line, lineno, n_sensors):
    """``(t, pressures)`` of one CSV line; None for a blank or comment line, "header" if field 1 is not a number."""
    from .errors import ModelFileError

    text = line.strip()
    if not text or text.startswith("#"):
        return None
    fields = [f.strip() for f in text.split(",")]
    if len(fields) != n_sensors + 1:
        raise ModelFileError(
            f"line {lineno}: {len(fields)} fields, but the model has {n_sensors} sensors, so each line must be "
            f"t, p1, ..., p{n_sensors} ({n_sensors + 1} fields)"
        )
    try:
        t = float(fields[0]) if fields[0] else np.nan
    except ValueError:
        return "header"
    if not np.isfinite(t):
        raise StreamError(f"line {lineno}: the time (field 1) is missing")
    values = np.empty(n_sensors)
    for k, f in enumerate(fields[1:]):
        try:
            values[k] = float(f) if f else np.nan
        except ValueError:
            raise StreamError(f"line {lineno}, field {k + 2}: {f!r} is not a number") from None
    return t, values


@app.command()
@_friendly
def track(
    model_file: Path = typer.Argument(..., metavar="MODEL", help="A model file written by `lateralline build`."),
    input_: str = typer.Option("-", "--input", metavar="FILE", help="CSV lines 't, p1, ..., pN' (time in seconds, gauge pressures [Pa]); '-' is stdin."),
    output: Optional[Path] = typer.Option(None, "--output", metavar="FILE", help="Write the JSON lines to this file instead of stdout."),
    scenario: Optional[str] = typer.Option(None, "--scenario", metavar="SCENARIO", help="Refuse the model unless it was built from this scenario."),
):
    """Live estimation: one JSON line per pressure sample (time, POD coefficients, alpha and Q with credible intervals, health).

    Input: CSV lines 't, p1, ..., pN' with the time in seconds and the N sensors' gauge pressures [Pa] in the order of the scenario's sensors. Empty fields and NaN are missing readings (that sensor's pairs are left out); blank lines, lines starting with '#' and a header line before the first sample are skipped; a line with the wrong number of fields, a field that is not a number, or a time not after the previous one stops with an error naming the line.

    Output, one JSON object per sample: t_s, coefficients (MAP), coefficients_mean, alpha_deg and speed_m_s (the mapping of the MAP), alpha_median_deg, alpha_interval_deg, speed_median_m_s, speed_interval_m_s (credible intervals at the scenario's mapping.credibility), credibility, health ("ok", "missing:<sensor numbers>", "outside-envelope": MAP on the edge of the filter grid or readings no flow of the model explains, "no-data": fewer than two readings), misfit (chi-square of the best grid node) and dof, latency_ms. At the end of the stream the per-sample latency (median, 95th percentile, max) is printed on stderr.
    """
    import time

    from .estimator import Estimator
    from .scenario import load_scenario

    expected = load_scenario(scenario) if scenario is not None else None
    est = Estimator.from_file(model_file, expected)
    n = est.n_sensors
    latencies = []
    src = sys.stdin if input_ == "-" else open(input_, encoding="utf-8")
    dst = sys.stdout if output is None else open(output, "w", encoding="utf-8")
    try:
        for lineno, line in enumerate(iter(src.readline, ""), start=1):
            tic = time.perf_counter()
            sample = _parse_sample(line, lineno, n)
            if sample is None or (sample == "header" and not latencies):
                continue
            if sample == "header":
                raise StreamError(f"line {lineno}, field 1: {line.split(',')[0].strip()!r} is not a number")
            try:
                result = est.update(*sample)
            except StreamError as exc:
                raise StreamError(f"line {lineno}: {exc}") from None
            dst.write(json.dumps(result.to_dict()) + "\n")
            dst.flush()
            latencies.append(time.perf_counter() - tic)
    except KeyboardInterrupt:
        pass
    finally:
        if src is not sys.stdin:
            src.close()
        if dst is not sys.stdout:
            dst.close()
    if latencies:
        ms = np.array(latencies) * 1e3
        typer.echo(f"track: {ms.size} samples; per-sample latency (parse, filter, posterior, JSON) median {np.median(ms):.2f} ms, "
                   f"95th percentile {np.percentile(ms, 95):.2f} ms, max {ms.max():.2f} ms", err=True)
    else:
        typer.echo("track: no samples in the input", err=True)


def main():
    """Entry point of the ``lateralline`` command."""
    app()


if __name__ == "__main__":
    main()
