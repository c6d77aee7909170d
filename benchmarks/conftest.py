"""The benchmark suite (pytest-benchmark): ``pytest benchmarks`` (full) or ``pytest benchmarks --smoke`` (CI, seconds).

Not part of the test run (``tests/``): speed is measured here, as ratios of an
optimised path to a plain reference timed in the same process, interleaved
round by round (reference, optimised, reference, ...), so that a speed-up
holds on a noisy shared machine even when the absolute times do not.

- ``--smoke`` (or ``LATERALLINE_BENCH_SMOKE=1``): small sizes, one round, the
  heavy cases skipped: checks that every benchmark still runs.
- One BLAS thread (as the tests): the targets are stated for one core.
- Files ``bench_*.py`` are collected; each test takes the ``compare`` fixture.
- At the end a Markdown table of every measurement (optimised, reference,
  ratio and the extra numbers each case records) is printed; ``--benchmark-json
  FILE`` keeps everything, ``extra_info`` included.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import platform  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402

ROWS = []


def pytest_addoption(parser):
    parser.addoption("--smoke", action="store_true", default=False,
                     help="lateralline benchmarks: small sizes, one round (also LATERALLINE_BENCH_SMOKE=1)")


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    if getattr(config.option, "benchmark_columns", "unset") is None:  # not given: a table narrow enough to read
        config.option.benchmark_columns = ["min", "median", "max", "rounds"]
        config.option.benchmark_sort = "name"


def pytest_collect_file(file_path, parent):
    # bench_*.py are collected here; a file named on the command line is collected by pytest itself
    if file_path.suffix == ".py" and file_path.name.startswith("bench_") and not parent.session.isinitpath(file_path):
        return pytest.Module.from_parent(parent, path=file_path)
    return None


def _smoke(config):
    return bool(config.getoption("--smoke")) or os.environ.get("LATERALLINE_BENCH_SMOKE", "") not in ("", "0")


def machine():
    """One line naming the machine, Python, numpy and the BLAS threads."""
    return (f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}, "
            f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")


_LOAD_AT_START = os.getloadavg()  # the machine is shared: the load the run started under goes into the JSON output


def pytest_benchmark_update_machine_info(config, machine_info):
    machine_info["loadavg_at_start"] = list(_LOAD_AT_START)
    machine_info["loadavg_at_end"] = list(os.getloadavg())


def pytest_report_header(config):
    return [f"lateralline benchmarks ({'smoke' if _smoke(config) else 'full'}): {machine()}"]


@pytest.fixture(scope="session")
def smoke(request):
    """True in smoke mode."""
    return _smoke(request.config)


def _fmt_seconds(t):
    if t is None:
        return "–"
    return f"{t * 1e3:.3g} ms" if t < 1 else f"{t:.3g} s"


@pytest.fixture
def compare(benchmark, request, smoke):
    """``compare(optimised, reference=None, rounds=5, reference_rounds=None, label=None, **info)``: time both, record the ratio.

    ``optimised`` is timed by pytest-benchmark (``pedantic``); before each of
    its rounds the ``reference`` (if any, for its first ``reference_rounds``
    rounds) runs and is timed here.  In smoke mode one round each.  Returns
    a dict: ``optimised_s`` and ``reference_s`` (medians of wall time),
    ``p99_s``, ``cpu_min_s`` (the least CPU time of a round),
    ``speedup`` (reference / optimised), the last ``result`` of
    ``optimised`` and ``reference_result``, and ``info`` (``info`` plus
    whatever the test adds).  What the dict holds when the test ends goes to
    the summary table and to ``extra_info`` of the JSON output.
    """
    records = []

    def run(optimised, reference=None, rounds=5, reference_rounds=None, label=None, **info):
        rounds = 1 if smoke else int(rounds)
        ref_rounds = rounds if reference_rounds is None else min(rounds, int(reference_rounds))
        ref_times, cpu_times, out = [], [], {}

        def setup():
            if reference is not None and len(ref_times) < ref_rounds:
                tic = time.perf_counter()
                out["reference_result"] = reference()
                ref_times.append(time.perf_counter() - tic)

        def target():
            tic = time.process_time()
            out["result"] = optimised()
            cpu_times.append(time.process_time() - tic)

        benchmark.pedantic(target, setup=setup, rounds=rounds)
        data = np.asarray(benchmark.stats.stats.data, dtype=float)
        med = float(np.median(data))
        ref = float(np.median(ref_times)) if ref_times else None
        # CPU time of this process (one BLAS thread: the work itself), steadier than wall time on a shared machine
        out.update(optimised_s=med, p99_s=float(np.percentile(data, 99)), cpu_min_s=float(np.min(cpu_times)), reference_s=ref,
                   speedup=(ref / med) if ref else None, info=dict(info), label=label or request.node.name)
        records.append(out)
        return out

    yield run
    for out in records:  # the final values: a test may add the reference it timed itself, or accuracy figures
        ROWS.append({"case": out["label"], "out": out})
        benchmark.extra_info.update({k: v for k, v in out.items() if k.endswith("_s") or k in ("speedup", "label")})
        benchmark.extra_info.update({k: v for k, v in out["info"].items() if isinstance(v, (int, float, str, bool)) or v is None})


def pytest_terminal_summary(terminalreporter, exitstatus, config):
    if not ROWS:
        return
    tr = terminalreporter
    tr.section("lateralline benchmarks: optimised path against its plain reference, same run")
    tr.write_line(f"machine: {machine()}; mode: {'smoke' if _smoke(config) else 'full'}")
    tr.write_line("| case | optimised (median) | p99 | reference (median) | speed-up | other measurements |")
    tr.write_line("|---|---|---|---|---|---|")
    for row in ROWS:
        o = row["out"]
        extra = "; ".join(f"{k} {v:.3g}" if isinstance(v, float) else f"{k} {v}" for k, v in o["info"].items())
        sp = "–" if o["speedup"] is None else f"{o['speedup']:.3g}x"
        tr.write_line(f"| {row['case']} | {_fmt_seconds(o['optimised_s'])} | {_fmt_seconds(o['p99_s'])} | "
                      f"{_fmt_seconds(o['reference_s'])} | {sp} | {extra} |")
