"""OpenFOAM case directories through foamlib: each time directory a snapshot, one wall patch as surface data.

Files are parsed by foamlib (the maintained pure-Python reader of OpenFOAM's
ascii and binary files: ``pip install foamlib``); no OpenFOAM installation is
needed to read.  The cell centres and volumes are computed from
``constant/polyMesh`` with OpenFOAM's own decomposition (face centres and
areas from triangles about the face's point average; cells as pyramids on
their faces about the average of the face centres,
``primitiveMeshFaceCentresAndAreas`` / ``primitiveMeshCellCentresAndVols``),
so they equal what ``postProcess -funcs '(writeCellCentres
writeCellVolumes)'`` writes.  A 2-D case (one cell thick, ``empty`` front and
back) gives scattered points at the cell centres with the cell areas
(volume / thickness) [m^2] as weights.

Surface data: the faces of one wall patch (``patch=``; default ``body`` if it
exists, else the first wall patch) are the probes, ordered
along the wall (faces chained through their shared points; a closed wall
counter-clockwise from the face nearest the +x direction), with their
centres as ``probe_z``, the arc length along them as ``probe_arc`` and
``probe_theta = 2 pi arc / perimeter``.  The wall pressure is the patch value
where the file stores one, else (``zeroGradient``) the wall cell's; the wall
velocity is the patch value, zero for ``noSlip``.  Incompressible solvers
store the kinematic pressure [m^2/s^2]: it is multiplied by ``density``
[kg/m^3] to give Pa.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ..constants import WATER_DENSITY
from ..errors import ConfigError, ModelFileError
from .checked import snapshot_set

__all__ = ["time_directories", "polymesh_geometry", "read_polymesh", "wall_patch", "read_time", "iter_case"]


def _foamlib():
    try:
        import foamlib
    except ImportError:
        raise ConfigError("reading OpenFOAM cases needs foamlib: pip install foamlib (or lateralline[io])") from None
    return foamlib


#: a list of OpenFOAM's own layout: its length alone on a line, the opening parenthesis on the next
_LIST = re.compile(rb"^[ \t]*(\d+)[ \t]*\r?\n[ \t]*\(", re.MULTILINE)


def _check_lists(path):
    """Refuse a file whose lists declare more entries than it holds or never close (truncated), before any parsing.

    A truncated or huge-count file would otherwise keep foamlib's parser busy
    for minutes.  Each list written as ``N`` on a line and ``(`` on the next
    needs at least 2 bytes per entry in ascii (4 in binary) and, in ascii,
    its closing parenthesis.

    Raises
    ------
    ModelFileError
        Naming the file and the list's declared length.
    """
    data = path.read_bytes()
    where = repr(str(path))
    binary = re.search(rb"format\s+binary\s*;", data[:4096]) is not None
    depth = None
    for m in _LIST.finditer(data):
        n, start = int(m.group(1)), m.end() - 1
        rest = len(data) - start
        if n * (4 if binary else 2) > rest:
            raise ModelFileError(f"{where}: a list declares {n} entries but only {rest} bytes follow (truncated or not an OpenFOAM file)")
        if binary or n == 0:
            continue
        if depth is None:
            b = np.frombuffer(data, dtype=np.uint8)
            depth = np.cumsum((b == ord("(")).astype(np.int64) - (b == ord(")")))
        base = depth[start] - 1
        if not np.any(depth[start:] == base):
            raise ModelFileError(f"{where}: the list of {n} entries never closes (the file is truncated)")


def _parse(path, field=False):
    if not path.is_file():
        raise ModelFileError(f"{str(path)!r}: missing")
    fl = _foamlib()
    _check_lists(path)
    try:
        if not field:
            return fl.FoamFile(path)[None]
        parsed = fl.FoamFieldFile(path)
        parsed.internal_field, parsed.boundary_field, parsed.dimensions  # noqa: B018  (foamlib parses lazily: force it here)
        return parsed
    except Exception as exc:  # foamlib's parse errors are of several types
        text = str(exc).strip()
        reason = f"{type(exc).__name__}: {text.splitlines()[0][:200]}" if text else type(exc).__name__
        raise ModelFileError(f"{str(path)!r}: not a readable OpenFOAM file ({reason})") from None


def time_directories(case, include_zero=False):
    """Numeric time directories of a case, by increasing time.

    Parameters
    ----------
    case : str or pathlib.Path
        The case directory.
    include_zero : bool
        Include the initial condition (time 0).

    Returns
    -------
    list of (float, pathlib.Path)
    """
    out = []
    for d in Path(case).iterdir():
        if d.is_dir() and re.fullmatch(r"[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?", d.name):
            t = float(d.name)
            if t != 0.0 or include_zero:
                out.append((t, d))
    return sorted(out)


def polymesh_geometry(points, faces, owner, neighbour):
    """Face centres and area vectors, cell centres and volumes, as OpenFOAM computes them.

    Parameters
    ----------
    points : numpy.ndarray, shape (n_points, 3)
        Mesh points [m].
    faces : sequence of int arrays
        Point indices of each face (any sizes).
    owner : numpy.ndarray of int, shape (n_faces,)
        Owner cell of each face.
    neighbour : numpy.ndarray of int, shape (n_internal_faces,)
        Neighbour cell of each internal face.

    Returns
    -------
    face_centres : numpy.ndarray, shape (n_faces, 3)
    face_areas : numpy.ndarray, shape (n_faces, 3)
        Area vectors [m^2] (pointing out of the owner).
    cell_centres : numpy.ndarray, shape (n_cells, 3)
    cell_volumes : numpy.ndarray, shape (n_cells,)
        [m^3]
    """
    points = np.asarray(points, dtype=float)
    owner = np.asarray(owner, dtype=np.int64)
    neighbour = np.asarray(neighbour, dtype=np.int64)
    nf = len(faces)
    fc = np.empty((nf, 3))
    fa = np.empty((nf, 3))
    sizes = np.fromiter((len(f) for f in faces), dtype=np.int64, count=nf)
    for n in np.unique(sizes):
        idx = np.flatnonzero(sizes == n)
        p = points[np.array([faces[i] for i in idx], dtype=np.int64)]  # (F, n, 3)
        if n == 3:
            fc[idx] = p.mean(axis=1)
            fa[idx] = 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])
            continue
        centre = p.mean(axis=1)
        nxt = np.roll(p, -1, axis=1)
        c = p + nxt + centre[:, None, :]
        tri = np.cross(nxt - p, centre[:, None, :] - p)
        a = np.linalg.norm(tri, axis=2)
        sum_a = a.sum(axis=1)
        ok = sum_a > 1e-300
        fc[idx] = np.where(ok[:, None], (a[..., None] * c).sum(axis=1) / np.where(ok, 3.0 * sum_a, 1.0)[:, None], centre)
        fa[idx] = np.where(ok[:, None], 0.5 * tri.sum(axis=1), 0.0)
    n_cells = int(max(owner.max(initial=-1), neighbour.max(initial=-1))) + 1
    internal = neighbour.size
    est = np.zeros((n_cells, 3))
    count = np.zeros(n_cells)
    np.add.at(est, owner, fc)
    np.add.at(count, owner, 1.0)
    np.add.at(est, neighbour, fc[:internal])
    np.add.at(count, neighbour, 1.0)
    est /= count[:, None]
    vol = np.zeros(n_cells)
    ctr = np.zeros((n_cells, 3))
    for cells, faces_of, sign in ((owner, slice(None), 1.0), (neighbour, slice(0, internal), -1.0)):
        f_c, f_a = fc[faces_of], fa[faces_of]
        pyr3 = sign * np.einsum("ij,ij->i", f_a, f_c - est[cells])
        pc = 0.75 * f_c + 0.25 * est[cells]
        np.add.at(vol, cells, pyr3)
        np.add.at(ctr, cells, pyr3[:, None] * pc)
    ctr /= np.where(np.abs(vol) > 1e-300, vol, 1.0)[:, None]
    return fc, fa, ctr, vol / 3.0


def read_polymesh(case):
    """The mesh of a case: geometry, patches and whether it is 2-D.

    Parameters
    ----------
    case : pathlib.Path
        The case directory.

    Returns
    -------
    dict
        ``points``, ``faces``, ``face_centres``, ``cell_centres``, ``cell_volumes``,
        ``owner``, ``patches`` (name -> dict with ``type``, ``startFace``,
        ``nFaces``), ``thickness`` [m] (extent in z).

    Raises
    ------
    ModelFileError
        If a mesh file is missing or unreadable, or the case is not 2-D.
    """
    mesh = case / "constant" / "polyMesh"
    points = np.asarray(_parse(mesh / "points"), dtype=float)
    faces = _parse(mesh / "faces")
    owner = np.asarray(_parse(mesh / "owner"), dtype=np.int64)
    if isinstance(faces, tuple) and len(faces) == 2:  # binary faceCompactList: (offsets, point ids)
        offsets, ids = (np.asarray(a, dtype=np.int64) for a in faces)
        faces = np.split(ids, offsets[1:-1])
    neighbour = np.asarray(_parse(mesh / "neighbour"), dtype=np.int64)
    boundary = _parse(mesh / "boundary")
    patches = {name: dict(d) for name, d in (boundary.items() if isinstance(boundary, dict) else boundary)}
    if points.ndim != 2 or points.shape[1] != 3 or len(faces) != owner.size:
        raise ModelFileError(f"{str(mesh)!r}: inconsistent mesh ({len(faces)} faces, {owner.size} owners, points {points.shape})")
    if not any(d.get("type") == "empty" for d in patches.values()):
        raise ModelFileError(f"{str(case)!r}: not a 2-D case (no 'empty' patch); snapshot sets hold 2-D fields")
    fc, _, cc, vol = polymesh_geometry(points, faces, owner, neighbour)
    return {"points": points, "faces": faces, "face_centres": fc, "cell_centres": cc, "cell_volumes": vol, "owner": owner, "patches": patches,
            "thickness": float(np.ptp(points[:, 2]))}


def _wall_order(edges, z):
    """Order the wall faces along the wall: chained through shared points, counter-clockwise on a closed wall.

    ``edges`` (F, 2) are the point ids of each face's edge in the lower z
    plane, ``z`` (F,) the face centres.  An open wall starts at an end; a
    closed one at the face nearest the +x direction from the centroid.
    Returns the order, the arc length of each face centre from the first
    [m] and the surface parameter ``2 pi arc / length``.
    """
    by_point = {}
    for i, (a, b) in enumerate(edges):
        by_point.setdefault(int(a), []).append(i)
        by_point.setdefault(int(b), []).append(i)
    ends = [i for i, (a, b) in enumerate(edges) if len(by_point[int(a)]) == 1 or len(by_point[int(b)]) == 1]
    closed = not ends
    start = int(np.argmin(np.abs(np.angle(z - z.mean())))) if closed else ends[0]
    order, seen, current = [start], {start}, start
    while True:
        nxt = [j for q in edges[current] for j in by_point[int(q)] if j not in seen]
        if not nxt:
            break
        current = nxt[0]
        order.append(current)
        seen.add(current)
    if len(order) != len(z):  # not one chain (several walls in one patch): fall back to the angle about the centroid
        order = list(np.argsort(np.mod(np.angle(z - z.mean()), 2 * np.pi), kind="stable"))
        closed = True
    order = np.array(order)
    zo = z[order]
    if closed and len(zo) > 2:
        area = 0.5 * np.sum(zo.real * np.roll(zo.imag, -1) - np.roll(zo.real, -1) * zo.imag)
        if area < 0:
            order = np.concatenate([order[:1], order[1:][::-1]])
            zo = z[order]
    steps = np.abs(np.diff(zo))
    arc = np.concatenate([[0.0], np.cumsum(steps)])
    length = arc[-1] + (abs(zo[-1] - zo[0]) if closed else 0.0)
    return order, arc, 2 * np.pi * arc / (length if length > 0 else 1.0)


def _patch_values(field, name, cell_values, cells, where):
    """Values on the patch faces: the stored ones, zero for noSlip, else the wall cells' (zeroGradient)."""
    entry = dict(field.boundary_field[name]) if name in field.boundary_field else {}
    want = (cells.size,) + cell_values.shape[1:]
    if "value" in entry:
        v = np.asarray(entry["value"], dtype=float)
        v = np.broadcast_to(v, want).copy() if v.shape in ((), cell_values.shape[1:]) else v
        if v.shape != want:
            raise ModelFileError(f"{where}: patch {name!r} has {v.shape} values for {cells.size} faces")
        return v
    if entry.get("type") == "noSlip":
        return np.zeros(want)
    return cell_values[cells]


def wall_patch(mesh, patch=None, where="case"):
    """The faces of one wall patch, ordered along the wall (see the module notes).

    Parameters
    ----------
    mesh : dict
        As :func:`read_polymesh` returns it.
    patch : str, optional
        The patch (default ``body`` if it is a wall, else the first wall patch).
    where : str
        The case, for messages.

    Returns
    -------
    dict
        ``name``; ``faces``, ``cells`` (F,) face and wall-cell indices in wall
        order; ``z`` (F,) complex face centres [m]; ``arc`` (F,) arc length
        from the first face [m]; ``theta`` (F,) ``2 pi arc / perimeter``.

    Raises
    ------
    ModelFileError
        If the patch does not exist (or there is no wall patch).
    """
    walls = [n for n, d in mesh["patches"].items() if d.get("type") == "wall"]
    name = patch or ("body" if "body" in walls else (walls[0] if walls else None))
    if name is None or name not in mesh["patches"]:
        raise ModelFileError(f"{where!r}: no wall patch {patch!r}; patches: {', '.join(mesh['patches'])}")
    info = mesh["patches"][name]
    faces = np.arange(int(info["startFace"]), int(info["startFace"]) + int(info["nFaces"]))
    wz = mesh["face_centres"][faces, 0] + 1j * mesh["face_centres"][faces, 1]
    z_mid = mesh["points"][:, 2].min() + 0.5 * mesh["thickness"]
    edges = np.array([[q for q in mesh["faces"][f] if mesh["points"][q, 2] < z_mid][:2] for f in faces], dtype=np.int64).reshape(-1, 2)
    order, arc, theta = _wall_order(edges, wz)
    return {"name": name, "faces": faces[order], "cells": mesh["owner"][faces[order]], "z": wz[order], "arc": arc, "theta": theta}


def read_time(tdir, n_cells, wall, density=WATER_DENSITY):
    """Velocity and pressure of one time directory, in the cells and on a wall patch.

    Parameters
    ----------
    tdir : pathlib.Path
        The time directory (with ``U`` and ``p``).
    n_cells : int
        Number of cells of the mesh.
    wall : dict
        As :func:`wall_patch` returns it.
    density : float
        Converts a kinematic pressure to Pa [kg/m^3].

    Returns
    -------
    dict
        ``u`` (n_cells, 3) [m/s], ``p`` (n_cells,) [Pa], ``wall_u`` (F, 3),
        ``wall_p`` (F,) [Pa] and ``no_slip`` (bool).

    Raises
    ------
    ModelFileError
        A missing or malformed field, or one of the wrong length.
    """
    where, name, cells = str(tdir), wall["name"], wall["cells"]
    U = _parse(tdir / "U", field=True)
    P = _parse(tdir / "p", field=True)
    u = np.asarray(U.internal_field, dtype=float)
    p = np.asarray(P.internal_field, dtype=float)
    u = np.broadcast_to(u, (n_cells, 3)) if u.ndim == 1 else u
    p = np.full(n_cells, float(p)) if p.ndim == 0 else p
    if u.shape != (n_cells, 3) or p.shape != (n_cells,):
        raise ModelFileError(f"{where}: U has shape {u.shape} and p {p.shape} for {n_cells} cells")
    scale = float(density) if P.dimensions == _foamlib().DimensionSet(length=2, time=-2) else 1.0
    wu = _patch_values(U, name, u, cells, where)
    wp = _patch_values(P, name, p, cells, where)
    no_slip = dict(U.boundary_field[name]).get("type") == "noSlip" if name in U.boundary_field else False
    return {"u": u, "p": scale * p, "wall_u": wu, "wall_p": scale * wp, "no_slip": bool(no_slip or not np.any(wu))}


def iter_case(case, patch=None, density=WATER_DENSITY, include_zero=False, speed=None, alpha=None):
    """The snapshots of an OpenFOAM case, one time directory at a time.

    Parameters
    ----------
    case : str or pathlib.Path
        The case directory (with ``constant/polyMesh``).
    patch : str, optional
        The wall patch of the surface data (default ``body``, else the first wall patch).
    density : float
        Converts a kinematic pressure to Pa [kg/m^3].
    include_zero : bool
        Read the initial condition ``0`` too.
    speed, alpha : float, optional
        The free stream of the case [m/s, rad], recorded on every snapshot.

    Returns
    -------
    count : int
        Number of time directories.
    items : iterator of (str, SnapshotSet)
        One snapshot per time directory, with ``times``.

    Raises
    ------
    ModelFileError
        No time directory, a missing or malformed field, a field of the wrong length.
    """
    case = Path(case)
    times = time_directories(case, include_zero)
    if not times:
        raise ModelFileError(f"{str(case)!r}: no time directories with results")
    if (speed is None) != (alpha is None):
        raise ConfigError("give the case's speed and alpha together")
    mesh = read_polymesh(case)
    wall = wall_patch(mesh, patch, str(case))
    n_cells = mesh["cell_volumes"].size
    cc = mesh["cell_centres"]
    static = {
        "field_points": cc[:, 0] + 1j * cc[:, 1], "weights": mesh["cell_volumes"] / mesh["thickness"],
        "probe_theta": wall["theta"], "probe_z": wall["z"], "probe_arc": wall["arc"],
    }
    if speed is not None:
        static.update(speed=np.array([float(speed)]), alpha=np.array([float(alpha)]))

    def read(t, tdir):
        r = read_time(tdir, n_cells, wall, density)
        u, wu = r["u"], r["wall_u"]
        return snapshot_set(
            str(tdir), u=u[None, :, 0], v=u[None, :, 1], p=r["p"][None], times=np.array([t]), probe_u=wu[None, :, 0],
            probe_v=wu[None, :, 1], probe_p=r["wall_p"][None], **static,
            attrs={"source": f"OpenFOAM case {case.name}", "patch": wall["name"], "no_slip": r["no_slip"],
                   "density_kg_m3": float(density)},
        )

    return len(times), ((str(d), read(t, d)) for t, d in times)
