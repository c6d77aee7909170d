"""The study commands: pod, estimate, control, mapping, cp, place-sensors, reproduce (each calls one ``run_*`` and writes its results)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import typer

from ..errors import ConfigError
from ..io.files import _json_default, output_directory, write_netcdf, write_text
from .app import (
    CONTOUR_HELP,
    ForceOpt,
    JsonOpt,
    OutOpt,
    ScenarioArg,
    SetOpt,
    _check_stdout,
    _emit,
    _friendly,
    _progress,
    _save_fig,
    _stages,
    _study,
    app,
)
from .text import control_lines, cp_lines, estimate_lines, mapping_lines, placement_lines, pod_lines

__all__ = []


def _netcdf(path, dataset):
    write_netcdf(path, dataset)


@dataclass(frozen=True)
class _BothFormulations:
    study: object
    other: object

    def summary(self):
        return self.study.summary(self.other)


@app.command()
@_friendly
def pod(scenario: ScenarioArg, set_: SetOpt = [], out: OutOpt = None, as_json: JsonOpt = False, force: ForceOpt = False):
    """POD of the snapshot library: Ē and energy against the number of modes (Table 3.1, Fig. 3.1)."""
    from ..studies import run_pod_study

    def run(sc):
        study = run_pod_study(sc)
        return _BothFormulations(study, run_pod_study(sc, "speed" if study.formulation == "components" else "components"))

    def write(both, out):
        from .. import viz
        from ..io.netcdf import save_snapshots

        save_snapshots(both.study.snapshots, out / "snapshots.nc")
        for st in (both.study, both.other):
            _save_fig(viz.plot_pod_error_maps(st), out / f"pod_error_maps_{st.formulation}.png")
            _save_fig(viz.plot_modes(st), out / f"pod_modes_{st.formulation}.png")
        _save_fig(viz.plot_pod_convergence([both.study, both.other]), out / "pod_convergence.png")

    _study(scenario, set_, out, as_json, run, write, lambda both: pod_lines(both.study, both.other), wrote=None, kind="pod", force=force)


@app.command()
@_friendly
def estimate(scenario: ScenarioArg, set_: SetOpt = [], out: OutOpt = None, as_json: JsonOpt = False, force: ForceOpt = False):
    """Chapter-4 study: the robot rotates in a uniform flow; the filter estimates the field (Tables 4.1/4.2)."""
    from ..studies import run_estimation_study

    def write(study, out):
        from .. import viz
        from ..io.results import estimation_dataset

        _netcdf(out / "estimate.nc", estimation_dataset(study))
        _save_fig(viz.plot_estimated_fields(study), out / "fields.png")
        _save_fig(viz.plot_estimation_timeseries(study), out / "timeseries.png")
        _save_fig(viz.plot_alpha_tracking(study), out / "alpha_tracking.png")

    _study(scenario, set_, out, as_json, lambda sc: run_estimation_study(sc, progress=_progress("filtering")), write, estimate_lines, kind="estimate", force=force)


@app.command()
@_friendly
def control(scenario: ScenarioArg, set_: SetOpt = [], out: OutOpt = None, as_json: JsonOpt = False, force: ForceOpt = False):
    """Chapter-5 study: PID regulation of the angle of attack with flow-estimation feedback (Fig. 5.5)."""
    from ..studies import run_control_study

    def write(study, out):
        from .. import viz
        from ..io.results import control_dataset

        _netcdf(out / "control.nc", control_dataset(study))
        _save_fig(viz.plot_closed_loop(study), out / "closed_loop.png")

    _study(scenario, set_, out, as_json, lambda sc: run_control_study(sc, progress=_progress("closed loop")), write, control_lines, kind="control", force=force)


@app.command()
@_friendly
def mapping(
    scenario: ScenarioArg, set_: SetOpt = [],
    out: Path | None = typer.Option(None, "--out", help="Directory for figures, results and the trained mapping."),
    as_json: JsonOpt = False, force: ForceOpt = False,
):
    """Section 3.2: coefficient -> (alpha, Q) networks of each size in mapping.compare_hidden vs the interpolation baseline."""
    from ..studies import run_mapping_study

    def write(comp, out):
        from .. import viz
        from ..io.netcdf import save_mapping

        _save_fig(viz.plot_mapping_comparison(comp), out / "mapping.png")
        save_mapping(comp.mapping, out / "mapping.nc", pod=comp.pod)

    _study(scenario, set_, out, as_json, lambda sc: run_mapping_study(sc, progress=_progress("training")), write, mapping_lines,
           wrote=lambda comp: f"figures, results and mapping.nc ({comp.scenario.mapping.kind})", kind="mapping", force=force)


@app.command()
@_friendly
def cp(
    contour: str = typer.Argument(..., help=CONTOUR_HELP),
    alpha: float = typer.Option(0.0, "--alpha", help="Angle of attack [deg], counter-clockwise."),
    panels: int = typer.Option(200, "--panels", help="Number of panels."),
    out: Path | None = typer.Option(None, "--out", help="Directory for cp.png and summary.json."),
    as_json: JsonOpt = False, force: ForceOpt = False,
):
    """Inviscid surface pressure coefficient and lift of any 2-D contour (panel method)."""
    from ..bodies import load_contour, panel_body

    if not np.isfinite(alpha):
        raise ConfigError(f"--alpha must be a finite angle in degrees, got {alpha!r}")
    if panels > 20000:
        raise ConfigError(f"--panels must be at most 20000 (the panel solve grows as its cube), got {panels}")
    shape = load_contour(contour).normalized()
    _check_stdout()
    for fix in shape.fixes:
        typer.echo(f"note: {shape.name}: {fix}", err=True)
    with output_directory(out, "cp", [("the contour file", contour)], force) as tmp:
        body = panel_body(shape, panels)
        sol = body.solve(np.radians(alpha))
        lines = cp_lines(shape.name, body, sol, alpha)
        if tmp is not None:
            from .. import viz

            _save_fig(viz.plot_cp(sol, shape.name), tmp / "cp.png")
            lines.append(f"wrote cp.png and summary.json to {out}")
        _emit(sol.summary(shape.name, body.kutta, alpha), as_json, tmp, [])
    for line in lines if not as_json else []:
        typer.echo(line)


@app.command("place-sensors")
@_friendly
def place_sensors(scenario: ScenarioArg, set_: SetOpt = [], out: OutOpt = None, as_json: JsonOpt = False, force: ForceOpt = False,
                  viscous: bool = typer.Option(False, "--viscous", help="Compare with placement on the shipped viscous (SST) library of the default foil.")):
    """Sensor placement by empirical observability (thesis sec. 3.3), checked by Monte Carlo estimation."""
    from ..studies import run_placement_study
    from ..studies.thesis import FIG_3_4_OPTIMA_DEG

    if viscous:
        from ..studies.placement_viscous import run_viscous_placement_study
        from .text import viscous_placement_lines

        def write_viscous(study, out):
            from ..viz.wake_taps import plot_viscous_placement

            _save_fig(plot_viscous_placement(study), out / "viscous_placement.png")

        _study(scenario, set_, out, as_json, lambda sc: run_viscous_placement_study(sc, progress=_progress("potential-flow runs")), write_viscous,
               viscous_placement_lines, kind="place-sensors", force=force)
        return

    def write(study, out):
        from .. import viz
        from ..io.results import placement_dataset

        _netcdf(out / "placement.nc", placement_dataset(study))
        marks = dict(FIG_3_4_OPTIMA_DEG)
        _save_fig(viz.plot_placement_maps({"nominal": study.sweeps["nominal"]}, ["I1", "I2", "I3"], marks,
                                          "thesis indices at the nominal point (Fig. 3.4)"), out / "placement_thesis_nominal.png")
        envelope = {k: v for k, v in study.sweeps.items() if k != "nominal"}
        _save_fig(viz.plot_placement_maps(envelope, ["I1", "I2", "I3", "Ic"], marks, "thesis indices over the library's flow conditions"),
                  out / "placement_thesis_envelope.png")
        _save_fig(viz.plot_placement_maps(study.sweeps, ["neg_log_min_eig", "log_cond", "log_trace_inv"]), out / "placement_output.png")
        _save_fig(viz.plot_placement_layout(study), out / "placement_layout.png")
        if study.monte_carlo is not None:
            _save_fig(viz.plot_placement_errors(study, ["nominal:I1", "envelope_W:Ic", "nominal:log_trace_inv", "envelope_mean:log_trace_inv"]),
                      out / "placement_monte_carlo.png")

    def run(sc):
        return run_placement_study(sc, progress=_progress("monte carlo runs", unit="run", lines=True), stage=_stages("place-sensors"))

    _study(scenario, set_, out, as_json, run, write, placement_lines, kind="place-sensors", force=force)


@app.command()
@_friendly
def reproduce(
    out: Path = typer.Option(..., "--out", help="Directory for report.html, results.json and the netCDF results."),
    quick: bool = typer.Option(False, "--quick", help="Reduced grids and durations (a smoke test, well under a minute)."),
    as_json: bool = typer.Option(False, "--json", help="Print the results as JSON on stdout."),
    force: ForceOpt = False,
    workers: int | None = typer.Option(None, "--workers", min=1, help="Processes for the independent study groups (default: the cores this process may use; 1: all in this process)."),
):
    """Every study of the thesis end to end: a self-contained HTML report with the thesis' values beside ours."""
    import time

    from ..viz.reproduce import run_reproduction

    _check_stdout()
    start = time.perf_counter()

    def progress(k, n, title):
        if k < n:
            typer.echo(f"[{k + 1}/{n}] {title} (t = {time.perf_counter() - start:.0f} s)", err=True)

    with output_directory(out, "reproduce", (), force) as tmp:
        rep = run_reproduction(quick=quick, progress=progress, workers=workers)
        for name, ds in rep.datasets.items():
            _netcdf(tmp / f"{name}.nc", ds)
        write_text(tmp / "report.html", rep.report.html())
        text = json.dumps(rep.results, default=_json_default)
        write_text(tmp / "results.json", text + "\n")
    if as_json:
        typer.echo(text)
    else:
        typer.echo(f"wrote {out / 'report.html'} ({len(rep.report.sections)} sections, {time.perf_counter() - start:.0f} s), results.json and "
                   f"{len(rep.datasets)} netCDF files to {out}")
