"""The command-line application: the typer app and what its commands share (errors, progress, output directory, summaries).

The commands themselves are in :mod:`lateralline.cli.studies` and
:mod:`lateralline.cli.live`; each parses, loads the scenario, calls one
function of the API and writes its results.  Errors that lateralline raises
on purpose, I/O errors (a full disk, an unwritable directory, a closed
standard stream) and interruptions (Ctrl-C, ``SIGTERM``) are printed as one
line on stderr with a non-zero exit status.  ``--out`` is written as a unit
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
import signal
import sys
from pathlib import Path
from typing import Annotated, List, Optional

import numpy as np
import typer

from ..errors import ConfigError, LateralLineError
from ..io.files import _json_default, output_directory, write_bytes, write_text

app = typer.Typer(add_completion=False, no_args_is_help=True, pretty_exceptions_enable=False, help="POD-based flow sensing from body pressure sensors.")
config_app = typer.Typer(no_args_is_help=True, help="Inspect scenarios.")
app.add_typer(config_app, name="config")

SCENARIO_HELP = "'circle', 'joukowski', 'naca0012', 'fish' or a scenario TOML file."
CONTOUR_HELP = "Coordinate file (Selig, Lednicer or CSV x,y), NACA 4-digit code (NACA0012, naca2412), 'circle', 'joukowski' or 'fish'."
SET_HELP = "Override a scenario value, e.g. --set sensors.noise_fraction=0.05 (repeatable)."

#: The arguments every study command takes.
ScenarioArg = Annotated[str, typer.Argument(help=SCENARIO_HELP)]
SetOpt = Annotated[List[str], typer.Option("--set", help=SET_HELP)]
OutOpt = Annotated[Optional[Path], typer.Option("--out", help="Directory for figures and results.")]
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


def _friendly(func):
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except LateralLineError as exc:  # one line even when a file name holds a newline
            typer.echo("error: " + str(exc).replace("\r", "\\r").replace("\n", "\\n"), err=True)
            raise typer.Exit(2) from None
        except BrokenPipeError:
            _quiet_stdout()
            typer.echo("error: standard output was closed before the output was written (broken pipe)", err=True)
            raise typer.Exit(2) from None
        except OSError as exc:
            reason = exc.strerror or str(exc).splitlines()[0]
            if exc.errno == errno.ENOSPC:
                reason = "no space left on the device; nothing was written"
            typer.echo(f"error: {reason}: {exc.filename!r}" if exc.filename else f"error: {reason}", err=True)
            raise typer.Exit(2) from None
        except MemoryError:
            typer.echo("error: out of memory; reduce the grids or lower run.memory_limit_gb to what this machine has", err=True)
            raise typer.Exit(2) from None
        except (KeyboardInterrupt, Interrupted) as exc:
            name = "SIGINT" if isinstance(exc, KeyboardInterrupt) else str(exc)
            typer.echo(f"error: interrupted ({name}); outputs are left as they were before the run", err=True)
            raise typer.Exit(130 if name == "SIGINT" else 143) from None

    return wrapper


def _progress(desc, unit="sample"):
    from tqdm import tqdm

    bar = tqdm(desc=desc, unit=unit, disable=None, file=sys.stderr, leave=False)

    def update(k, n):
        if bar.total != n:
            bar.total = n
        bar.n = k
        bar.refresh()
        if k == n:
            bar.close()

    return update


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


def _emit(summary, as_json: bool, out: Optional[Path], lines):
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
