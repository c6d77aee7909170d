"""The CLI's contract with scripts: --version, -h, one-line usage errors for every option, distinct exit statuses."""

from __future__ import annotations

import errno
import re
import subprocess
import sys
import typing

import pytest
import typer
from typer.testing import CliRunner

import lateralline
from lateralline.cli import app

runner = CliRunner()
ROOT = typer.main.get_command(app)


def _commands(path=("lateralline",), command=ROOT):
    subs = getattr(command, "commands", None)
    if subs is None:
        yield path, command
        return
    for name, sub in subs.items():
        yield from _commands((*path, name), sub)


def _is_number(param):
    annotation = getattr(getattr(param, "type_descriptor", None), "annotation", None)
    return bool({int, float} & set(typing.get_args(annotation) or (annotation,)))


COMMANDS = list(_commands())
#: every option of every command that takes a number: (command words, option)
NUMERIC = [(path[1:], p.opts[0]) for path, cmd in COMMANDS for p in cmd.params
           if p.opts[0].startswith("--") and _is_number(p)]
#: commands that take a positional argument (given 'joukowski' below)
POSITIONAL = {path[1:] for path, cmd in COMMANDS if any(not p.opts[0].startswith("-") for p in cmd.params)}
FLAGS = [(path[1:], p.opts[0]) for path, cmd in COMMANDS for p in cmd.params if getattr(p, "is_flag", False)]


def _error_lines(res):
    return [ln for ln in res.output.strip().splitlines() if ln.strip()]


def test_version_is_the_package_version():
    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output == f"lateralline {lateralline.__version__}\n"
    assert re.fullmatch(r"\d+(\.\d+)*([.+-].*)?", lateralline.__version__)


@pytest.mark.parametrize("words", [path[1:] for path, _ in COMMANDS], ids=lambda w: " ".join(w))
def test_short_help_on_every_command(words):
    res = runner.invoke(app, [*words, "-h"])
    assert res.exit_code == 0 and res.output.startswith(f"Usage: lateralline {' '.join(words)}"), res.output
    assert "<bool>" not in res.output and "╭" not in res.output  # flags shown as flags; no box


def test_the_suite_covers_numeric_options_and_flags():
    # the parametrisations below are built from the CLI itself: make sure they are not empty
    assert {opt for _, opt in NUMERIC} >= {"--alpha", "--panels", "--seeds", "--workers", "--density"}
    assert (("cfd",), "--workers") in NUMERIC
    assert {opt for _, opt in FLAGS} >= {"--json", "--force", "--quick"}


@pytest.mark.parametrize("words, option", NUMERIC, ids=lambda x: " ".join(x) if isinstance(x, tuple) else x)
def test_a_number_option_given_text_is_one_line_naming_option_and_value(tmp_path, words, option):
    res = runner.invoke(app, [*words, *(["joukowski"] if words in POSITIONAL else []), option, "abc", "--out", str(tmp_path / "o")])
    lines = _error_lines(res)
    assert res.exit_code == 2 and len(lines) == 1, res.output
    assert lines[0].startswith(f"error: lateralline {' '.join(words)}: invalid value 'abc' for '{option}'"), lines[0]
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("args, words", [
    (["estimat"], "No such command 'estimat'"),
    (["estimate"], "Missing argument"),
    (["estimate", "joukowski", "--sett", "x=1"], "No such option: --sett"),
    (["cp", "naca0012", "--json=3"], "does not take a value"),
    (["wake", "--seeds"], "requires an argument"),
    (["estimate", "joukowski", "extra"], "unexpected extra argument"),
])
def test_usage_errors_are_one_line_with_status_2(args, words):
    res = runner.invoke(app, args)
    lines = _error_lines(res)
    assert res.exit_code == 2 and len(lines) == 1 and lines[0].startswith("error: ") and words in lines[0], res.output


def test_bad_input_is_3_and_a_system_failure_is_4(monkeypatch, tmp_path):
    res = runner.invoke(app, ["config", "show", "joukowski", "--set", "body.chord_m=-1"])
    assert res.exit_code == 3 and len(_error_lines(res)) == 1 and "body.chord_m" in res.output, res.output

    def full_disk(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "o"))

    monkeypatch.setattr("lateralline.offline.load_scenario", full_disk)
    res = runner.invoke(app, ["estimate", "joukowski", "--out", str(tmp_path / "o")])
    assert res.exit_code == 4 and _error_lines(res) == [f"error: no space left on the device; nothing was written: '{tmp_path / 'o'}'"]


def test_a_bug_is_status_1_with_a_traceback(monkeypatch):
    def bug(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    monkeypatch.setattr("lateralline.offline.load_scenario", bug)
    res = runner.invoke(app, ["config", "show", "joukowski"])
    assert res.exit_code == 1
    assert "Traceback" in res.output and "ZeroDivisionError" in res.output
    assert res.output.strip().splitlines()[-1].startswith("error: internal error (ZeroDivisionError), a bug in lateralline")


def test_a_newline_in_a_value_stays_on_one_line():
    res = runner.invoke(app, ["cp", "naca0012", "--alpha", "1\nrm -rf"])
    lines = _error_lines(res)
    assert res.exit_code == 2 and len(lines) == 1 and "'1\\nrm -rf'" in lines[0], res.output


def test_the_entry_point_exit_statuses():
    cmd = [sys.executable, "-c", "from lateralline.cli import main; main()"]
    usage = subprocess.run([*cmd, "wake", "--seeds", "abc"], capture_output=True, text=True, timeout=120)
    assert usage.returncode == 2 and usage.stderr.count("\n") == 1 and "'abc'" in usage.stderr, usage.stderr
    version = subprocess.run([*cmd, "--version"], capture_output=True, text=True, timeout=120)
    assert version.returncode == 0 and version.stdout == f"lateralline {lateralline.__version__}\n"
