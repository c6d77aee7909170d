"""Test-session set-up and the fixtures many test files share.

One BLAS thread: the suite's matrices are small, and on a shared two-core
machine OpenBLAS's default threads make each SVD ten times slower.

Shared, built once per session: the default Joukowski foil, a small
potential-flow library over the thesis' flow conditions (231 snapshots,
21 x 11 field grid over [-L, L] x [-L/2, L/2], surface probes every 5 deg)
and its POD.  Files that need another library build their own, saying why.
"""

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from lateralline.bodies import joukowski_foil  # noqa: E402
from lateralline.flow import FieldGrid, generate_library, parameter_grid  # noqa: E402
from lateralline.pod import POD  # noqa: E402

#: The thesis' sensor angles on the foil [deg].
THESIS_SENSORS_DEG = (160.0, 170.0, 190.0, 200.0)


@pytest.fixture(scope="session")
def foil():
    """The default 19.2 cm x 3.8 cm Joukowski foil."""
    return joukowski_foil()


@pytest.fixture(scope="session")
def foil_library(foil):
    """231 potential-flow snapshots (Q 0.2..0.4 m/s, alpha -20..20 deg), 21 x 11 grid, probes every 5 deg."""
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, 21, 11)
    speed, alpha = parameter_grid()
    return generate_library(foil, grid, speed, alpha, np.radians(np.arange(0.0, 360.0, 5.0)))


@pytest.fixture(scope="session")
def foil_pod(foil_library):
    """The `components` POD of :func:`foil_library` (two modes are exact)."""
    return POD("components").fit(foil_library)
