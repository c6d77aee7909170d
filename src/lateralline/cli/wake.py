"""The ``wake`` command: the Re = 100 cylinder wake tracked from a few sensors (OpenFOAM taps, or Nek5000 velocity probes)."""

from __future__ import annotations

import json
from pathlib import Path

import typer

from ..errors import ConfigError
from ..io.files import _json_default, output_directory, write_text
from .app import ForceOpt, _check_stdout, _friendly, _print, _progress, _save_fig, app

__all__ = ["wake_lines"]

CASES = ("openfoam", "nek5000")


def _numbers(text, kind, name):
    try:
        values = [kind(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ConfigError(f"{name} must be a comma-separated list of {'integers' if kind is int else 'numbers'}, got {text!r}") from None
    if not values:
        raise ConfigError(f"{name} is empty")
    return values


def wake_lines(study, case):
    """The summary table as text lines.

    Parameters
    ----------
    study : WakeTapStudy or WakeStudy
        The study of ``case``.
    case : str
        ``"openfoam"`` or ``"nek5000"``.

    Returns
    -------
    list of str
    """
    if case == "nek5000":
        lines = ["Nek5000 wake from velocity probes: motion | N | sigma [U] | coefficient error [%] | phase error [deg] | median Ebar [%]"]
        lines += [f"{m:>12} | {n} | {s:g} | {ce:.1f} | {ph:.2f} | {eb:.2f}" for m, n, s, ce, ph, eb in study.table()]
        return lines
    st = study.settings
    sh = study.strouhal
    lines = [f"OpenFOAM cylinder wake (Re = 100) from wall pressure taps: train t = {st['t_train'][0]:g}-{st['t_train'][1]:g} s, "
             f"test t = {st['t_test'][0]:g}-{st['t_test'][1]:g} s, {st['n_modes']} joint POD modes; "
             f"St {sh['wall_pressure']:.4f} (wall pressure), {sh['dynamics']:.4f} (fitted dynamics), {sh['cfd']:.4f} (CFD lift)"]
    for (kind, n), lay in sorted(study.layouts.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        lines.append(f"N = {n} {kind:>13}: {', '.join(f'{a:.1f}' for a in lay.angles_deg)} deg (log tr W^-1 {lay.cost:.2f})")
    lines.append("noise [% q] | N | layout | coefficient error [%] | phase error [deg] | median Ebar [%]   (mean +- sd over seeds)")
    for kind, n, lv, cm, cs, pm, ps, em, es in study.table():
        lines.append(f"{100 * lv:g} | {n} | {kind} | {cm:.1f} +- {cs:.1f} | {pm:.2f} +- {ps:.2f} | {em:.3f} +- {es:.3f}")
    return lines


#: most tracking runs of one `wake` study (each keeps its results in memory until the study ends)
MAX_RUNS = 1e5


@app.command()
@_friendly
def wake(
    case: str = typer.Option("openfoam", "--case", help="openfoam (shipped OpenFOAM run, wall pressure taps) or nek5000 (the Nek5000 DNS, not shipped; velocity probes)."),
    data: Path | None = typer.Option(None, "--data", help="The case's .npz file (default: the shipped one; nek5000, not shipped: $LATERALLINE_NEK5000)."),
    sensors: str = typer.Option("2,3,4,5,6,7,8", "--sensors", help="Sensor counts N, comma-separated (nek5000 default: 2,4,8)."),
    noise: str = typer.Option("0.01,0.05,0.1", "--noise", help="Noise levels: fractions of rho U^2 / 2 (openfoam) or of U (nek5000)."),
    seeds: int = typer.Option(5, "--seeds", help="Noise seeds 0 .. seeds-1 (openfoam)."),
    out: Path | None = typer.Option(None, "--out", help="Directory for figures and summary.json."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
    force: ForceOpt = False,
):
    """Study C: the unsteady cylinder wake's POD coefficients tracked by the Kalman filter from a few sensors (docs/results/viscous_wake.md)."""
    if case not in CASES:
        raise ConfigError(f"--case must be one of {', '.join(CASES)}, got {case!r}")
    counts = _numbers("2,4,8" if case == "nek5000" and sensors == "2,3,4,5,6,7,8" else sensors, int, "--sensors")
    levels = _numbers(noise, float, "--noise")
    if min(counts) < 2 if case == "openfoam" else min(counts) < 1:
        raise ConfigError(f"--sensors must be at least {2 if case == 'openfoam' else 1}, got {min(counts)}")
    if any(not 0 < v < 10 for v in levels):
        raise ConfigError(f"--noise levels must be in (0, 10), got {levels}")
    if seeds < 1:
        raise ConfigError(f"--seeds must be at least 1, got {seeds}")
    runs = seeds * len(counts) * len(levels)
    if runs > MAX_RUNS:  # the work and the results grow with every run: refuse before any of it
        raise ConfigError(f"--seeds {seeds} x {len(counts)} sensor counts x {len(levels)} noise levels is {runs:.3g} tracking runs, "
                          f"over the limit of {MAX_RUNS:g} (each keeps its results in memory); use fewer seeds")
    if data is not None and not data.is_file():
        raise ConfigError(f"--data {str(data)!r} is not a file")
    _check_stdout()
    inputs = [("the data file", data)] if data is not None else []
    with output_directory(out, "wake", inputs, force) as tmp:
        if case == "openfoam":
            from ..studies.wake_taps import run_wake_taps_study

            study = run_wake_taps_study(data, n_taps=counts, noise=levels, seeds=tuple(range(seeds)),
                                        picture=(counts[0], levels[len(levels) // 2]), progress=_progress("tracking runs", "run"))
        else:
            from ..studies.wake import run_wake_study

            study = run_wake_study(data, n_probes=counts, sigmas=levels, picture=(counts[len(counts) // 2], levels[len(levels) // 2]),
                                   progress=_progress("tracking runs", "run"))
        if tmp is not None:
            if case == "openfoam":
                from ..viz.wake_taps import plot_wake_taps, plot_wake_taps_series

                _save_fig(plot_wake_taps(study), tmp / "wake_taps.png")
                _save_fig(plot_wake_taps_series(study), tmp / "wake_taps_series.png")
            elif study.pictures:
                from ..viz.wake import plot_wake_vorticity

                _save_fig(plot_wake_vorticity(study), tmp / "wake_vorticity.png")
            write_text(tmp / "summary.json", json.dumps(study.summary(), indent=None, default=_json_default) + "\n")
    lines = wake_lines(study, case)
    if out is not None:
        lines.append(f"wrote figures and summary.json to {out}")
    _print(json.loads(json.dumps(study.summary(), default=_json_default)), as_json, lines)

