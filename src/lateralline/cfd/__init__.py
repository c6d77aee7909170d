"""Viscous flow with OpenFOAM: meshes, cases, runs, readers and parallel sweeps (``lateralline cfd``).

A stage of its own between :mod:`lateralline.io` and :mod:`lateralline.offline`: it runs external programs
(OpenFOAM, gmsh) and writes case files; it reads results with :mod:`lateralline.io.openfoam` and writes
through :mod:`lateralline.io.files`.  OpenFOAM, gmsh, foamlib and dask are optional and imported only inside
the functions that need them (``pip install 'lateralline[cfd]'`` and ``apt-get install -y openfoam``).
The modules: ``geometry`` (outlines), ``mesh`` and ``ogrid`` (gmsh, blockMesh, checkMesh), ``foamdict`` and
``case`` (dictionaries), ``run`` and ``solve`` (solvers), ``read``, ``analysis`` (forces, convergence, limit
cycles), ``sweep`` (the resumable Dask sweep) and ``library`` (a scenario's library as a snapshot set).
"""

from .case import Flow, SteadyRANS, TransientLaminar
from .library import library_snapshots, run_library, shipped_library
from .mesh import Resolution, gmsh_mesh, resolution
from .read import read_fields
from .run import missing_requirements, require_openfoam
from .solve import solve_steady, solve_transient
from .sweep import BodyOutline, CaseSpec, library_cases, load_library, run_sweep

__all__ = [
    "Flow", "SteadyRANS", "TransientLaminar", "Resolution", "resolution", "gmsh_mesh", "solve_steady", "solve_transient",
    "read_fields", "BodyOutline", "CaseSpec", "library_cases", "run_sweep", "load_library", "run_library", "library_snapshots",
    "shipped_library", "require_openfoam", "missing_requirements",
]
