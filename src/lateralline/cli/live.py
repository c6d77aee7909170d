"""The live-stage commands: config show, init, build (the offline stage, once) and track (one JSON line per sample)."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
from typer.core import TyperCommand

from ..errors import ConfigError, StreamError
from ..io.files import atomic_write, check_output_file, write_text
from .app import (
    SCENARIO_HELP,
    SET_HELP,
    ForceOpt,
    _check_stdout,
    _emit,
    _friendly,
    _progress,
    app,
    config_app,
    scenario_inputs,
)

__all__ = []


@config_app.command("show")
@_friendly
def config_show(
    scenario: str = typer.Argument(..., help=SCENARIO_HELP),
    set_: list[str] = typer.Option([], "--set", help=SET_HELP),
):
    """Print the fully resolved scenario as TOML."""
    from ..offline import load_scenario
    from ..scenario import read_scenario, scenario_to_toml

    sc = load_scenario(scenario, set_)
    text = _note_filter_choice(scenario_to_toml(sc), read_scenario(scenario, set_).filter.kind, sc.pod.n_modes)
    _check_stdout()
    typer.echo(text, nl=False)


def _note_filter_choice(text, setting, n_modes):
    """The TOML text with the reason for ``filter.kind`` on its line when the model chose it (``"auto"``)."""
    from ..scenario import filter_kind

    kind, reason = filter_kind(setting, n_modes)
    if not reason:
        return text
    lines = text.split("\n")
    start = lines.index("[filter]")
    at = next(i for i in range(start + 1, len(lines)) if lines[i].startswith("kind = "))
    lines[at] += f"  # {reason}"
    return "\n".join(lines)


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
    set_: list[str] = typer.Option([], "--set", help=SET_HELP),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
    force: ForceOpt = False,
):
    """Offline stage, once per robot: snapshot library, POD, mode selection, mapping; saves one model file for `track`."""
    import time

    from ..io.model_file import is_model_file, load_model, save_model
    from ..offline import build_model, load_scenario
    from ..scenario import filter_kind, read_scenario

    sc = load_scenario(scenario, set_)
    chosen = filter_kind(read_scenario(scenario, set_).filter.kind, sc.pod.n_modes)[1]
    check_output_file(out, is_model_file, "a lateralline model file", force, "--out", scenario_inputs(scenario, sc))
    _check_stdout()
    tic = time.perf_counter()
    model = build_model(sc, progress=_progress("training the mapping"))
    sc = model.scenario  # from a viscous library.file: the joint POD and the library's rectangle

    def save_checked(path):
        save_model(model, path)
        load_model(path, model.scenario)  # the file written must pass every check of `track` before it replaces the old one

    atomic_write(out, save_checked)
    seconds = time.perf_counter() - tic
    energy = float(np.sum(model.singular_values[: model.n_modes] ** 2) / np.sum(model.singular_values**2))
    errors = getattr(model.mapping, "errors_", {})
    summary = {
        "scenario": sc.name, "model_file": str(out), "bytes": out.stat().st_size, "seconds": seconds,
        "formulation": sc.pod.formulation, "n_modes": model.n_modes, "energy_fraction": energy,
        "n_sensors": model.n_sensors, "sensor_xy_m": [[float(z.real), float(z.imag)] for z in model.layout.z],
        "noise_pa": model.noise.sigma.tolist(), "filter_points": model.filter_points.tolist(),
        "filter_kind": sc.filter.kind, "filter_kind_reason": chosen, "filter_motion": sc.filter.motion,
        "mapping": model.mapping.kind, "mapping_errors": errors, "lateralline_version": model.version,
    }
    filt = f"filter grid {' x '.join(str(n) for n in model.filter_points)}" if sc.filter.kind == "grid" else f"{sc.filter.kind} filter"
    filt += "" if sc.filter.motion == "random_walk" else f" ({sc.filter.motion} motion)"
    filt += f" ({chosen})" if chosen else ""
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


ON_ERROR = ("stop", "warn")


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
    input_: str = typer.Option("-", "--input", metavar="URL", help="CSV lines 't, p1, ..., pN[, omega]' from a FILE or '-' (stdin), serial:///dev/ttyUSB0?baud=115200, udp://127.0.0.1:9870, or a ROS 1 bag, ROS 2 bag or MCAP file (with --topic)."),
    output: Path | None = typer.Option(None, "--output", metavar="FILE", help="Write the estimates to FILE instead of stdout: JSON lines, or ROS 2 messages for FILE.mcap; grown as FILE.partial, renamed at the end."),
    topic: list[str] = typer.Option([], "--topic", "--topics", metavar="TOPIC", help="Bags: one std_msgs/Float64MultiArray topic, or one sensor_msgs/FluidPressure topic per sensor in order (repeat, or comma-separated)."),
    gyro_topic: str | None = typer.Option(None, "--gyro-topic", metavar="TOPIC", help="Bags: a sensor_msgs/Imu topic; its angular_velocity.z is the gyro rate."),
    on_error: str = typer.Option("stop", "--on-error", metavar="stop|warn", help="A bad line or message: 'stop' the stream (exit 2), or 'warn' on stderr, skip it and go on."),
    scenario: str | None = typer.Option(None, "--scenario", metavar="SCENARIO", help="Refuse the model unless it was built from this scenario."),
    view: ViewOpt = None,
    foxglove: FoxgloveOpt = None,
    force: ForceOpt = False,
):
    """Live estimation: one JSON line per pressure sample (time, POD coefficients, alpha and Q with credible intervals, health).

    Input (--input URL, docs/live.md): a FILE or '-' (standard input); serial:DEVICE?baud=B (a serial port, pyserial URLs such as serial:loop:// too); udp://HOST:PORT (one CSV line per datagram); these carry CSV lines 't, p1, ..., pN' with the time in seconds and the N sensors' gauge pressures [Pa] in the order of the scenario's sensors, optionally a last column omega, the gyro's turn rate [rad/s]; read as UTF-8 bytes (a UTF-8 byte-order mark is dropped). Empty fields and NaN are missing readings (that sensor's pairs are left out); fields may be quoted; blank lines and lines starting with '#' are skipped; the first other line is a header if one of its fields is not a number (the only header allowed); a line with the wrong number of fields, a field that is not a number, bytes that are not UTF-8, a bad gyro rate, or a time that is not finite, not after the previous one or beyond 1e11 s (use seconds, not nanoseconds) is a bad line: with --on-error stop (the default) the stream stops with an error naming the line (exit 2), with --on-error warn it is reported on stderr and skipped. Serial and UDP streams end on Ctrl-C or SIGTERM, or after ?idle=S seconds without data. A ROS 1 bag (.bag), a ROS 2 bag (its directory) or an MCAP file (.mcap): --topic one std_msgs/Float64MultiArray topic, or one sensor_msgs/FluidPressure topic per sensor; the header stamp is the sample time; --gyro-topic a sensor_msgs/Imu topic. A time gap longer than health.max_gap_s resets the filter to its prior. An input without samples is an error. Calibration offsets stored by `lateralline calibrate` are subtracted from the readings.

    Output, one JSON object per sample: t_s, coefficients (MAP), coefficients_mean, alpha_deg and speed_m_s (the mapping of the MAP), alpha_median_deg, alpha_interval_deg, speed_median_m_s, speed_interval_m_s (credible intervals at the scenario's mapping.credibility), credibility, health ("ok"; "missing:<sensor numbers>"; "inconsistent": the readings disagree beyond noise but no single sensor can be blamed; "fault:<sensor numbers>": sensors found stuck, inconsistent with the others over health.window_s, or spiking, and left out of the update; "outside-envelope": MAP on the edge of the filter grid or readings no flow of the model explains; "reset:gap": the filter restarted after a time gap; "no-data": fewer than two readings), faults (sensor number -> "stuck", "inconsistent" or "spike"), misfit (chi-square of the best grid node) and dof, latency_ms, and gyro_rad_s when the stream has a gyro. Each line is flushed at once. With --output FILE the lines grow in FILE.partial (tail -F it) and, when the stream ends (normally, interrupted or stopped by a bad line), FILE.partial is renamed to FILE: FILE is the previous output or the complete new one, and every estimate made before a stop is kept; FILE.mcap holds ROS 2 messages instead (docs/live.md). FILE may not be an input and must be an earlier track output unless --force. At the end of the stream the per-sample latency (median, 95th percentile, max) is printed on stderr.

    Live views (their addresses are printed on stderr; they listen on 127.0.0.1, this computer only, unless given another host, and stop when track ends): --view serves a page for a browser that plots alpha and Q with their credible bands, the health flag, the readings and the flow speed around the body, updated with every sample; --foxglove publishes the same on the Foxglove WebSocket protocol (topics /lateralline/estimate, /lateralline/pressures, /lateralline/field, /lateralline/field_image, /lateralline/body).
    """
    from ..estimation import Estimator
    from ..io.inputs import is_bag, open_stream
    from ..io.model_file import load_model
    from ..io.sinks import JsonLinesSink
    from ..offline import load_scenario

    if on_error not in ON_ERROR:
        raise ConfigError(f"--on-error {on_error!r}: expected 'stop' or 'warn'")
    topics = [t.strip() for item in topic for t in item.split(",") if t.strip()]
    expected = load_scenario(scenario) if scenario is not None else None
    est = Estimator(load_model(model_file, expected), source=f"model file {str(model_file)!r}")
    local = input_ != "-" and not input_.startswith(("serial:", "udp:"))
    inputs = [("the model file", model_file), ("the --input file", input_ if local else None), ("the --scenario file", scenario)]
    if output is not None:
        mcap = output.suffix.lower() == ".mcap"
        check_output_file(output, _is_mcap_output if mcap else _is_track_output,
                          "an MCAP file of lateralline track" if mcap else "an output of lateralline track (JSON lines)",
                          force, "--output", inputs)
    else:
        _check_stdout("give --output FILE or redirect it")
    if local and not is_bag(input_) and not topics and Path(input_).is_dir():
        raise ConfigError(f"--input {input_!r} is a directory (a ROS 2 bag directory holds metadata.yaml)")
    described, items = open_stream(input_, est.n_sensors, topics, gyro_topic)
    live = []
    if view is not None or foxglove is not None:  # before the output opens: a bad address leaves nothing behind
        from ..viz.live_view import open_live_outputs

        live = open_live_outputs(est.model, view, foxglove)
        for out in live:
            typer.echo(f"track: {'live view' if out.url.startswith('http') else 'Foxglove WebSocket'} at {out.url}", err=True)
    try:
        if output is None:
            sink = JsonLinesSink(stream=sys.stdout)
        elif output.suffix.lower() == ".mcap":
            from ..io.bags import McapSink

            sink = McapSink(output, est.model)
        else:
            sink = JsonLinesSink(output)
    except BaseException:
        for out in live:
            out.close()
        raise
    if live:
        from ..io.sinks import Sinks

        sink = Sinks([sink, *live])  # the live views are estimate sinks too
    _run_stream(est, items, sink, on_error, described, output)


def _run_stream(est, items, sink, on_error, described, output):
    """Estimate every sample of ``items`` into ``sink``; bad items stop or warn; the sink is closed (kept) in any case."""
    import time

    from ..io.stream import Rejected
    from .app import Interrupted

    latencies, skipped, stop = [], 0, None
    try:
        for item in items:
            tic = time.perf_counter()
            if not isinstance(item, Rejected):
                try:
                    estimate = est.update(item.t, item.pressures)
                except StreamError as exc:
                    item = Rejected(item.where, str(exc))
            if isinstance(item, Rejected):
                if on_error == "stop":
                    stop = item.message
                    break
                skipped += 1
                typer.echo(f"warning: {item.message} (skipped)", err=True)
                continue
            sink.write(item, estimate)
            latencies.append(time.perf_counter() - tic)
    except (KeyboardInterrupt, Interrupted):
        pass  # Ctrl-C or SIGTERM ends a live stream: what was estimated is kept
    except StreamError as exc:
        stop = str(exc)  # the input itself broke (truncated bag, closed port): what was estimated is kept
    finally:
        close = getattr(items, "close", None)
        if close is not None:
            close()  # the reader's port, socket or bag, now (not when the generator is collected)
        sink.close()
    where = "standard output" if output is None else repr(str(output))
    if stop is not None:
        kept = f"; the {len(latencies)} estimates before it are in {where}" if latencies else ""
        raise StreamError(f"{stop}{kept}")
    if not latencies:
        raise StreamError(f"no samples in the input ({described}): expected lines t, p1, ..., pN after at most one header line"
                          + (f" ({skipped} bad lines skipped)" if skipped else ""))
    ms = np.array(latencies) * 1e3
    bad = f", {skipped} bad lines skipped" if skipped else ""
    typer.echo(f"track: {ms.size} samples{bad}; per-sample latency (filter, posterior, output) median {np.median(ms):.2f} ms, "
               f"95th percentile {np.percentile(ms, 95):.2f} ms, max {ms.max():.2f} ms", err=True)


def _is_mcap_output(path):
    """True for an empty file or an MCAP file that ``track`` wrote (its schemas name lateralline)."""
    try:
        with open(path, "rb") as f:
            head = f.read(1 << 16)
    except OSError:
        return False
    return not head or (head.startswith(b"\x89MCAP0\r\n") and b"lateralline" in head)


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


@app.command()
@_friendly
def calibrate(
    model_file: Path = typer.Argument(..., metavar="MODEL", help="The model file to calibrate (written by `lateralline build`)."),
    input_: str = typer.Option(..., "--input", metavar="URL", help="A recording at rest: any --input of `lateralline track` (CSV file, '-', serial:, udp:, a bag with --topic)."),
    topic: list[str] = typer.Option([], "--topic", "--topics", metavar="TOPIC", help="Bags: the pressure topic(s), as for `track`."),
    depths: str | None = typer.Option(None, "--depths", metavar="D1,...,DN", help="Each sensor's depth below the free surface during the recording [m], to split the hydrostatic head from each sensor's own offset."),
    out: Path | None = typer.Option(None, "--out", metavar="FILE", help="Write the calibrated model here instead of replacing MODEL."),
    as_json: bool = typer.Option(False, "--json", help="Print a JSON summary on stdout."),
    force: ForceOpt = False,
):
    """Calibrate the sensors from a recording at rest (still water, robot held still): per-sensor offsets (tare), noise sigma and the hydrostatic head.

    The tare (each sensor's mean reading) is stored in the model file and subtracted by `track` from every reading; the noise sigma per sensor (sample standard deviation) replaces the model's noise in the likelihood; with --depths the hydrostatic head rho g d of each sensor is reported apart from the sensor's own offset. A recording that is not at rest (block means differing beyond noise: a flow that changes, a robot that moves, a drifting sensor), with fewer than 50 readings per sensor, a stuck sensor, a bad line or times that do not increase is refused in one line and nothing is written. The model file is replaced atomically (or --out FILE is written).
    """
    from dataclasses import replace

    from ..estimation import calibrate as calibrate_sensors
    from ..io.inputs import open_stream
    from ..io.model_file import is_model_file, load_model, save_model
    from ..io.stream import Rejected
    from ..sensors import NoiseModel

    model = load_model(model_file)
    target = model_file if out is None else out
    local = input_ != "-" and not input_.startswith(("serial:", "udp:"))
    if out is not None:
        check_output_file(out, is_model_file, "a lateralline model file", force, "--out",
                          [("the model file", model_file), ("the --input file", input_ if local else None)])
    d = None
    if depths is not None:
        try:
            d = [float(x) for x in depths.split(",")]
        except ValueError:
            raise ConfigError(f"--depths {depths!r}: expected {model.n_sensors} numbers [m], comma-separated") from None
        if len(d) != model.n_sensors or not np.all(np.isfinite(d)):
            raise ConfigError(f"--depths must give {model.n_sensors} finite depths [m] (one per sensor), got {depths!r}")
    topics = [t.strip() for item in topic for t in item.split(",") if t.strip()]
    described, items = open_stream(input_, model.n_sensors, topics)
    rows, t_prev = [], None
    for item in items:
        if isinstance(item, Rejected):
            raise StreamError(item.message)
        if t_prev is not None and not item.t > t_prev:
            raise StreamError(f"{item.where}: sample time {item.t!r} s is not after the previous sample's {t_prev!r} s")
        t_prev = item.t
        rows.append(item.pressures)
    if not rows:
        raise StreamError(f"no samples in the recording ({described})")
    cal = calibrate_sensors(np.array(rows), model.measurement.density, d, source=described)
    calibrated = replace(model, noise=NoiseModel(cal.sigma_pa), calibration=cal)

    def save_checked(path):
        save_model(calibrated, path)
        load_model(path)  # the file written must pass every check of `track` before it replaces the old one

    atomic_write(target, save_checked)
    summary = {"model_file": str(target), "samples": cal.samples, "offset_pa": cal.offset_pa.tolist(),
               "sensor_offset_pa": cal.sensor_offset_pa.tolist(), "hydrostatic_pa": cal.hydrostatic_pa.tolist(),
               "depth_m": cal.depth_m.tolist(), "sigma_pa": cal.sigma_pa.tolist(), "previous_sigma_pa": model.noise.sigma.tolist()}
    lines = [f"calibrated {model.n_sensors} sensors from {cal.samples} readings at rest ({described}):"]
    for i in range(model.n_sensors):
        hydro = f" = hydrostatic {cal.hydrostatic_pa[i]:.6g} + own {cal.sensor_offset_pa[i]:.4g}" if d is not None else ""
        lines.append(f"  sensor {i + 1}: tare {cal.offset_pa[i]:.6g} Pa{hydro}, noise sigma {cal.sigma_pa[i]:.3g} Pa "
                     f"(model had {model.noise.sigma[i]:.3g})")
    lines.append(f"wrote {target}; `lateralline track {target}` subtracts the tare from every reading")
    _emit(summary, as_json, None, lines)
