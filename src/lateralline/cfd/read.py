"""OpenFOAM results of our own cases as plain arrays, through the importer's reader (:mod:`lateralline.io.openfoam`).

Cell centres and volumes are computed from ``constant/polyMesh`` as OpenFOAM
does, velocity and kinematic pressure read from the time directories (binary
or ascii, foamlib) by :func:`lateralline.io.openfoam.read_time`. Pressure is
returned in Pa (``rho * p_kinematic``). The surface pressure is the value at
the wall faces of the ``body`` patch (its ``zeroGradient`` condition makes it
the wall-adjacent cell value), ordered like the mesh's wall polygon.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..constants import WATER_DENSITY
from ..errors import ModelFileError
from ..io.openfoam import _parse, read_polymesh, read_time, time_directories, wall_patch
from .analysis import stitch_restarts
from .geometry import points_inside
from .mesh import read_mesh_meta

__all__ = ["CaseFields", "read_fields", "read_probes", "boundary_flux", "read_cell_geometry", "wall_values_at", "PointInterpolator"]


@dataclass(frozen=True)
class CaseFields:
    """One time of a 2-D case as plain arrays (SI units, body frame).

    Parameters
    ----------
    time : float
        Time [s] (iteration number for a steady run).
    x, y : ndarray, shape (n,)
        Cell centres [m].
    area : ndarray, shape (n,)
        Cell areas [m^2] (volume / span): quadrature weights.
    u, v : ndarray, shape (n,)
        Velocity [m/s].
    p : ndarray, shape (n,)
        Pressure relative to the far field [Pa].
    wall_x, wall_y : ndarray, shape (m,)
        Wall face centres [m], face ``i`` between wall nodes ``i`` and ``i+1``.
    wall_p : ndarray, shape (m,)
        Surface pressure [Pa].
    wall_nodes : ndarray, shape (m, 2)
        The mesh's wall polygon [m] (counter-clockwise).
    rho : float
        Density used for the conversion [kg/m^3].
    """

    time: float
    x: np.ndarray
    y: np.ndarray
    area: np.ndarray
    u: np.ndarray
    v: np.ndarray
    p: np.ndarray
    wall_x: np.ndarray
    wall_y: np.ndarray
    wall_p: np.ndarray
    wall_nodes: np.ndarray
    rho: float


_GEOMETRY = {}


def _geometry(case):
    """Cell centres, volumes and the wall faces ordered like the mesh's wall polygon (cached per mesh in this process)."""
    owner = case / "constant" / "polyMesh" / "owner"
    if not owner.is_file():
        raise ModelFileError(f"{case}: no mesh (constant/polyMesh/owner missing)")
    key = (str(case.resolve()), owner.stat().st_mtime_ns)
    if key in _GEOMETRY:
        return _GEOMETRY[key]
    mesh = read_polymesh(case)
    if "body" not in mesh["patches"]:
        raise ModelFileError(f"{case}: mesh has no 'body' patch")
    wall = wall_patch(mesh, "body", str(case))
    meta = read_mesh_meta(case)
    if meta.get("wall"):  # the order of the mesh's wall polygon: face i between nodes i and i + 1
        from scipy.spatial import cKDTree

        nodes = np.asarray(meta["wall"], dtype=float)
        mid = 0.5 * (nodes + np.roll(nodes, -1, axis=0))
        if len(mid) == len(wall["z"]):
            _, idx = cKDTree(np.column_stack([wall["z"].real, wall["z"].imag])).query(mid)
            if len(set(idx.tolist())) == len(idx):
                wall = {**wall, **{k: wall[k][idx] for k in ("faces", "cells", "z")}}
    cc = mesh["cell_centres"]
    geo = {"x": cc[:, 0], "y": cc[:, 1], "area": mesh["cell_volumes"] / mesh["thickness"], "wall": wall,
           "wall_nodes": np.asarray(meta.get("wall", np.zeros((0, 2))), dtype=float)}
    _GEOMETRY.clear()  # one mesh at a time is enough (a sweep worker reads one case after another)
    _GEOMETRY[key] = geo
    return geo


def read_cell_geometry(case_dir):
    """Cell centres and areas of a 2-D mesh, and its wall faces.

    Parameters
    ----------
    case_dir : str or Path
        A meshed case (no results needed).

    Returns
    -------
    dict of str to ndarray
        ``x``, ``y`` (n,) cell centres [m]; ``area`` (n,) cell areas [m^2]
        (volume / span); ``wall_x``, ``wall_y`` (m,) wall face centres [m];
        ``wall_cells`` (m,) indices of the wall-adjacent cells.
    """
    geo = _geometry(Path(case_dir))
    w = geo["wall"]
    return {"x": geo["x"], "y": geo["y"], "area": geo["area"], "wall_x": w["z"].real, "wall_y": w["z"].imag, "wall_cells": w["cells"]}


def _rho(case, rho):
    if rho is not None:
        return float(rho)
    p = case / "constant" / "lateralline_case.json"
    return float(json.loads(p.read_text())["rho"]) if p.is_file() else WATER_DENSITY


def read_fields(case_dir, time=None, rho=None):
    """Velocity and pressure of one time of a case at the cell centres and on the wall.

    Parameters
    ----------
    case_dir : str or Path
        The case (run).
    time : float or str, optional
        Time directory to read (default the latest, not ``0``).
    rho : float, optional
        Density [kg/m^3] (default the one the case was written with).

    Returns
    -------
    CaseFields
        The fields (pressure in Pa).

    Raises
    ------
    ModelFileError
        No results, or a field file is missing or unreadable.
    """
    case = Path(case_dir)
    times = time_directories(case)
    if not times:
        raise ModelFileError(f"{case}: no results (no time directory other than 0)")
    if time is None:
        t, tdir = times[-1]
    else:
        match = [(t, d) for t, d in times if d.name == str(time) or np.isclose(t, float(time), rtol=1e-9, atol=1e-12)]
        if not match:
            raise ModelFileError(f"{case}: no time {time!r}; available {times[0][0]:g} ... {times[-1][0]:g}")
        t, tdir = match[0]
    geo = _geometry(case)
    r = _rho(case, rho)
    w = geo["wall"]
    f = read_time(tdir, len(geo["x"]), w, density=r)
    return CaseFields(time=t, x=geo["x"], y=geo["y"], area=geo["area"], u=f["u"][:, 0].copy(), v=f["u"][:, 1].copy(),
                      p=f["p"], wall_x=w["z"].real, wall_y=w["z"].imag, wall_p=f["wall_p"], wall_nodes=geo["wall_nodes"], rho=r)


def read_probes(case_dir, name="surfaceProbes", field="p", rho=None):
    """Time series of a probes function object (restarts concatenated, overlaps dropped).

    Parameters
    ----------
    case_dir : str or Path
        The case; its ``postProcessing/<name>/<start time>/<field>`` files are
        read (one per restart).
    name : str
        Name of the ``probes`` or ``patchProbes`` function object in
        ``system/controlDict``.
    field : str
        Field name (``p`` is converted to Pa).
    rho : float, optional
        Density [kg/m^3] (default the case's).

    Returns
    -------
    t : ndarray, shape (T,)
        Times [s].
    points : ndarray, shape (M, 3)
        Probe locations [m].
    values : ndarray, shape (T, M)
        Values (Pa for p).
    """
    case = Path(case_dir)
    base = case / "postProcessing" / name
    files = [f for d in sorted(base.glob("*"), key=lambda d: float(d.name)) if d.is_dir()
             for f in sorted(d.glob(f"{field}")) + sorted(d.glob(f"{field}_*"))] if base.is_dir() else []
    pts, chunks = None, []
    for f in files:
        text = f.read_text()
        locs = re.findall(r"^# Probe \d+ \(([^)]*)\)", text, re.M)
        pts = np.array([[float(c) for c in s.split()] for s in locs])
        data = np.loadtxt(f, comments="#", ndmin=2)
        if data.size:
            chunks.append((data[0, 0], f.stat().st_mtime, data))
    if not chunks:
        raise ModelFileError(f"{case}: probe output postProcessing/{name} is empty")
    data = stitch_restarts(chunks)
    ts, vals = [data[:, 0]], [data[:, 1:]]
    scale = _rho(case, rho) if field == "p" else 1.0
    return np.concatenate(ts), pts, scale * np.vstack(vals)


def boundary_flux(case_dir, time=None):
    """Volume flux through each patch (sum of ``phi``), to check mass conservation.

    Parameters
    ----------
    case_dir : str or Path
        The case.
    time : float or str, optional
        Time directory (default the latest).

    Returns
    -------
    dict of str to float
        Net outward flux [m^3/s] per patch (``empty`` patches omitted).
    """
    case = Path(case_dir)
    times = time_directories(case)
    if not times:
        raise ModelFileError(f"{case}: no results")
    tdir = times[-1][1] if time is None else case / str(time)
    phi = _parse(tdir / "phi", field=True)
    out = {}
    for name, pf in phi.boundary_field.items():
        if pf.get("type") == "empty" or "value" not in pf:
            continue
        out[name] = float(np.sum(np.asarray(pf["value"], dtype=float)))
    return out


def wall_values_at(wall_nodes, face_values, points):
    """Interpolate wall-face values at surface points, linearly in arc length along the wall.

    Parameters
    ----------
    wall_nodes : ndarray, shape (m, 2)
        Wall polygon [m]; face ``i`` joins nodes ``i`` and ``i + 1`` (mod m).
    face_values : ndarray, shape (m,) or (k, m)
        Values at the face centres (mid-points).
    points : ndarray, shape (M, 2)
        Surface points [m]; each is projected onto the nearest wall segment.

    Returns
    -------
    ndarray, shape (M,) or (k, M)
        Interpolated values.
    """
    nodes = np.asarray(wall_nodes, dtype=float)
    pts = np.asarray(points, dtype=float).reshape(-1, 2)
    a, b = nodes, np.roll(nodes, -1, axis=0)
    d = b - a
    seg = np.hypot(d[:, 0], d[:, 1])
    s0 = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    total = float(seg.sum())
    rel = pts[:, None, :] - a[None, :, :]
    t = np.clip(np.einsum("pmk,mk->pm", rel, d) / np.maximum(seg**2, 1e-300), 0.0, 1.0)
    dist = np.hypot(*(rel - t[..., None] * d[None]).transpose(2, 0, 1))
    j = np.argmin(dist, axis=1)
    sp = s0[j] + t[np.arange(len(pts)), j] * seg[j]
    smid = s0 + 0.5 * seg
    fv = np.atleast_2d(np.asarray(face_values, dtype=float))
    xs = np.concatenate([smid - total, smid, smid + total])
    out = np.array([np.interp(sp, xs, np.tile(row, 3)) for row in fv])
    return out[0] if np.ndim(face_values) == 1 else out


class PointInterpolator:
    """Linear interpolation from scattered cell centres (plus wall faces) onto fixed points.

    The Delaunay triangulation and barycentric weights are computed once, so
    interpolating many snapshots costs one sparse product each. Points inside
    the body or outside the triangulated region get NaN.

    Parameters
    ----------
    fields : CaseFields
        Supplies the cell centres, wall face centres and the wall polygon.
    px, py : ndarray, shape (P,)
        Target points [m].
    """

    def __init__(self, fields, px, py):
        from scipy.spatial import Delaunay

        self.px, self.py = np.ravel(px).astype(float), np.ravel(py).astype(float)
        src = np.column_stack([np.concatenate([fields.x, fields.wall_x]), np.concatenate([fields.y, fields.wall_y])])
        self.n_cells, self.n_wall = len(fields.x), len(fields.wall_x)
        tri = Delaunay(src)
        pts = np.column_stack([self.px, self.py])
        simp = tri.find_simplex(pts)
        self.valid = simp >= 0
        if len(fields.wall_nodes):
            self.valid &= ~points_inside(fields.wall_nodes, self.px, self.py)
        s = np.where(self.valid, simp, 0)
        T = tri.transform[s]
        b = np.einsum("ijk,ik->ij", T[:, :2, :], pts - T[:, 2, :])
        self.weights = np.column_stack([b, 1.0 - b.sum(axis=1)])
        self.vertices = tri.simplices[s]

    def __call__(self, cell_values, wall_values=None):
        """Interpolate one or several fields.

        Parameters
        ----------
        cell_values : ndarray, shape (n_cells,) or (k, n_cells)
            Values at the cell centres.
        wall_values : ndarray, shape (n_wall,) or (k, n_wall), optional
            Values at the wall faces (default 0: the no-slip velocity).

        Returns
        -------
        ndarray, shape (P,) or (k, P)
            Interpolated values, NaN inside the body or outside the mesh.
        """
        cv = np.atleast_2d(np.asarray(cell_values, dtype=float))
        wv = np.zeros((cv.shape[0], self.n_wall)) if wall_values is None else np.atleast_2d(np.asarray(wall_values, float))
        allv = np.hstack([cv, wv])
        out = np.einsum("kpj,pj->kp", allv[:, self.vertices], self.weights)
        out[:, ~self.valid] = np.nan
        return out[0] if np.ndim(cell_values) == 1 else out
