"""The command-line application: the typer app and what its commands share (errors, progress, output directory, summaries).

The commands themselves are in :mod:`lateralline.cli.studies` and
:mod:`lateralline.cli.live`; each parses, loads the scenario, calls one
function of the API and writes its results.  Errors that lateralline raises
on purpose are printed as one line on stderr with exit status 2; nothing is
written to ``--out`` unless the whole study succeeded, and every file is
written under a temporary name and renamed (:func:`lateralline.io.atomic_write`).
"""

from __future__ import annotations

import functools
import json
import sys
from pathlib import Path
from typing import Annotated, List, Optional

import numpy as np
import typer

from ..errors import ConfigError, LateralLineError
from ..io.files import atomic_write, write_text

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
    import matplotlib.pyplot as plt

    atomic_write(path, lambda p: fig.savefig(p, dpi=130, format="png"))
    plt.close(fig)


def _write_scenario(out: Path, sc):
    from ..scenario import scenario_to_toml

    write_text(out / "scenario.toml", scenario_to_toml(sc))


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
        write_text(out / "summary.json", text + "\n")
    if as_json:
        typer.echo(text)
    else:
        for line in lines:
            typer.echo(line)


def _study(scenario, set_, out, as_json, run, write, describe, wrote="figures and results"):
    """What every study command does: load, run, write ``--out`` (scenario, results, figures), print.

    ``run(sc)`` returns the study; ``write(study, out)`` writes its results and
    figures; ``describe(study)`` gives the text lines; the JSON summary is
    ``study.summary()``.
    """
    from ..offline import load_scenario

    sc = load_scenario(scenario, set_)
    out = _prepare_out(out)
    study = run(sc)
    if out is not None:
        _write_scenario(out, sc)
        write(study, out)
    lines = describe(study)
    wrote = wrote(study) if callable(wrote) else wrote
    if out is not None and wrote:
        lines.append(f"wrote {wrote} to {out}")
    _emit(study.summary(), as_json, out, lines)


def _at_times(times, wanted):
    """``(t, k)`` for each wanted time that is a sample time (within 1e-9 s)."""
    for t in wanted:
        k = int(np.argmin(np.abs(times - t)))
        if abs(times[k] - t) < 1e-9:
            yield t, k


def _json_default(value):
    if isinstance(value, (np.floating, np.integer)):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def main():
    """Entry point of the ``lateralline`` command."""
    app()
