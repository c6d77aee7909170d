"""Benchmark: live estimation latency, `Estimator.update` and `lateralline track` end to end.

Run:  pytest benchmarks/bench_track.py [--smoke]     (or: python benchmarks/bench_track.py [--smoke])
For the default Joukowski robot (4 sensors) and the tutorial's six-sensor 25 cm foil: builds the model
file, records the 10 s chapter-4 stream (201 samples at 20 Hz; smoke: 1 s on a coarse grid) with
`run_estimation_study`, then times (a) `Estimator(load_model(path))` and the first update of a fresh estimator against the
median of the next twenty (the set-up is done when the estimator is made: at most 2x), (b) `Estimator.update` per sample
(median and 99th percentile over three passes of the stream), (c) `lateralline track` on the recorded CSV
in a subprocess: its wall time (start-up and model loading included) and the per-sample latency it reports
(parse, filter, posterior, JSON). The batch filter step of the study is the reference of (b): the live
path should cost the same per sample. Also records the largest difference between the live and the batch
MAP coefficients and alpha (they must agree to rounding).
"""

from __future__ import annotations

import json
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from lateralline import Estimator, build_model, load_model, load_scenario, run_estimation_study, save_model

ROBOTS = {
    "joukowski (4 sensors)": ("joukowski", []),
    "tutorial foil (6 sensors)": ("joukowski", ["body.chord_m=0.25", "body.thickness_m=0.04",
                                                "sensors.angles_deg=[150, 160, 170, 190, 200, 210]", "sensors.noise_pa=4"]),
}
SMOKE = ["motion.duration_s=1", "field.nx=41", "field.ny=21", "filter.grid_points=41", "mapping.restarts=1"]


@pytest.fixture(scope="module", params=list(ROBOTS))
def recorded(request, smoke, tmp_path_factory):
    if smoke and request.param != next(iter(ROBOTS)):
        pytest.skip("smoke mode: one robot")
    source, overrides = ROBOTS[request.param]
    sc = load_scenario(source, overrides + (SMOKE if smoke else []))
    path = tmp_path_factory.mktemp("track") / "model.nc"
    save_model(build_model(sc), path)
    return request.param, path, run_estimation_study(sc).run


def test_load_model(compare, recorded):
    label, path, _ = recorded
    compare(lambda: Estimator(load_model(path)), rounds=3, label=f"[{label}] Estimator(load_model(path))")


def test_estimator_update(compare, recorded):
    label, path, run = recorded
    est = Estimator(load_model(path))
    samples = list(zip(run.times, run.pressures))
    state = {"k": 0, "d_map": 0.0, "d_alpha": 0.0}

    def update():
        k = state["k"] % len(samples)
        if k == 0:
            est.reset()
        e = est.update(*samples[k])
        state["d_map"] = max(state["d_map"], float(np.abs(e.coefficients - run.coeff_map[k]).max()))
        state["d_alpha"] = max(state["d_alpha"], abs(e.alpha - run.alpha_est[k]))
        state["k"] += 1

    out = compare(update, rounds=3 * len(samples), label=f"[{label}] Estimator.update, per sample")
    out["reference_s"] = float(np.median(run.update_seconds))  # the batch filter step of the same stream
    out["speedup"] = out["reference_s"] / out["optimised_s"]
    out["info"].update(reference="batch filter step (study)", max_abs_diff_map=state["d_map"], max_abs_diff_alpha_deg=float(np.degrees(state["d_alpha"])))
    assert state["d_map"] < 1e-9


def test_first_sample(compare, recorded):
    """The first update of a fresh estimator against the median of the next ones (target: at most 2x; issue 22)."""
    label, path, run = recorded
    model = load_model(path)
    samples = list(zip(run.times, run.pressures))
    firsts, later = [], []

    def fresh():
        est = Estimator(model)  # the set-up is done here, not in the first update
        tic = time.perf_counter()
        est.update(*samples[0])
        firsts.append(time.perf_counter() - tic)
        for s in samples[1:21]:
            tic = time.perf_counter()
            est.update(*s)
            later.append(time.perf_counter() - tic)

    out = compare(fresh, rounds=7, label=f"[{label}] Estimator(model) and its first 21 updates")
    first, median = float(np.median(firsts)), float(np.median(later))
    out["info"].update(first_update_ms=first * 1e3, later_updates_median_ms=median * 1e3, first_over_median=first / median,
                       target_first_over_median=2.0)


def test_track_cli(compare, recorded):
    label, path, run = recorded
    exe = Path(sys.executable).parent / "lateralline"
    csv = "".join(",".join(repr(float(x)) for x in [t, *p]) + "\n" for t, p in zip(run.times, run.pressures))

    def track():
        return subprocess.run([str(exe), "track", str(path)], input=csv, capture_output=True, text=True, check=True)

    out = compare(track, rounds=1, label=f"[{label}] lateralline track, {len(run.times)} samples, wall time")
    res = out["result"]
    lines = [json.loads(line) for line in res.stdout.splitlines()]
    d_cli = max(float(np.abs(np.array(r["coefficients"]) - c).max()) for r, c in zip(lines, run.coeff_map))
    m = re.search(r"median ([\d.]+) ms, 95th percentile ([\d.]+) ms, max ([\d.]+) ms", res.stderr)
    out["info"].update(per_sample_median_ms=float(m[1]), per_sample_p95_ms=float(m[2]), per_sample_max_ms=float(m[3]), max_abs_diff_map=d_cli)
    assert d_cli < 1e-9


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
