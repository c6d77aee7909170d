"""The viscous-snapshot command: ``lateralline cfd`` (the scenario's library with OpenFOAM, on Dask)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import typer

from ..errors import ConfigError
from .app import EXIT_SYSTEM, ForceOpt, ScenarioArg, SetOpt, _friendly, app, scenario_inputs

__all__ = []


@app.command("cfd")
@_friendly
def cfd(
    scenario: ScenarioArg,
    out: Path = typer.Option(..., "--out", help="Sweep directory: finished cases are kept there; DIR/library.nc is the result."),
    scheduler: str | None = typer.Option(None, "--scheduler", metavar="ADDRESS",
                                            help="A running Dask scheduler (tcp://host:8786); default: a local cluster."),
    workers: int | None = typer.Option(None, "--workers", metavar="N", help="Workers of the local cluster (default: one per core)."),
    quick: bool = typer.Option(False, "--quick", help="Coarse mesh and short runs (tests, trials): not for results."),
    motion: bool = typer.Option(False, "--motion", help="Instead of the library: one moving-mesh URANS run of the scenario's "
                                "[motion] (amplitude, frequency, offset, speed), pitching about mid-chord; DIR/urans.npz."),
    turbulence: str = typer.Option("kOmegaSST", "--turbulence", help="With --motion: kOmegaSST or kOmegaSSTLM."),
    periods: float = typer.Option(4.0, "--periods", help="With --motion: periods run (the last 3 are written)."),
    steps_per_period: int = typer.Option(2000, "--steps-per-period", help="With --motion: time steps per period."),
    set_: SetOpt = [],
    force: ForceOpt = False,
):
    """Run every (Q, alpha) case of the scenario's library with OpenFOAM (simpleFoam, k-omega SST), resumably.

    Each case is a task on dask.distributed. An interrupted sweep resumes
    where it stopped, a failed case is retried once and reported. At the end
    DIR/library.nc holds the converged cases as a snapshot file (u, v, p on
    the field grid, surface pressure at the sensors and the probe ring, flow
    parameters; `lateralline import` and library.file read it) and
    DIR/cases.json every case's forces and convergence. Needs OpenFOAM
    (apt-get install -y openfoam) and pip install 'lateralline[cfd]'.
    """
    from ..bodies import make_body
    from ..cfd.library import check_workers, run_library
    from ..flow.snapshots import parameter_grid
    from ..io.files import check_not_input, write_json
    from ..io.snapshot_file import save_snapshots
    from ..offline import build_grid, build_layout, load_scenario

    if workers is not None and workers < 1:
        raise ConfigError(f"--workers {workers} must be at least 1")
    if workers is not None and scheduler is not None:
        raise ConfigError("--workers is for the local cluster; the cluster at --scheduler has its own workers")
    sc = load_scenario(scenario, set_)
    check_workers(workers, sc.run.memory_limit_gb)
    check_not_input(out, scenario_inputs(scenario, sc))
    body = make_body(sc.body)
    if motion:
        return _motion(sc, body, out, turbulence, periods, steps_per_period, quick, force)
    lib = sc.library
    speed, alpha = parameter_grid(lib.speed_min_m_s, lib.speed_max_m_s, lib.speed_step_m_s, lib.alpha_min_deg,
                                  lib.alpha_max_deg, lib.alpha_step_deg)
    speeds = np.unique(np.round(speed, 9))
    alphas = np.unique(np.round(np.degrees(alpha), 9))
    ring = np.radians(np.arange(0.0, 360.0 - 1e-9, lib.probe_step_deg))
    probes = np.concatenate([build_layout(sc, body).theta, ring])
    def announce(n):
        typer.echo(f"cfd: {n} cases ({len(speeds)} speeds x {len(alphas)} angles) of {body.name} "
                   f"in {out}{' (quick mesh)' if quick else ''}", err=True)

    snaps, summary = run_library(body, build_grid(sc), speeds, alphas, probes, out, nu=sc.fluid.kinematic_viscosity_m2_s,
                                 rho=sc.fluid.density_kg_m3, quick=quick, scheduler=scheduler, n_workers=workers,
                                 force=force, announce=announce)
    write_json(out / "cases.json", {"wall_time_s": summary["wall_time"], "failed": summary["failed"],
                                     "cases": summary["table"]})
    path = out / "library.nc"
    save_snapshots(snaps, path, dtype="float32")
    n_nc = len(summary["not_converged"])
    typer.echo(f"wrote {snaps.u.shape[0]} converged snapshots to {path} ({len(summary['ran'])} cases run now, "
               f"{len(summary['skipped'])} kept from before, {n_nc} not converged (left out), "
               f"{len(summary['failed'])} failed; {summary['wall_time']:.0f} s)")
    if summary["failed"]:
        for name, err in summary["failed"].items():
            typer.echo(f"error: case {name} failed twice: {err}", err=True)
        typer.echo(f"error: {len(summary['failed'])} cases failed; rerun the same command to retry them (finished cases are kept)",
                   err=True)
        raise typer.Exit(EXIT_SYSTEM)


def _motion(sc, body, out, turbulence, periods, steps_per_period, quick, force):
    """``lateralline cfd --motion``: one URANS run of the scenario's [motion]."""
    from ..cfd.case import Flow
    from ..cfd.library import cfd_body
    from ..cfd.motion import motion_from_table
    from ..cfd.run import require_openfoam
    from ..cfd.urans import run_motion_case
    from ..offline import build_grid

    if not (periods > 0) or steps_per_period < 1:
        raise ConfigError(f"--periods {periods} and --steps-per-period {steps_per_period} must be positive")
    m = sc.motion
    x = cfd_body(body).outline[:, 0]
    pm = motion_from_table(m, pivot=(0.5 * float(x.min() + x.max()), 0.0))
    flow = Flow(m.speed_m_s, 0.0, nu=sc.fluid.kinematic_viscosity_m2_s, rho=sc.fluid.density_kg_m3)
    require_openfoam()
    meta = run_motion_case(body, build_grid(sc), flow, pm, out, turbulence=turbulence, periods=periods,
                           steps_per_period=steps_per_period, quick=quick, field_rate_hz=m.sample_rate_hz, force=force,
                           announce=lambda line: typer.echo(line, err=True))
    fit = meta.get("cl_fit")
    typer.echo(f"wrote {meta['path']}: {meta['cells']} cells, time step {1e3 * meta['time_step_s']:.3g} ms, "
               f"solver {meta['wall_time_s']:.0f} s" + (f"; C_L amplitude {fit['amplitude']:.4f}, phase {fit['phase_deg']:+.1f} deg"
                                                       if fit else ""))
