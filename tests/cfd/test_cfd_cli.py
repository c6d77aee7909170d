"""``lateralline cfd``: the scenario's library with OpenFOAM through the command line (quick mesh, one or two cases).

The result file is checked against physics (stagnation pressure, the sign of
the lift) and read back by ``lateralline import`` and read_snapshots; bad
input is one line on stderr with exit status 2, finished cases kept.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

needs_cfd = pytest.mark.requires("cfd")
EXE = str(Path(sys.executable).with_name("lateralline"))
ONE_CASE = ["--set", "library.speed_min_m_s=0.3", "--set", "library.speed_max_m_s=0.3", "--set", "library.alpha_min_deg=4",
            "--set", "library.alpha_max_deg=4"]


def _run(*args, env=None, timeout=600):
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "OMP_NUM_THREADS": "1", **(env or {})})


def _one_error_line(r):
    lines = [ln for ln in r.stderr.splitlines() if ln.startswith("error:")]
    assert r.returncode == 3 and len(lines) == 1, (r.returncode, r.stderr[-2000:])
    return lines[0]


@pytest.fixture(scope="module")
def quick_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("cfd") / "sweep"
    r = _run("cfd", "joukowski", "--out", out, "--quick", "--workers", "1", *ONE_CASE)
    assert r.returncode == 0, r.stderr[-3000:]
    return out, r


@needs_cfd
def test_cli_sweep_writes_a_snapshot_file_that_reads_back(quick_sweep, tmp_path):
    from lateralline.io.readers import read_snapshots

    out, r = quick_sweep
    assert "1/1 done, 0 running, 0 failed" in r.stderr
    s = read_snapshots(out / "library.nc")
    assert s.u.shape[0] == 1 and s.speed[0] == pytest.approx(0.3) and s.alpha[0] == pytest.approx(np.radians(4.0))
    assert s.is_structured and s.x.size == 141 and s.y.size == 71 and s.attrs["no_slip"]
    q = 0.5 * 1000.0 * 0.3**2  # dynamic pressure [Pa]
    # stagnation point: Cp = 1 (Bernoulli on the stagnation streamline); the quick mesh's wall-cell value
    # (48 faces around the foil) overshoots by about 10 %; a wrong density or kinematic pressure would be 1000x off
    assert s.probe_p.max() / q == pytest.approx(1.0, abs=0.15)
    # the free stream at the grid's upstream corner: |U| = Q to a few per cent, p ~ 0
    speed = np.hypot(s.u[0], s.v[0])
    assert np.median(speed) == pytest.approx(0.3, rel=0.15)
    cases = json.loads((out / "cases.json").read_text())["cases"]
    assert len(cases) == 1 and cases[0]["converged"] and 0.2 < cases[0]["cl"] < 0.6  # 2 pi alpha = 0.44 inviscid
    # lateralline import round trip: same arrays
    rt = tmp_path / "rt.nc"
    r2 = _run("import", out / "library.nc", "--out", rt)
    assert r2.returncode == 0, r2.stderr
    t = read_snapshots(rt)
    np.testing.assert_allclose(t.u, s.u, rtol=1e-6)
    np.testing.assert_allclose(t.probe_p, s.probe_p, rtol=1e-6)


@needs_cfd
def test_cli_rerun_keeps_finished_cases(quick_sweep):
    out, _ = quick_sweep
    done = out / "cases" / "Q0.300_a+04.0" / "done.json"
    before = done.stat().st_mtime_ns
    r = _run("cfd", "joukowski", "--out", out, "--quick", "--workers", "1", *ONE_CASE)
    assert r.returncode == 0 and "0 cases run now, 1 kept from before" in r.stdout, r.stdout + r.stderr
    assert done.stat().st_mtime_ns == before


@needs_cfd
def test_cli_scheduler_that_does_not_answer_keeps_finished_cases(quick_sweep):
    out, _ = quick_sweep
    two = [*ONE_CASE[:4], "--set", "library.alpha_min_deg=0", "--set", "library.alpha_max_deg=4", "--set",
           "library.alpha_step_deg=4"]
    r = _run("cfd", "joukowski", "--out", out, "--quick", "--scheduler", "tcp://127.0.0.1:9", *two)
    assert "did not answer" in _one_error_line(r)
    assert (out / "cases" / "Q0.300_a+04.0" / "done.json").is_file()


@needs_cfd
def test_cli_scheduler_that_does_not_answer_writes_nothing(tmp_path):
    r = _run("cfd", "joukowski", "--out", tmp_path / "new", "--quick", "--scheduler", "tcp://127.0.0.1:9", *ONE_CASE)
    assert "did not answer" in _one_error_line(r) and r.returncode != 0
    assert not (tmp_path / "new").exists()  # checked before the sweep directory is claimed or a mesh is made


def test_cli_openfoam_missing_is_one_line(tmp_path):
    r = _run("cfd", "joukowski", "--out", tmp_path / "s", "--quick", *ONE_CASE,
             env={"PATH": str(Path(sys.executable).parent)})
    assert "apt-get install -y openfoam" in _one_error_line(r)


def test_cli_unwritable_output_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    r = _run("cfd", "joukowski", "--out", blocker / "s", "--quick", *ONE_CASE)
    assert str(blocker) in _one_error_line(r)


def test_cli_contour_that_cannot_be_meshed_is_one_line(tmp_path):
    t = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
    eight = tmp_path / "eight.dat"
    lobes = np.sin(t) * (1.0 + 0.6 * (np.sin(t) > 0))  # an uneven figure eight: it encloses area but crosses itself
    eight.write_text("".join(f"{np.sin(2 * a):.6f} {b:.6f}\n" for a, b in zip(t, lobes)))
    r = _run("cfd", "joukowski", "--out", tmp_path / "s", "--quick", "--set", "body.kind=contour", "--set",
             f"body.contour={eight}", *ONE_CASE)
    line = _one_error_line(r)
    assert "intersect" in line or "cross" in line, line


def test_cli_foreign_output_directory_is_refused(tmp_path):
    (tmp_path / "mine.txt").write_text("keep me")
    r = _run("cfd", "joukowski", "--out", tmp_path, "--quick", *ONE_CASE)
    assert "not the directory of a `lateralline cfd` sweep" in _one_error_line(r)
    assert (tmp_path / "mine.txt").read_text() == "keep me"
