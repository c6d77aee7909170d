"""Benchmark: `lateralline reproduce --quick`, the study groups in parallel worker processes against one process.

Run:  pytest benchmarks/bench_reproduce.py     (full mode only: two quick reproductions, about a minute on 2 cores)
The reference is the same reproduction run serially in this process (``workers=1``); the optimised path runs
the independent study groups (one per scenario) in ``default_workers()`` spawned processes. Both build each
scenario's offline model once. Records the speed-up and checks the numbers agree (to 1e-9; with one BLAS thread
in both, as here, they are bit-identical).
"""

from __future__ import annotations

import json
import math
import sys

import pytest

from lateralline.io.files import _json_default
from lateralline.viz.reproduce import default_workers, run_reproduction


def _numbers(rep):
    out = json.loads(json.dumps(rep.results, default=_json_default))
    out.pop("seconds")
    return out


def _close(a, b):
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, list):
        return len(a) == len(b) and all(_close(x, y) for x, y in zip(a, b))
    if isinstance(a, float):
        return math.isclose(a, b, rel_tol=1e-9, abs_tol=1e-300)
    return a == b


def test_reproduce_quick_parallel(compare, smoke):
    if smoke:
        pytest.skip("full mode only: two quick reproductions")
    workers = default_workers()
    out = compare(lambda: run_reproduction(quick=True, workers=workers), reference=lambda: run_reproduction(quick=True, workers=1),
                  rounds=1, label=f"reproduce --quick, study groups in {workers} processes, against one process")
    out["info"].update(workers=workers, same_numbers=_close(_numbers(out["result"]), _numbers(out["reference_result"])))
    assert out["info"]["same_numbers"]


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
