"""Outputs are units: a run killed at a random point (SIGTERM, SIGKILL) leaves the old result or nothing, never a mix."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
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


def _run(out, seed):
    return subprocess.run([str(BIN), "estimate", "joukowski", *SMALL, "--set", f"run.seed={seed}", "--out", str(out)],
                          env=_env(), capture_output=True, text=True, timeout=120)


def test_killed_runs_leave_the_old_result_or_nothing(tmp_path):
    out = tmp_path / "est"
    first = _run(out, 0)
    assert first.returncode == 0, first.stderr
    old = _snapshot(out)
    assert {"estimate.nc", "summary.json", "scenario.toml", MARKER} <= set(old)
    rng = np.random.default_rng(7)
    kills = 0
    for trial in range(4):
        sig = (signal.SIGTERM, signal.SIGKILL)[trial % 2]
        proc = subprocess.Popen([str(BIN), "estimate", "joukowski", *SMALL, "--set", f"run.seed={trial + 1}", "--out", str(out)],
                                env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        time.sleep(rng.uniform(0.3, 3.0))  # the run takes 2-7 s: from start-up to the final renames
        proc.send_signal(sig)
        _, err = proc.communicate(timeout=60)
        now = _snapshot(out)
        if proc.returncode == 0:  # it finished before the signal: a whole new result
            assert now is not None and set(now) == set(old) and now["summary.json"] != old["summary.json"]
            old = now
            continue
        kills += 1
        assert now is None or now == old, f"trial {trial} ({sig.name}): a mix of two runs"
        if sig == signal.SIGTERM and proc.returncode != -signal.SIGTERM:  # -15: killed before main() installed its handler
            assert proc.returncode == 143 and err.strip().splitlines()[-1].startswith("error: interrupted (SIGTERM)"), err
            assert not [p for p in tmp_path.iterdir() if p.name.startswith(".est.")], "SIGTERM left temporaries"
    assert kills >= 2
    # a rerun works, removes the debris of the killed runs and replaces the old result whole
    again = _run(out, 99)
    assert again.returncode == 0, again.stderr
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".est.")]
    final = _snapshot(out)
    assert set(final) == set(old) and json.loads(final["summary.json"])["seed"] == 99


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
