"""The live-stage commands: config show, init, build (the offline stage, once) and track (one JSON line per sample)."""

from __future__ import annotations

import sys
from pathlib import Path
from types import SimpleNamespace
from typing import Annotated, List, Optional

import json

import numpy as np
import typer
from typer.core import TyperCommand

from ..errors import ConfigError, StreamError
from ..io.files import atomic_write, check_output_file, write_text
from .app import SCENARIO_HELP, SET_HELP, ForceOpt, _check_stdout, _emit, _friendly, _progress, app, config_app, scenario_inputs

__all__ = []


@config_app.command("show")
@_friendly
def config_show(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
):
    """Print the fully resolved scenario as TOML."""
    from ..offline import load_scenario
    from ..scenario import scenario_to_toml

    text = scenario_to_toml(load_scenario(scenario, set_))
    _check_stdout()
    typer.echo(text, nl=False)


@app.command()
@_friendly
def init(
    directory: Path = typer.Argument(..., metavar="DIR", help="Directory for scenario.toml (created if needed)."),
):
    """Write DIR/scenario.toml: every scenario key with its unit, meaning and default, to describe your robot."""
    from ..scenario import scenario_template

    path = directory / "scenario.toml"
    if path.exists():
        raise ConfigError(f"{str(path)!r} already exists; remove it or choose another directory")
    if directory.exists() and not directory.is_dir():
        raise ConfigError(f"{str(directory)!r} exists and is not a directory")
    directory.mkdir(parents=True, exist_ok=True)
    write_text(path, scenario_template())
    typer.echo(f"wrote {path}: describe your robot in it, then run: lateralline build {path} --out model.nc")


@app.command()
@_friendly
def build(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    out: Path = typer.Option(..., "--out", metavar="FILE", help="The model file to write (netCDF-4, e.g. model.nc)."),
    set_: List[str] = typer.Option([], "--set", help=SET_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
    force: ForceOpt = False,
):
    """Offline stage, once per robot: snapshot library, POD, mode selection, mapping; saves one model file for `track`."""
    import time

    from ..io.model_file import is_model_file, load_model, save_model
    from ..offline import build_model, load_scenario

    sc = load_scenario(scenario, set_)
    check_output_file(out, is_model_file, "a lateralline model file", force, "--out", scenario_inputs(scenario, sc))
    _check_stdout()
    tic = time.perf_counter()
    model = build_model(sc, progress=_progress("training the mapping"))
    def save_checked(path):
        save_model(model, path)
        load_model(path, sc)  # the file written must pass every check of `track` before it replaces the old one

    atomic_write(out, save_checked)
    seconds = time.perf_counter() - tic
    energy = float(np.sum(model.singular_values[: model.n_modes] ** 2) / np.sum(model.singular_values**2))
    errors = getattr(model.mapping, "errors_", {})
    summary = {
        "scenario": sc.name, "model_file": str(out), "bytes": out.stat().st_size, "seconds": seconds,
        "formulation": sc.pod.formulation, "n_modes": model.n_modes, "energy_fraction": energy,
        "n_sensors": model.n_sensors, "sensor_xy_m": [[float(z.real), float(z.imag)] for z in model.layout.z],
        "noise_pa": model.noise.sigma.tolist(), "filter_points": model.filter_points.tolist(),
        "filter_kind": sc.filter.kind, "filter_motion": sc.filter.motion,
        "mapping": model.mapping.kind, "mapping_errors": errors, "lateralline_version": model.version,
    }
    filt = f"filter grid {' x '.join(str(n) for n in model.filter_points)}" if sc.filter.kind == "grid" else f"{sc.filter.kind} filter"
    filt += "" if sc.filter.motion == "random_walk" else f" ({sc.filter.motion} motion)"
    lines = [
        f"{sc.name}: {sc.pod.formulation} POD of {model.library_alpha.size} snapshots, {model.n_modes} modes "
        f"({energy * 100:.6g} % of the energy), {model.n_sensors} sensors, noise {model.noise.sigma[0]:.3g} Pa, "
        f"{filt}, {model.mapping.kind} mapping",
    ]
    if "validation" in errors:
        lines.append(f"mapping RMS error on held-out library samples: {errors['validation']['alpha_deg']:.3g} deg, "
                     f"{errors['validation']['speed_m_s']:.3g} m/s")
    lines.append(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB) in {seconds:.1f} s; next: lateralline track {out} --input pressures.csv")
    _emit(summary, as_json, None, lines)


#: options of `track` whose value may be left out, and the value they take then
OPTIONAL_VALUES = {"--view": "127.0.0.1:8850", "--foxglove": "127.0.0.1:8765"}
ViewOpt = Annotated[str | None, typer.Option(
    "--view", metavar="[HOST:PORT]",
    help="Serve a live page of alpha, Q, health, readings and the flow field (alone: 127.0.0.1:8850; port 0: any free port).")]
FoxgloveOpt = Annotated[str | None, typer.Option(
    "--foxglove", metavar="[HOST:PORT]",
    help="Publish the same on the Foxglove WebSocket protocol (alone: 127.0.0.1:8765; needs the foxglove-sdk package).")]


def with_optional_values(args, defaults=OPTIONAL_VALUES):
    """The arguments with each value-less option of ``defaults`` given its default (the end, or another option, follows it).

    Parameters
    ----------
    args : list of str
        Command-line arguments of one command.
    defaults : dict of str to str
        Option -> the value it takes when none follows it.

    Returns
    -------
    list of str
    """
    out = []
    for k, arg in enumerate(args):
        if arg == "--":
            return out + list(args[k:])
        out.append(arg)
        following = args[k + 1] if k + 1 < len(args) else None
        if arg in defaults and (following is None or (following.startswith("-") and len(following) > 1)):
            out.append(defaults[arg])
    return out


class _OptionalValueCommand(TyperCommand):
    """A typer command whose options in :data:`OPTIONAL_VALUES` may be given without a value (typer has no such option)."""

    def parse_args(self, ctx, args):
        return super().parse_args(ctx, with_optional_values(list(args)))


@app.command(cls=_OptionalValueCommand)
@_friendly
def track(
    model_file: Path = typer.Argument(..., metavar="MODEL", help="A model file written by `lateralline build`."),
    input_: str = typer.Option("-", "--input", metavar="FILE", help="CSV lines 't, p1, ..., pN' (time in seconds, gauge pressures [Pa]); '-' is stdin."),
    output: Optional[Path] = typer.Option(None, "--output", metavar="FILE", help="Write the JSON lines to this file instead of stdout."),
    scenario: Optional[str] = typer.Option(None, "--scenario", metavar="SCENARIO", help="Refuse the model unless it was built from this scenario."),
    view: ViewOpt = None,
    foxglove: FoxgloveOpt = None,
    force: ForceOpt = False,
):
    """Live estimation: one JSON line per pressure sample (time, POD coefficients, alpha and Q with credible intervals, health).

    Input: CSV lines 't, p1, ..., pN' with the time in seconds and the N sensors' gauge pressures [Pa] in the order of the scenario's sensors, read as UTF-8 bytes from the file or standard input alike (a UTF-8 byte-order mark is dropped). Empty fields and NaN are missing readings (that sensor's pairs are left out); fields may be quoted; blank lines and lines starting with '#' are skipped; the first other line is a header if one of its fields is not a number (the only header allowed); a line with the wrong number of fields, a field that is not a number, bytes that are not UTF-8, or a time that is not finite, not after the previous one or beyond 1e11 s (use seconds, not nanoseconds) stops with an error naming the line. A time gap longer than health.max_gap_s resets the filter to its prior. An input without samples is an error. With --output FILE the JSON lines are written to a temporary file renamed at the end (nothing is written on an error); FILE may not be an input and must be an earlier track output unless --force.

    Output, one JSON object per sample: t_s, coefficients (MAP), coefficients_mean, alpha_deg and speed_m_s (the mapping of the MAP), alpha_median_deg, alpha_interval_deg, speed_median_m_s, speed_interval_m_s (credible intervals at the scenario's mapping.credibility), credibility, health ("ok"; "missing:<sensor numbers>"; "inconsistent": the readings disagree beyond noise but no single sensor can be blamed; "fault:<sensor numbers>": sensors found stuck, inconsistent with the others over health.window_s, or spiking, and left out of the update; "outside-envelope": MAP on the edge of the filter grid or readings no flow of the model explains; "reset:gap": the filter restarted after a time gap; "no-data": fewer than two readings), faults (sensor number -> "stuck", "inconsistent" or "spike"), misfit (chi-square of the best grid node) and dof, latency_ms. At the end of the stream the per-sample latency (median, 95th percentile, max) is printed on stderr.

    Live views (their addresses are printed on stderr; they listen on 127.0.0.1, this computer only, unless given another host, and stop when track ends): --view serves a page for a browser that plots alpha and Q with their credible bands, the health flag, the readings and the flow speed around the body, updated with every sample; --foxglove publishes the same on the Foxglove WebSocket protocol (topics /lateralline/estimate, /lateralline/pressures, /lateralline/field, /lateralline/field_image, /lateralline/body).
    """
    import time

    from ..estimation import Estimator
    from ..io.model_file import load_model
    from ..io.stream import read_samples, stream_lines
    from ..offline import load_scenario

    expected = load_scenario(scenario) if scenario is not None else None
    est = Estimator(load_model(model_file, expected), source=f"model file {str(model_file)!r}")
    inputs = [("the model file", model_file), ("the --input file", None if input_ == "-" else input_),
              ("the --scenario file", scenario)]
    if output is not None:
        check_output_file(output, _is_track_output, "an output of lateralline track (JSON lines)", force, "--output", inputs)
    else:
        _check_stdout("give --output FILE or redirect it")
    if input_ != "-" and not Path(input_).is_file():
        raise ConfigError(f"--input {input_!r} is {'a directory' if Path(input_).is_dir() else 'not a file'}")
    latencies = []
    live = []
    if view is not None or foxglove is not None:
        from ..viz.live_view import open_live_outputs

        live = open_live_outputs(est.model, view, foxglove)
        for out in live:
            typer.echo(f"track: {'live view' if out.url.startswith('http') else 'Foxglove WebSocket'} at {out.url}", err=True)

    def run(dst):
        tic = time.perf_counter()
        try:
            for lineno, t, pressures in read_samples(stream_lines(input_), est.n_sensors):
                try:
                    result = est.update(t, pressures)
                except StreamError as exc:
                    raise StreamError(f"line {lineno}: {exc}") from None
                dst.write(json.dumps(result.to_dict()) + "\n")
                dst.flush()
                for out in live:  # estimate sinks (io.sinks.EstimateSink on the robotio branch: pass its Sample there)
                    out.write(SimpleNamespace(t=t, pressures=pressures), result)
                latencies.append(time.perf_counter() - tic)
                tic = time.perf_counter()
        except KeyboardInterrupt:
            pass  # Ctrl-C ends a live stream: what was estimated is kept
        if not latencies:
            raise StreamError(f"no samples in the input {'(standard input)' if input_ == '-' else repr(input_)}: "
                              "expected lines t, p1, ..., pN after at most one header line")

    try:
        if output is None:
            run(sys.stdout)
        else:
            def write(path):
                with open(path, "w", encoding="utf-8") as dst:
                    run(dst)

            atomic_write(output, write)
    finally:
        for out in live:
            out.close()
    ms = np.array(latencies) * 1e3
    typer.echo(f"track: {ms.size} samples; per-sample latency (parse, filter, posterior, JSON) median {np.median(ms):.2f} ms, "
               f"95th percentile {np.percentile(ms, 95):.2f} ms, max {ms.max():.2f} ms", err=True)


def _is_track_output(path):
    """True for an empty file or one whose first line is a JSON object of ``track`` (a file ``--output`` may replace)."""
    try:
        with open(path, "rb") as f:
            first = f.readline(1 << 16)
    except OSError:
        return False
    if not first.strip():
        return True
    try:
        return isinstance(json.loads(first), dict) and "t_s" in json.loads(first)
    except ValueError:
        return False
