"""Helpers of the robot-stream tests (issue 22): the CLI in-process and in a subprocess, CSV text, one-line errors."""

import json
import os
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline.cli import app

SETTINGS = ["field.nx=41", "field.ny=21", "mapping.restarts=2", "motion.duration_s=3", "filter.grid_points=41"]
runner = CliRunner()


def robot_extra():
    """Skip the test, saying why, where the ``robot`` extra (pyserial, rosbags, mcap) is absent."""
    for module in ("serial", "rosbags", "mcap"):
        pytest.importorskip(module, reason=f"needs the robot extra: pip install 'lateralline[robot]' ({module} is missing)")


def csv_text(times, pressures, header=True, gyro=None):
    """CSV lines ``t, p1..p4[, omega]`` with every float written exactly."""
    lines = ["t, p1, p2, p3, p4" + (", omega" if gyro is not None else "")] if header else []
    for k, (t, p) in enumerate(zip(times, pressures)):
        fields = [repr(float(t))] + ["" if np.isnan(x) else repr(float(x)) for x in p]
        if gyro is not None:
            fields.append(repr(float(gyro[k])))
        lines.append(",".join(fields))
    return "\n".join(lines) + "\n"


def track(args, stdin=None):
    """``lateralline track`` in-process: (result, JSON rows of stdout)."""
    res = runner.invoke(app, ["track", *map(str, args)], input=stdin)
    rows = [json.loads(line) for line in res.stdout.splitlines() if line.strip()]
    return res, rows


def jsonl(path):
    """The JSON objects of a JSON-lines file."""
    return [json.loads(line) for line in Path(path).read_text().splitlines()]


def one_line_error(res, pattern):
    """Exit 3 (bad input), one line on stderr, matching ``pattern``, no traceback."""
    assert res.exit_code == 3, (res.exit_code, res.output)  # bad input or data (lateralline.cli.app.EXIT_CODES)
    text = res.stderr.strip().splitlines()
    assert len(text) == 1 and "Traceback" not in res.output, res.output
    assert re.search(pattern, text[0]), text[0]
    return text[0]


def cli_command():
    """argv that runs the ``lateralline`` entry point of this source tree in a subprocess."""
    return [sys.executable, "-c", "from lateralline.cli.app import main; main()"]


def cli_env():
    src = str(Path(__file__).resolve().parents[2] / "src")
    return dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONPATH=src + os.pathsep + os.environ.get("PYTHONPATH", ""))
