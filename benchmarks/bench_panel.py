"""Benchmark: a 231-snapshot library for a 200-panel body on a 10^4-point field grid.

Run:  pytest benchmarks/bench_panel.py [--smoke]     (or: python benchmarks/bench_panel.py [--smoke])
Times the panel solve (resampling, influence matrix, LU, two basis solutions)
and the library build (inside/outside mask, the three basis fields at the
fluid points, 231 linear combinations, surface probes) for a NACA 0012 robot
with chord 0.192 m on a 141 x 71 grid (10 011 points, ~9 400 in the fluid);
smoke mode: 41 x 21.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from lateralline.bodies import naca4, panel_body
from lateralline.flow import FieldGrid, generate_library, parameter_grid


@pytest.fixture(scope="module")
def body():
    return panel_body(naca4("NACA0012"), 200, chord=0.192)


def test_panel_solve(compare):
    contour = naca4("NACA0012")
    compare(lambda: panel_body(contour, 200, chord=0.192), rounds=5, label="panel solve, NACA 0012, 200 panels")


def test_panel_library(compare, smoke, body):
    nx, ny = (41, 21) if smoke else (141, 71)
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, nx, ny)
    speed, alpha = parameter_grid()
    probes = np.radians(np.arange(0.0, 360.0, 1.0))
    out = compare(lambda: generate_library(body, grid, speed, alpha, probes), rounds=5,
                  label=f"library of 231 snapshots, 200-panel body, {nx} x {ny} grid + 360 probes")
    out["info"].update(fluid_points=out["result"].n_points, grid_points=nx * ny)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
