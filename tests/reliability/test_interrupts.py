"""Outputs are units: a run killed (SIGTERM, SIGKILL) at any point of its output's life leaves the old result, nothing or the whole new one, never a mix."""

import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from lateralline.io.files import MARKER, atomic_write, output_directory

BIN = Path(sys.executable).parent / "lateralline"
SMALL = [f"--set={kv}" for kv in ("field.nx=21", "field.ny=11", "filter.grid_points=31", "mapping.kind=interpolation",
                                    "motion.duration_s=0.5", "library.speed_step_m_s=0.05", "library.alpha_step_deg=5")]


def _env():
    return dict(os.environ, OPENBLAS_NUM_THREADS="1")


def _snapshot(directory: Path):
    """File name -> bytes of a directory (hidden temporaries beside it are not inside it)."""
    if not directory.exists():
        return None
    return {p.name: p.read_bytes() for p in sorted(directory.iterdir())}


#: Runs the command (``lateralline.cli.app.main``, what the ``lateralline`` script calls) and signals itself at one
#: point of the output's life: "write" before the second file is written into the temporary directory, "swap" between
#: the two renames (the old result moved aside, the new one not yet in place), "after" once the new result is in
#: place.  ``signal.raise_signal`` runs the Python handler before it returns, so the point is exact, however loaded
#: the machine (a kill after a random sleep lands in a different place on a busy machine; that made the test flaky).
KILL_AT = """
import os, signal, sys
from lateralline.cli.app import main
from lateralline.io import files

point, sig = sys.argv[1], getattr(signal, sys.argv[2])
sys.argv = ["lateralline", *sys.argv[3:]]
real_write, real_replace, writes = files.atomic_write, os.replace, []


def atomic_write(path, writer):
    if os.path.basename(os.path.dirname(path)).endswith(".tmp"):  # a file of the output, in its temporary directory
        writes.append(path)
        if point == "write" and len(writes) == 2:
            signal.raise_signal(sig)
    return real_write(path, writer)


def replace(src, dst):
    real_replace(src, dst)
    if (point == "swap" and str(dst).endswith(".old")) or (point == "after" and str(src).endswith(".tmp")):
        signal.raise_signal(sig)


files.atomic_write, os.replace = atomic_write, replace
main()
"""


def _args(out, seed):
    return ["estimate", "joukowski", *SMALL, "--set", f"run.seed={seed}", "--out", str(out)]


def _run(out, seed):
    return subprocess.run([str(BIN), *_args(out, seed)], env=_env(), capture_output=True, text=True, timeout=600)


def _seed(result):
    return json.loads(result["summary.json"])["seed"]


#: (point, signal, what the output directory holds afterwards), in the order the test runs them on one directory
KILLS = [("write", "SIGTERM", "old"), ("swap", "SIGTERM", "old"), ("write", "SIGKILL", "old"),
         ("swap", "SIGKILL", "nothing"), ("after", "SIGTERM", "new"), ("after", "SIGKILL", "new")]


def test_killed_runs_leave_the_old_result_or_nothing(tmp_path):
    out = tmp_path / "est"
    first = _run(out, 0)
    assert first.returncode == 0, first.stderr
    old = _snapshot(out)
    assert {"estimate.nc", "summary.json", "scenario.toml", MARKER} <= set(old) and _seed(old) == 0
    for seed, (point, sig, holds) in enumerate(KILLS, start=1):
        killed = subprocess.run([sys.executable, "-c", KILL_AT, point, sig, *_args(out, seed)], env=_env(), capture_output=True,
                                text=True, timeout=600)
        now = _snapshot(out)
        where = f"killed at {point!r} by {sig}"
        if holds == "old":
            assert now == old, f"{where}: not the previous result"
        elif holds == "new":  # the new result was in place before the signal: all of it, none of the previous one
            assert set(now) == set(old) and _seed(now) == seed, where
            assert all(now[name] != old[name] for name in ("estimate.nc", "scenario.toml")), f"{where}: a mix of two runs"
            old = now
        else:
            assert now is None, where  # between the renames; the next run puts the previous result back first
        debris = [p.name for p in tmp_path.iterdir() if p.name.startswith(".est.")]
        if sig == "SIGTERM":
            assert killed.returncode == 143, killed.stderr
            assert killed.stderr.strip().splitlines()[-1].startswith("error: interrupted (SIGTERM)"), killed.stderr
            assert not debris, f"{where}: temporaries left {debris}"
        else:
            assert killed.returncode == -signal.SIGKILL and debris, (where, killed.returncode, killed.stderr)
    # a rerun works, removes the debris of the killed runs and replaces the last result whole
    again = _run(out, 99)
    assert again.returncode == 0, again.stderr
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".est.")]
    final = _snapshot(out)
    assert set(final) == set(old) and _seed(final) == 99


def test_a_failing_run_keeps_the_previous_directory(tmp_path):
    out = tmp_path / "o"
    with output_directory(out, "test") as tmp:
        (tmp / "a.txt").write_text("one")
    with pytest.raises(RuntimeError):
        with output_directory(out, "test") as tmp:
            (tmp / "b.txt").write_text("two")
            raise RuntimeError("the study failed")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "a.txt"]
    assert [p.name for p in tmp_path.iterdir()] == ["o"]
    # a rerun into the same directory leaves no file of the previous run beside the new ones
    with output_directory(out, "test") as tmp:
        (tmp / "c.txt").write_text("three")
    assert sorted(p.name for p in out.iterdir()) == [MARKER, "c.txt"]


def test_a_previous_result_moved_aside_by_a_killed_run_comes_back(tmp_path):
    out = tmp_path / "o"
    with output_directory(out, "test") as tmp:
        (tmp / "a.txt").write_text("one")
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True).stdout.strip()
    os.replace(out, tmp_path / f".o.{dead}.old")  # as if killed between its two renames
    (tmp_path / f".o.{dead}.tmp").mkdir()
    with output_directory(out, "test") as tmp:
        assert (out / "a.txt").read_text() == "one"  # restored before the new run starts
        (tmp / "b.txt").write_text("two")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["o"]


def test_atomic_write_leaves_the_old_file_on_failure(tmp_path):
    path = tmp_path / "f.txt"
    path.write_text("old")

    def fail(p):
        p.write_text("half")
        raise OSError(28, "No space left on device")

    with pytest.raises(OSError) as info:
        atomic_write(path, fail)
    assert info.value.filename == str(path) and path.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]
