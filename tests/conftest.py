"""Test-session set-up and the fixtures many test files share.

One BLAS thread: the suite's matrices are small, and on a shared two-core
machine OpenBLAS's default threads make each SVD ten times slower.

Shared, built once per session: the default Joukowski foil, a small
potential-flow library over the thesis' flow conditions (231 snapshots,
21 x 11 field grid over [-L, L] x [-L/2, L/2], surface probes every 5 deg)
and its POD.  Files that need another library build their own, saying why.

What a test needs beyond the test extra's core (an optional package, OpenFOAM,
the shared Nek5000 data) it names with ``@pytest.mark.requires("name", ...)``;
:data:`REQUIREMENTS` says, in this one place, how each is found, and a test
whose requirement is missing is skipped with the reason (xarray's
``requires_*`` markers).
"""

import importlib.util
import os
import shutil

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from lateralline.bodies import joukowski_foil  # noqa: E402
from lateralline.flow import FieldGrid, generate_library, parameter_grid  # noqa: E402
from lateralline.pod import POD  # noqa: E402


def _modules(*names):
    """None when every module is importable, else what to install."""
    missing = [n for n in names if importlib.util.find_spec(n) is None]
    return None if not missing else f"{', '.join(missing)} (pip install -e '.[test]')"


def _openfoam():
    return None if shutil.which("blockMesh") and shutil.which("icoFoam") else "OpenFOAM (apt-get install -y openfoam)"


def _cfd():
    from lateralline.cfd.run import missing_requirements

    return "; ".join(missing_requirements()) or None


def _nek5000():
    from lateralline.errors import ModelFileError
    from lateralline.studies.wake import find_nek5000

    try:
        path = find_nek5000()
    except ModelFileError as exc:
        return f"the Nek5000 data ({exc})"
    return None if path.exists() else f"the Nek5000 data ({path} is not there)"


#: Requirement name -> a function returning what is missing (None when it is there).
REQUIREMENTS = {
    "sphinx": lambda: _modules("sphinx", "numpydoc", "myst_parser"),
    "filterpy": lambda: _modules("filterpy"),
    "stonesoup": lambda: _modules("stonesoup"),
    "foamlib": lambda: _modules("foamlib"),
    "dask": lambda: _modules("dask", "distributed", "zarr"),
    "openfoam": _openfoam,
    "cfd": _cfd,  # OpenFOAM, gmsh, foamlib and dask.distributed: a CFD run
    "nek5000": _nek5000,
}


def pytest_configure(config):
    config.addinivalue_line("markers", "requires(*names): skip unless each is there (tests/conftest.py REQUIREMENTS)")


def pytest_collection_modifyitems(config, items):
    found = {}
    for item in items:
        for mark in item.iter_markers("requires"):
            for name in mark.args:
                if name not in found:
                    found[name] = REQUIREMENTS[name]()
                if found[name]:
                    item.add_marker(pytest.mark.skip(reason=f"needs {found[name]}"))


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
