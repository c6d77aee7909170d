"""The command-line application: the typer app and what its commands share (errors, progress, output directory, summaries).

The commands themselves are in :mod:`lateralline.cli.studies` and
:mod:`lateralline.cli.live`; each parses, loads the scenario, calls one
function of the API and writes its results.  Errors that lateralline raises
on purpose, I/O errors (a full disk, an unwritable directory, a closed
standard stream) and interruptions (Ctrl-C, ``SIGTERM``) are printed as one
line on stderr, and so are usage errors (an unknown option, a value not of
the option's type: not click's box); the exit status says which kind it was
(:data:`EXIT_CODES`, one handler: :func:`_fail`).  ``--out`` is written as a unit
(:func:`lateralline.io.output_directory`): after a failure or an interruption it
holds the previous result or nothing, never a mix; no output may be or
contain an input, and replacing what is not the command's own output needs
``--force``.
"""

from __future__ import annotations

import errno
import functools
import json
import os
import re
import signal
import sys
from pathlib import Path
from typing import Annotated

import numpy as np
import typer
import typer.core

try:  # typer >= 0.2x carries its own copy of click
    from typer._click import exceptions as _click_errors
except ImportError:  # older typer: click itself
    from click import exceptions as _click_errors

from ..errors import LateralLineError, WorkerError
from ..io.files import output_directory, write_bytes, write_text
from ..version import __version__

SCENARIO_HELP = "'circle', 'joukowski', 'naca0012', 'fish' or a scenario TOML file."
CONTOUR_HELP = "Coordinate file (Selig, Lednicer or CSV x,y), NACA 4-digit code (NACA0012, naca2412), 'circle', 'joukowski' or 'fish'."
SET_HELP = "Override a scenario value, e.g. --set sensors.noise_fraction=0.05 (repeatable)."

#: The arguments every study command takes.
ScenarioArg = Annotated[str, typer.Argument(help=SCENARIO_HELP)]
SetOpt = Annotated[list[str], typer.Option("--set", metavar="KEY=VALUE", help=SET_HELP)]
OutOpt = Annotated[Path | None, typer.Option("--out", help="Directory for figures and results.")]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print a JSON summary on stdout.")]
ForceOpt = Annotated[bool, typer.Option("--force", help="Replace an existing output that is not this command's own.")]


class Interrupted(Exception):
    """Raised in the main thread by SIGTERM/SIGHUP so that temporaries are removed on the way out."""


def _on_signal(signum, frame):
    raise Interrupted(signal.Signals(signum).name)


def _quiet_stdout():
    """After a broken pipe: point stdout at /dev/null so that Python's own flush at exit does not fail again."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, AttributeError, ValueError):
        pass


#: Exit statuses of every command (documented in docs/cli.md, which :mod:`lateralline.cli.docs` generates from this table).
EXIT_OK, EXIT_INTERNAL, EXIT_USAGE, EXIT_INPUT, EXIT_SYSTEM = 0, 1, 2, 3, 4
EXIT_CODES = (
    (EXIT_OK, "success"),
    (EXIT_INTERNAL, "internal error: a bug in lateralline (a traceback, then one line asking to report it)"),
    (EXIT_USAGE, "usage error: an unknown command or option, a missing argument, an option value not of its type "
                 "(one line naming the option and the value)"),
    (EXIT_INPUT, "bad input or data: a value, scenario, file or stream that lateralline refuses (one line naming it); "
                 "nothing is written"),
    (EXIT_SYSTEM, "the system failed: a file that cannot be read or written, a full disk, a closed output stream, an external "
                  "program (OpenFOAM) that failed, "
                  "out of memory, a worker process that died"),
    (130, "interrupted by Ctrl-C (SIGINT); outputs are left as they were before the run"),
    (143, "ended by SIGTERM or SIGHUP; outputs are left as they were before the run"),
)

_CONTROL = re.compile(r"[\x00-\x1f\x7f]")


def one_line(text):
    """``text`` as one printable line: control characters (a newline in a file name...) escaped as in Python.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    return _CONTROL.sub(lambda m: repr(m.group())[1:-1], str(text).strip())


def _usage_message(exc):
    """A usage error's text, naming the option and, for a value not of the option's type, the value."""
    cause = exc.__cause__
    errors = getattr(cause, "errors", None)
    param = getattr(exc, "param", None)
    if isinstance(exc, _click_errors.BadParameter) and param is not None and callable(errors):
        first = (errors() or [{}])[0]
        hint = exc.param_hint or ("/".join(f"'{o}'" for o in param.opts) if param.opts else param.name)
        reason = re.sub(r"^Input should be (.*?)(, unable to .*)?$", r"should be \1", str(exc.message))
        if "input" in first:
            return f"invalid value {first['input']!r} for {hint}: {reason}"
        return f"invalid value for {hint}: {reason}"
    return exc.format_message()


def _fail(exc):
    """The one error handler of the CLI: print ``exc`` as one line on stderr and return its exit status.

    Every command's errors come here (:func:`_friendly` and the application's
    ``main``), so a new error type gets its status in this one place.

    Parameters
    ----------
    exc : BaseException
        What a command raised.

    Returns
    -------
    int or None
        The exit status (:data:`EXIT_CODES`), or None for what is not an
        expected error (a bug: the caller lets it propagate, exit status 1).
    """
    if isinstance(exc, typer.Exit):
        return exc.exit_code
    if isinstance(exc, (KeyboardInterrupt, Interrupted)):
        name = "SIGINT" if isinstance(exc, KeyboardInterrupt) else str(exc)
        message, code = f"interrupted ({name}); outputs are left as they were before the run", 130 if name == "SIGINT" else 143
    elif isinstance(exc, LateralLineError):
        message, code = str(exc), EXIT_SYSTEM if isinstance(exc, WorkerError) else EXIT_INPUT
    elif isinstance(exc, _click_errors.UsageError):
        ctx = exc.ctx
        where = f"{ctx.command_path}: " if ctx is not None else ""
        hint = f" (see '{ctx.command_path} --help')" if ctx is not None else ""
        message, code = f"{where}{_usage_message(exc)}{hint}", EXIT_USAGE
    elif isinstance(exc, _click_errors.ClickException):
        message, code = exc.format_message(), exc.exit_code
    elif isinstance(exc, BrokenPipeError):
        _quiet_stdout()
        message, code = "standard output was closed before the output was written (broken pipe)", EXIT_SYSTEM
    elif isinstance(exc, OSError):
        reason = exc.strerror or str(exc).splitlines()[0]
        if exc.errno == errno.ENOSPC:
            reason = "no space left on the device; nothing was written"
        message, code = (f"{reason}: {exc.filename!r}" if exc.filename else reason), EXIT_SYSTEM
    elif isinstance(exc, MemoryError):
        message, code = "out of memory; reduce the grids or lower run.memory_limit_gb to what this machine has", EXIT_SYSTEM
    else:
        return None
    typer.echo(f"error: {one_line(message)}", err=True)
    return code


def _friendly(func):
    """Decorator of every command: its errors become one line and an exit status (:func:`_fail`)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except (Exception, KeyboardInterrupt, Interrupted) as exc:
            if isinstance(exc, typer.Exit):
                raise
            code = _fail(exc)
            if code is None:
                raise
            raise typer.Exit(code) from None

    return wrapper


class _Application(typer.core.TyperGroup):
    """The ``lateralline`` group: usage errors as one line (not click's box), every error through :func:`_fail`."""

    def main(self, args=None, prog_name=None, complete_var=None, standalone_mode=True, **extra):
        try:
            rv = super().main(args, prog_name, complete_var, standalone_mode=False, **extra)
            code = rv if isinstance(rv, int) else EXIT_OK
        except _click_errors.NoArgsIsHelpError as exc:  # bare `lateralline` or `lateralline config`: the help
            typer.echo(exc.ctx.get_help())
            code = EXIT_USAGE
        except typer.Abort:
            typer.echo("error: aborted", err=True)
            code = EXIT_INTERNAL
        except (Exception, KeyboardInterrupt, Interrupted) as exc:
            code = _fail(exc)
            if code is None:
                if not standalone_mode:
                    raise
                import traceback

                traceback.print_exc()
                typer.echo(f"error: internal error ({type(exc).__name__}), a bug in lateralline {__version__}: please report "
                           "it with the traceback above", err=True)
                code = EXIT_INTERNAL
        if not standalone_mode:
            return code
        sys.exit(code)


def _version(value: bool):
    if value:
        typer.echo(f"lateralline {__version__}")
        raise typer.Exit()


app = typer.Typer(cls=_Application, name="lateralline", add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False,
                  rich_markup_mode=None, context_settings={"help_option_names": ["-h", "--help"]},
                  help="POD-based flow sensing from body pressure sensors.")
config_app = typer.Typer(no_args_is_help=True, rich_markup_mode=None, help="Inspect scenarios.")
app.add_typer(config_app, name="config")


@app.callback()
def _root(version: Annotated[bool, typer.Option("--version", is_eager=True, callback=_version,
                                               help="Print the version and exit.")] = False):
    """POD-based flow sensing from body pressure sensors."""


def _progress(desc, unit="sample", lines=False):
    """A progress callback ``update(k, n)``: a tqdm bar on a terminal; with ``lines``, elsewhere a line per quarter."""
    from tqdm import tqdm

    bar = tqdm(desc=desc, unit=unit, disable=None, file=sys.stderr, leave=False)
    said = set()

    def update(k, n):
        if bar.disable:
            quarter = 4 * k // max(n, 1)
            if lines and k > 0 and quarter not in said:
                said.add(quarter)
                typer.echo(f"{desc}: {k} of {n} {unit}s", err=True)
            return
        if bar.total != n:
            bar.total = n
        bar.n = k
        bar.refresh()
        if k == n:
            bar.close()

    return update


def _stages(command):
    """A stage callback ``stage(text)``: one line on stderr per finished stage, with the time since the start [s]."""
    import time

    start = time.monotonic()

    def stage(text):
        typer.echo(f"{command}: {text} ({time.monotonic() - start:.1f} s)", err=True)

    return stage


def _save_fig(fig, path: Path):
    import io

    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, dpi=130, format="png")
    plt.close(fig)
    write_bytes(path, buf.getvalue())


def _write_scenario(out: Path, sc):
    from ..scenario import scenario_to_toml

    write_text(out / "scenario.toml", scenario_to_toml(sc))


def scenario_inputs(source, sc=None):
    """The input files of a scenario command, ``(what, path)``: the scenario file, its contour, mapping and truth files.

    Parameters
    ----------
    source : str
        The SCENARIO argument (a built-in name or a file).
    sc : Scenario, optional
        The loaded scenario (for ``body.contour``, ``mapping.file`` and ``truth.file``).

    Returns
    -------
    list of tuple
    """
    out = [("the scenario file", source)] if source and Path(source).is_file() else []
    if sc is not None:
        out += [("the contour file body.contour", sc.body.contour), ("the mapping file mapping.file", sc.mapping.file),
                ("the snapshot library library.file", sc.library.file), ("the truth library truth.file", sc.truth.file)]
    return out


def _check_stdout(hint="redirect it to a file instead of closing it"):
    if sys.stdout is None or getattr(sys.stdout, "closed", False):
        raise OSError(errno.EBADF, f"standard output is closed: the results would be lost; {hint}")


def _print(summary, as_json: bool, lines):
    if as_json:
        typer.echo(json.dumps(summary, indent=None))
    else:
        for line in lines:
            typer.echo(line)


def _emit(summary, as_json: bool, out: Path | None, lines):
    if out is not None:
        write_text(out / "summary.json", json.dumps(summary, indent=None) + "\n")
    _print(summary, as_json, lines)


def _study(scenario, set_, out, as_json, run, write, describe, wrote="figures and results", kind="study", force=False):
    """What every study command does: load, run, write ``--out`` as one unit (scenario, results, figures), print.

    ``run(sc)`` returns the study; ``write(study, out)`` writes its results and
    figures into the temporary directory that replaces ``--out`` once
    everything is written (:func:`lateralline.io.output_directory`);
    ``describe(study)`` gives the text lines; the JSON summary is
    ``study.summary()``.  ``kind`` is the command's name (a directory from
    another command is only replaced with ``force``).
    """
    from ..offline import load_scenario

    sc = load_scenario(scenario, set_)
    _check_stdout()
    with output_directory(out, kind, scenario_inputs(scenario, sc), force) as tmp:
        study = run(sc)
        if tmp is not None:
            _write_scenario(tmp, sc)
            write(study, tmp)
            write_text(tmp / "summary.json", json.dumps(study.summary(), indent=None) + "\n")
    lines = describe(study)
    wrote = wrote(study) if callable(wrote) else wrote
    if out is not None and wrote:
        lines.append(f"wrote {wrote} to {out}")
    _print(study.summary(), as_json, lines)


def _at_times(times, wanted):
    """``(t, k)`` for each wanted time that is a sample time (within 1e-9 s)."""
    for t in wanted:
        k = int(np.argmin(np.abs(times - t)))
        if abs(times[k] - t) < 1e-9:
            yield t, k


def main():
    """Entry point of the ``lateralline`` command (SIGTERM and SIGHUP end it like Ctrl-C: temporaries removed, one line)."""
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _on_signal)
    try:
        app()
    except Interrupted as exc:  # before or after a command's own handler (argument parsing, exit)
        print(f"error: interrupted ({exc}); outputs are left as they were before the run", file=sys.stderr)
        sys.exit(143)
