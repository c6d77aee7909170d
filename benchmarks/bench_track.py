"""Benchmark: live estimation latency, `Estimator.update` and `lateralline track` end to end.

Run:  OPENBLAS_NUM_THREADS=1 python benchmarks/bench_track.py
For the default Joukowski robot (4 sensors) and the tutorial's six-sensor 25 cm foil: builds the model
file, records the 10 s chapter-4 stream (201 samples at 20 Hz) with `run_estimation_study`, then times
(a) `Estimator(load_model(path))`, (b) `Estimator.update` per sample, (c) `lateralline track` on the recorded CSV
in a subprocess: the per-sample latency it reports (parse, filter, posterior, JSON) and the wall time of
the whole command (start-up and model loading included). Prints a Markdown table and the largest
difference between the live and the batch MAP coefficients and alpha.
"""

from __future__ import annotations

import json
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lateralline import Estimator, build_model, load_model, load_scenario, run_estimation_study, save_model

ROBOTS = {
    "joukowski (4 sensors)": ("joukowski", []),
    "tutorial foil (6 sensors)": ("joukowski", ["body.chord_m=0.25", "body.thickness_m=0.04",
                                                "sensors.angles_deg=[150, 160, 170, 190, 200, 210]", "sensors.noise_pa=4"]),
}


def _stats(ms):
    ms = np.asarray(ms)
    return f"{np.median(ms):.2f} / {np.percentile(ms, 95):.2f} / {ms.max():.2f}"


def main():
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}, OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}")
    exe = Path(sys.executable).parent / "lateralline"
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for label, (source, overrides) in ROBOTS.items():
            sc = load_scenario(source, overrides)
            path = Path(tmp) / "model.nc"
            save_model(build_model(sc), path)
            study = run_estimation_study(sc)
            run = study.run
            tic = time.perf_counter()
            est = Estimator(load_model(path))
            t_load = time.perf_counter() - tic
            lat, d_map, d_alpha = [], 0.0, 0.0
            for rep in range(3):
                est.reset()
                for k, (t, p) in enumerate(zip(run.times, run.pressures)):
                    tic = time.perf_counter()
                    e = est.update(t, p)
                    lat.append((time.perf_counter() - tic) * 1e3)
                    d_map = max(d_map, float(np.abs(e.coefficients - run.coeff_map[k]).max()))
                    d_alpha = max(d_alpha, abs(e.alpha - run.alpha_est[k]))
            csv = "".join(",".join(repr(float(x)) for x in [t, *p]) + "\n" for t, p in zip(run.times, run.pressures))
            tic = time.perf_counter()
            res = subprocess.run([str(exe), "track", str(path)], input=csv, capture_output=True, text=True, check=True)
            t_cli = time.perf_counter() - tic
            out = [json.loads(line) for line in res.stdout.splitlines()]
            d_cli = max(float(np.abs(np.array(r["coefficients"]) - c).max()) for r, c in zip(out, run.coeff_map))
            m = re.search(r"median ([\d.]+) ms, 95th percentile ([\d.]+) ms, max ([\d.]+) ms", res.stderr)
            rows.append((label, t_load * 1e3, _stats(lat), f"{m[1]} / {m[2]} / {m[3]}", t_cli, float(np.median(run.update_seconds) * 1e3),
                         max(d_map, d_cli), np.degrees(d_alpha)))
    print("\n| robot | load model file | `Estimator.update` median / p95 / max | `lateralline track` per sample median / p95 / max "
          "| `track` wall time, 201 samples | batch filter step (median) | max abs diff MAP, live vs batch | max abs diff alpha |")
    print("|---|---|---|---|---|---|---|---|")
    for label, load, upd, cli, wall, batch, dmap, dalpha in rows:
        print(f"| {label} | {load:.0f} ms | {upd} ms | {cli} ms | {wall:.2f} s | {batch:.2f} ms | {dmap:.1e} | {dalpha:.1e} deg |")


if __name__ == "__main__":
    main()
