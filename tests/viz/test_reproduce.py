"""`lateralline reproduce`: the report holds every study, figure and table, and the results agree with it."""

import base64
import json
import math
import os
import re
import subprocess
import sys

import pytest
from typer.testing import CliRunner

from lateralline.cli import app
from lateralline.viz.report import Figure, Report, Section, Table

PNG = b"\x89PNG\r\n\x1a\n"


def test_report_escapes_text_and_embeds_png():
    fig = Figure(PNG + b"rest", "a < b & c")
    rep = Report("t <1>", [Section("s & t", (Table(("x", "y<"), (("1", "<2>"),), "cap"), fig, "p > q"), 1.5)],
                 settings={"sc": "a = '<x>'"}, versions={"numpy": "2"})
    text = rep.html()
    assert "<title>t &lt;1&gt;</title>" in text and "<td>&lt;2&gt;</td>" in text and "<p>p &gt; q</p>" in text
    data = re.search(r'src="data:image/png;base64,([^"]+)"', text).group(1)
    assert base64.b64decode(data) == PNG + b"rest"
    assert "http://" not in text and "https://" not in text  # self-contained: nothing fetched
    assert "1.5" in text and "a = &#x27;&lt;x&gt;&#x27;" in text


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep")
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out, res


def test_quick_reproduction_report(quick):
    out, res = quick
    html = (out / "report.html").read_text()
    for study in ("Table 3.1", "Table 4.1", "Table 4.2", "Fig. 3.1", "Fig. 3.4", "Fig. 4.2", "Fig. 4.3", "Fig. 5.2",
                  "Fig. 5.4", "Fig. 5.5", "section 3.2", "Closed-loop convergence", "Beyond the thesis: viscous flow", "Study C", "Sensor placement in viscous flow"):
        assert study in html, study
    imgs = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(imgs) >= 14
    assert all(base64.b64decode(i)[:8] == PNG for i in imgs)
    # the thesis' values beside ours
    assert "<td>2.57</td>" in html and "<td>26.9</td>" in html and "160.21 / 159.39" in html
    assert "lateralline" in html and "numpy" in html and "wall time" in html
    assert "[1/9]" in res.output and "[9/9]" in res.output  # progress per study


def test_quick_reproduction_results(quick):
    out, _ = quick
    r = json.loads((out / "results.json").read_text())
    assert r["quick"] is True
    assert r["table_3_1"]["thesis_percent"] == [2.57, 0.18, 0.16, 0.07]
    assert r["table_3_1"]["components_percent"][1] < 1e-9  # two (u, v) modes are exact
    assert r["fig_5_4"]["alpha_rmse_deg"] < 1.0
    assert r["control_components"]["max_abs_alpha_after_deg"] < 0.5
    # beyond the thesis, from the shipped library: the three rows of the gap table, the model gap visible in Ē
    rows = {row["row"]: row for row in r["viscous"]["joukowski"]["table"]}
    assert len(rows) == 3
    assert rows["potential-trained, viscous truth"]["median_ebar"][0] > 3 * rows["potential-trained, potential truth"]["median_ebar"][0]
    # study C from the shipped OpenFOAM wake: the shedding frequency in the wall pressure against the CFD's own lift
    # record (0.1621) and Williamson's St = 0.165 at Re = 100; placed taps beat even ones where the signal dominates
    wake = r["viscous_wake"]
    assert abs(wake["strouhal"]["wall_pressure"] - 0.1621) < 0.002 and abs(wake["strouhal"]["wall_pressure"] / 0.165 - 1) < 0.03
    assert abs(wake["strouhal"]["dynamics"] / 0.165 - 1) < 0.03
    cells = {(w["layout"], w["n_taps"]): w for w in wake["rows"]}
    assert set(cells) == {(k, n) for k in ("observability", "leading pair", "even") for n in (2, 4)}
    for n in (2, 4):  # the criterion it minimises, then the error it bounds (by more than the seeds' spread)
        obs, even = cells["observability", n], cells["even", n]
        assert obs["coefficient_error_pct"] + obs["coefficient_error_sd"] < even["coefficient_error_pct"]
    lay = {(x["layout"], x["n_taps"]): x for x in wake["layouts"]}
    assert lay["even", 2]["angles_deg"] == pytest.approx([90.0, 270.0], abs=1.5)  # 128 wall points, 2.8 deg apart
    assert lay["observability", 2]["cost"] < lay["even", 2]["cost"]
    # placement in viscous flow, nominal point: both worlds put one sensor at the stagnation point (the circle-plane
    # angle 180 deg maps to the nose) and the other on the suction side, within a few degrees of each other
    comp = {x["index"]: x for x in r["viscous_placement"]["comparison"]}
    assert {x["scoring"] for x in r["viscous_placement"]["comparison"]} == {"nominal"}
    for key in ("I1", "log_trace_inv"):
        pot, vis = comp[key]["potential_best"], comp[key]["viscous_best"]
        assert max(pot) >= 175 and max(vis) >= 175 and abs(min(pot) - min(vis)) <= 5
        assert comp[key]["potential_best_in_viscous"] < 1.0  # the potential optimum in the viscous map's best 1 %
    for name in ("estimate_circle.nc", "estimate_joukowski.nc", "control_components.nc"):
        assert (out / name).stat().st_size > 0
    assert not list(out.glob("*.part"))


def test_parallel_report_equals_a_serial_run(quick):
    """The CLI ran the study groups in worker processes (on two or more cores); in one process the numbers are the same.

    The serial run is made in a fresh interpreter with one BLAS thread, as each worker has: the thread count of a
    BLAS changes the last bits of its sums, which the networks' training then amplifies.
    """
    from lateralline.viz.reproduce import default_workers

    code = ("import json, sys; from lateralline.io.files import _json_default; from lateralline.viz.reproduce import run_reproduction; "
            "print(json.dumps(run_reproduction(quick=True, workers={w}).results, default=_json_default))")
    env = {**os.environ, "OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}

    def numbers(workers):
        res = subprocess.run([sys.executable, "-c", code.format(w=workers)], capture_output=True, text=True, env=env, check=True)
        return json.loads(res.stdout.splitlines()[-1])

    out, _ = quick
    parallel = json.loads((out / "results.json").read_text()) if default_workers() >= 2 else numbers(2)
    serial = numbers(1)
    assert parallel.pop("seconds").keys() == serial.pop("seconds").keys()
    # every table, error and closed-loop figure; they come out bit-identical, the 1e-9 only absorbs the last-bit
    # jitter a BLAS kernel can have with another memory alignment (a study computed on another model or with other
    # settings differs by far more)
    assert _same_numbers(parallel, serial)


def _same_numbers(a, b):
    if isinstance(a, dict):
        return isinstance(b, dict) and a.keys() == b.keys() and all(_same_numbers(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return isinstance(b, list) and len(a) == len(b) and all(_same_numbers(x, y) for x, y in zip(a, b))
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-300) or (math.isnan(a) and math.isnan(b))
    return a == b


def test_a_worker_that_dies_is_one_clear_line(monkeypatch, tmp_path):
    """A worker killed (a signal, the kernel's OOM killer) breaks the pool: the CLI says which studies, in one line, exit 2."""
    import concurrent.futures
    from concurrent.futures.process import BrokenProcessPool

    class DeadPool:
        def __init__(self, *args, **kwargs):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

        def submit(self, fn, *args):
            fut = concurrent.futures.Future()
            fut.set_exception(BrokenProcessPool("A process in the process pool was terminated abruptly"))
            return fut

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", DeadPool)
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--workers", "2", "--out", str(tmp_path / "rep")])
    assert res.exit_code == 2
    lines = [line for line in res.output.splitlines() if line.startswith("error")]
    assert len(lines) == 1 and "worker process" in lines[0] and "--workers 1" in lines[0], res.output
    assert not (tmp_path / "rep").exists()


def test_workers_must_be_a_whole_number():
    from lateralline.errors import ConfigError
    from lateralline.viz.reproduce import run_reproduction

    for bad in (0, 1.5, True):
        with pytest.raises(ConfigError, match="workers"):
            run_reproduction(quick=True, workers=bad)
    assert CliRunner().invoke(app, ["reproduce", "--quick", "--workers", "0", "--out", "x"]).exit_code != 0
