"""Viscous flow with OpenFOAM: meshes, cases, runs, readers and parallel sweeps.

OpenFOAM, gmsh, foamlib and dask are optional and imported only inside the
functions that need them (``pip install 'lateralline[cfd]'`` and
``apt-get install -y openfoam``).
"""
