"""VTK files (``.vtu``, legacy ``.vtk``) through meshio, one snapshot per file (e.g. ``foamToVTK`` output).

Fields given at the mesh points are read at the points (scattered, no
weights: a point has no area of its own); fields given on the cells are read
at the cell centroids, with the cell areas as quadrature weights.  2-D cells
(triangles, quads, polygons) use their own area and centroid; cells of a
one-cell-thick extruded 2-D mesh (hexahedra, wedges, as ``foamToVTK`` writes
them) use their first face, the bottom polygon, projected on the (x, y)
plane.  The velocity is the vector ``U`` (or ``velocity``; 2 or 3
components) or the scalars ``u``, ``v``; the pressure ``p``, if present, is
taken as it is [Pa] unless ``density`` is given, which converts a kinematic
pressure (OpenFOAM's ``p`` of incompressible solvers, [m^2/s^2]) to Pa.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from .checked import reads_file, snapshot_set

__all__ = ["read_vtk", "polygon_area_centroid"]

#: Cell types whose first nodes form the bottom polygon of an extruded 2-D cell, and its node count.
_BOTTOM = {"triangle": 3, "quad": 4, "hexahedron": 4, "wedge": 3}


def polygon_area_centroid(xy):
    """Area and centroid of polygons by the shoelace formula.

    Parameters
    ----------
    xy : numpy.ndarray, shape (C, n, 2)
        C polygons of n vertices each, in order [m].

    Returns
    -------
    area : numpy.ndarray, shape (C,)
        Unsigned areas [m^2].
    centroid : numpy.ndarray, shape (C, 2)
        Area centroids [m].
    """
    x, y = xy[..., 0], xy[..., 1]
    xn, yn = np.roll(x, -1, axis=1), np.roll(y, -1, axis=1)
    cross = x * yn - xn * y
    a = 0.5 * cross.sum(axis=1)
    safe = np.where(a != 0, a, 1.0)
    cx = ((x + xn) * cross).sum(axis=1) / (6.0 * safe)
    cy = ((y + yn) * cross).sum(axis=1) / (6.0 * safe)
    return np.abs(a), np.column_stack([cx, cy])


def _velocity(where, data, names):
    for key in (names.get("U"), "U", "velocity", "Velocity"):
        if key and key in data:
            vec = np.asarray(data[key], dtype=float)
            if vec.ndim != 2 or vec.shape[1] < 2:
                raise ModelFileError(f"{where}: field {key!r} has shape {vec.shape}, expected (n, 2) or (n, 3)")
            return vec[:, 0], vec[:, 1]
    u, v = names.get("u", "u"), names.get("v", "v")
    if u in data and v in data:
        return np.asarray(data[u], dtype=float).ravel(), np.asarray(data[v], dtype=float).ravel()
    return None


@reads_file("""
    If the file cannot be read, has no velocity field (the message lists
    the fields found) or mixes cell blocks without areas.
""")
def read_vtk(path, extra=None, names=None, density=None):
    """One snapshot from a VTK file.

    Parameters
    ----------
    path : str or pathlib.Path
        ``.vtu`` or ``.vtk``.
    extra : dict, optional
        Flow parameters of the snapshot (``speed``, ``alpha``, ``times``, shape (1,)).
    names : dict, optional
        ``{"U": ..., "u": ..., "v": ..., "p": ...}``: the file's field names if not these.
    density : float, optional
        Multiplies ``p`` (a kinematic pressure) into Pa [kg/m^3].
    """
    try:
        import meshio
    except ImportError:
        raise ModelFileError("reading VTK files needs meshio: pip install 'lateralline[io]' (or [cfd])") from None

    path = Path(path)
    where = repr(str(path))
    names = dict(names or {})
    said = io.StringIO()
    try:
        with contextlib.redirect_stdout(said), contextlib.redirect_stderr(said), warnings.catch_warnings():
            warnings.simplefilter("ignore")  # meshio prints and warns on its own: only the one line below is said
            mesh = meshio.read(path)
    except (Exception, SystemExit) as exc:  # meshio raises many types (ReadError, ValueError, struct.error...), sys.exit on an empty file
        text = str(exc) if not isinstance(exc, SystemExit) else said.getvalue()
        reason = text.strip().splitlines()[0] if text.strip() else ""
        raise ModelFileError(f"{where}: not a readable VTK file ({type(exc).__name__}{': ' + reason if reason else ''})") from None
    pkey = names.get("p", "p")
    uv = _velocity(where, mesh.point_data, names)
    if uv is not None:
        pts = np.asarray(mesh.points, dtype=float)
        field_points, weights = pts[:, 0] + 1j * pts[:, 1], None
        p = mesh.point_data.get(pkey)
    else:
        cells = {k: np.concatenate([np.asarray(b).reshape(len(b), -1) for b in v]) for k, v in mesh.cell_data.items()}
        uv = _velocity(where, cells, names)
        if uv is None:
            found = sorted(set(mesh.point_data) | set(mesh.cell_data))
            raise ModelFileError(f"{where}: no velocity field (U, velocity, or u and v); fields found: {', '.join(found) or 'none'}")
        areas, centres = [], []
        for block in mesh.cells:
            n = _BOTTOM.get(block.type)
            if block.type == "polygon" or (n is None and block.data.ndim == 2 and block.dim == 2):
                n = block.data.shape[1]
            if n is None:
                raise ModelFileError(f"{where}: cells of type {block.type!r} have no area here; write a 2-D mesh or point data")
            a, c = polygon_area_centroid(np.asarray(mesh.points)[block.data[:, :n], :2])
            areas.append(a)
            centres.append(c)
        c = np.concatenate(centres)
        field_points, weights = c[:, 0] + 1j * c[:, 1], np.concatenate(areas)
        p = cells.get(pkey)
    p = None if p is None else np.asarray(p, dtype=float).ravel() * (1.0 if density is None else float(density))
    u, v = uv
    return snapshot_set(
        where, field_points=field_points, weights=weights, u=u[None], v=v[None], p=None if p is None else p[None],
        attrs={"source": f"VTK ({path.suffix})"}, **dict(extra or {}),
    )
