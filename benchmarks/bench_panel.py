"""Benchmark: a 231-snapshot library for a 200-panel body on a 10^4-point field grid.

Run:  python benchmarks/bench_panel.py
Times (median of 5) the panel solve (resampling, influence matrix, LU, two basis
solutions) and the library build (inside/outside mask, the three basis fields at
the fluid points, 231 linear combinations, surface probes) for a NACA 0012 robot
with chord 0.192 m on a 141 x 71 grid (10 011 points, ~9 400 in the fluid).
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from lateralline.bodies import naca4, panel_body
from lateralline.flow import FieldGrid, generate_library, parameter_grid


def _median_time(fn, repeat=5):
    times = []
    for _ in range(repeat):
        tic = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - tic)
    return float(np.median(times)), out


def main():
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}")
    contour = naca4("NACA0012")
    t_body, body = _median_time(lambda: panel_body(contour, 200, chord=0.192))
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, 141, 71)
    speed, alpha = parameter_grid()
    probes = np.radians(np.arange(0.0, 360.0, 1.0))
    t_lib, snaps = _median_time(lambda: generate_library(body, grid, speed, alpha, probes))
    print(f"panel solve (200 panels): {t_body * 1e3:.0f} ms; library of {snaps.n_snapshots} snapshots x "
          f"{snaps.n_points} fluid points ({grid.nx * grid.ny} grid points) + {probes.size} probes: {t_lib * 1e3:.0f} ms; "
          f"total {(t_body + t_lib) * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
