"""Two-dimensional OpenFOAM meshes (one cell thick) around any body outline.

Two generators:

- :func:`gmsh_mesh`: any outline. gmsh's Python API meshes the plane between
  the body and a circular far field (radius ``far_radius * L`` around the
  body's centroid) with a quad-dominant mesh, quad boundary-layer cells on the
  body (first cell height, growth ratio, total thickness), an optional wake
  refinement box, and extrudes it one cell in z; ``gmshToFoam`` converts it.
- :func:`~lateralline.cfd.ogrid.circle_ogrid_mesh`: a structured
  ``blockMesh`` O-grid for a circle.

Both leave patches ``body`` (``wall``), ``farfield`` (``patch``) and
``frontAndBack`` (``empty``), run ``checkMesh`` and return its numbers as a
:class:`MeshInfo`; the geometry of the mesh is kept in
``constant/lateralline_mesh.json`` for the readers.
"""

from __future__ import annotations

import errno
import json
import re
import shutil
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from lateralline.errors import ConfigError, GeometryError

from ..io.files import write_json, write_text
from .canonical import canonical_msh
from .foamdict import write_foam_dict
from .geometry import as_outline, polygon_area, polygon_centroid, resample_outline
from .run import OpenFOAMError, run_foam

__all__ = ["Resolution", "resolution", "MeshInfo", "gmsh_mesh", "check_mesh", "read_mesh_meta"]

META = "lateralline_mesh.json"


@dataclass(frozen=True)
class Resolution:
    """Mesh resolution, lengths relative to the body's characteristic length L.

    Parameters
    ----------
    n_wall : int
        Wall faces around the body (cells around).
    first_layer : float
        First cell height at the wall / L.
    growth : float
        Growth ratio of the boundary-layer cells.
    layer_thickness : float
        Total thickness of the boundary-layer (quad) region / L.
    far_radius : float
        Far-field radius / L, around the outline's centroid.
    far_size : float
        Cell size at the far field / L.
    wake_length : float
        Length of the wake refinement box behind the body / L (0: none).
    wake_half_width : float
        Half width of the wake box / L.
    wake_size : float
        Cell size in the wake box / L.
    thickness : float
        Span of the one-cell-thick mesh / L.
    """

    n_wall: int = 160
    first_layer: float = 3e-4
    growth: float = 1.15
    layer_thickness: float = 0.03
    far_radius: float = 25.0
    far_size: float = 2.5
    wake_length: float = 3.0
    wake_half_width: float = 0.3
    wake_size: float = 0.04
    thickness: float = 0.1

    def __post_init__(self):
        for k, v in asdict(self).items():
            if not np.isfinite(v) or v < 0 or (v == 0 and k not in ("wake_length",)):
                raise ConfigError(f"mesh resolution {k} = {v!r} must be positive")
        if self.growth < 1.0:
            raise ConfigError(f"mesh resolution growth = {self.growth!r} must be >= 1")
        if self.n_wall < 8:
            raise ConfigError(f"mesh resolution n_wall = {self.n_wall!r} must be >= 8")


_PRESETS = {
    "quick": dict(n_wall=48, growth=1.3, layer_thickness=0.06, far_radius=8.0, far_size=1.5, wake_length=0.0),
    "medium": dict(n_wall=160, growth=1.15, far_radius=25.0, far_size=2.5, wake_length=3.0, wake_size=0.04),
    "fine": dict(n_wall=320, growth=1.1, far_radius=30.0, far_size=3.0, wake_length=5.0, wake_size=0.03,
                 wake_half_width=0.4),
}
_FIRST = {"rans": {"quick": 2e-3, "medium": 3e-4, "fine": 1.5e-4},
          "laminar": {"quick": 1e-2, "medium": 4e-3, "fine": 2e-3}}
_LAYER = {"rans": 0.03, "laminar": 0.08}


def resolution(name="medium", regime="rans", **overrides):
    """A preset mesh resolution.

    Parameters
    ----------
    name : {"quick", "medium", "fine"}
        ``quick`` (about 2 000 cells, for tests), ``medium`` or ``fine``.
    regime : {"rans", "laminar"}
        Sets the first cell height: y+ of order 1 for RANS at Re ~ 5e4
        (``medium``: 3e-4 L), or a laminar boundary layer at Re ~ 100.
    **overrides
        Any :class:`Resolution` field.

    Returns
    -------
    Resolution
        The settings.
    """
    if name not in _PRESETS:
        raise ConfigError(f"unknown mesh resolution {name!r}; choose one of {sorted(_PRESETS)}")
    if regime not in _FIRST:
        raise ConfigError(f"unknown flow regime {regime!r}; choose 'rans' or 'laminar'")
    kw = dict(_PRESETS[name], first_layer=_FIRST[regime][name])
    if name != "quick":
        kw["layer_thickness"] = _LAYER[regime]
    kw.update(overrides)
    try:
        return Resolution(**kw)
    except TypeError as exc:
        raise ConfigError(f"bad mesh resolution override: {exc}") from None


@dataclass(frozen=True)
class MeshInfo:
    """A mesh and its ``checkMesh`` quality numbers.

    Parameters
    ----------
    cells : int
        Number of cells.
    wall_faces : int
        Faces on the body patch (cells around the body).
    max_non_orthogonality : float
        Largest face non-orthogonality [deg].
    max_skewness : float
        Largest face skewness.
    max_aspect_ratio : float
        Largest cell aspect ratio.
    ok : bool
        ``checkMesh`` printed "Mesh OK.".
    failures : tuple of str
        The ``***`` lines of failed checks.
    length : float
        Characteristic length L [m].
    thickness : float
        Span of the mesh [m] (cell area = volume / thickness).
    far_radius : float
        Far-field radius [m].
    first_layer : float
        First cell height at the wall [m].
    generator : str
        ``"gmsh"`` or ``"blockMesh"``.
    """

    cells: int
    wall_faces: int
    max_non_orthogonality: float
    max_skewness: float
    max_aspect_ratio: float
    ok: bool
    failures: tuple = field(default_factory=tuple)
    length: float = float("nan")
    thickness: float = float("nan")
    far_radius: float = float("nan")
    first_layer: float = float("nan")
    generator: str = ""


#: gmsh options that keep a mesh a function of its inputs alone (one thread, a fixed seed); the order is canonical_msh's
_DETERMINISTIC = {"General.NumThreads": 1, "Mesh.MaxNumThreads1D": 1, "Mesh.MaxNumThreads2D": 1, "Mesh.MaxNumThreads3D": 1,
                  "Mesh.RandomSeed": 1}


def _no_space(case):
    """The real cause of a failed mesh write on a full disk (gmsh and gmshToFoam only say that they failed)."""
    try:
        free = shutil.disk_usage(case).free
    except OSError:
        return
    if free < 4 * 2**20:
        raise OSError(errno.ENOSPC, f"no space left on the device ({free / 2**20:.2g} MB free) while meshing", str(case))


def _minimal_system(case):
    sysdir = Path(case) / "system"
    if not (sysdir / "controlDict").is_file():
        write_foam_dict(sysdir / "controlDict", "controlDict",
                        {"application": "simpleFoam", "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
                         "endTime": 1, "deltaT": 1, "writeControl": "timeStep", "writeInterval": 1})
    if not (sysdir / "fvSchemes").is_file():
        write_foam_dict(sysdir / "fvSchemes", "fvSchemes",
                        {k: {"default": v} for k, v in [("ddtSchemes", "steadyState"), ("gradSchemes", "Gauss linear"),
                                                         ("divSchemes", "none"), ("laplacianSchemes", "Gauss linear corrected"),
                                                         ("interpolationSchemes", "linear"), ("snGradSchemes", "corrected")]})
    if not (sysdir / "fvSolution").is_file():
        write_foam_dict(sysdir / "fvSolution", "fvSolution", {})


def _num(pattern, text, default=float("nan")):
    m = re.search(pattern, text)
    return float(m.group(1)) if m else default


def check_mesh(case_dir, meta=None):
    """Run ``checkMesh`` on a case and parse its quality numbers.

    Parameters
    ----------
    case_dir : str or Path
        The case (with ``constant/polyMesh``).
    meta : dict, optional
        Mesh geometry (``length``, ``thickness``, ``far_radius``,
        ``first_layer``, ``generator``) to store in the result; default read
        from ``constant/lateralline_mesh.json`` if present.

    Returns
    -------
    MeshInfo
        Cells, wall faces, worst non-orthogonality, skewness, aspect ratio and
        whether all checks passed.
    """
    text = run_foam("checkMesh", case_dir, check=False)
    mc = re.search(r"^\s*cells:\s+(\d+)", text, re.M)
    cells = int(mc.group(1)) if mc else -1
    m = re.search(r"^\s*body\s+(\d+)\s+\d+\s", text, re.M)
    meta = read_mesh_meta(case_dir) if meta is None else meta
    return MeshInfo(
        cells=cells,
        wall_faces=int(m.group(1)) if m else -1,
        max_non_orthogonality=_num(r"non-orthogonality Max:\s*([-+\deE.]+)", text),
        max_skewness=_num(r"Max skewness = ([-+\deE.]+)", text),
        max_aspect_ratio=_num(r"Max aspect ratio = ([-+\deE.]+)", text),
        ok=bool(re.search(r"^Mesh OK\.", text, re.M)),
        failures=tuple(ln.strip() for ln in text.splitlines() if ln.strip().startswith("***")),
        **{k: meta[k] for k in ("length", "thickness", "far_radius", "first_layer", "generator") if k in meta},
    )


def read_mesh_meta(case_dir):
    """The mesh geometry written by the generators.

    Parameters
    ----------
    case_dir : str or Path
        The case.

    Returns
    -------
    dict
        ``length``, ``thickness``, ``far_radius``, ``centre``, ``first_layer``,
        ``sharp_te``, ``generator`` and ``wall`` (the wall polygon, list of
        ``[x, y]`` [m]); empty if the file is missing.
    """
    p = Path(case_dir) / "constant" / META
    return json.loads(p.read_text()) if p.is_file() else {}


def _set_patch_types(case, types):
    bfile = Path(case) / "constant" / "polyMesh" / "boundary"
    text = bfile.read_text()
    for name, typ in types.items():
        pat = re.compile(r"(\n\s*" + re.escape(name) + r"\s*\{)(.*?)(\})", re.S)
        m = pat.search(text)
        if m is None:
            raise OpenFOAMError(f"mesh conversion lost patch {name!r} (see {bfile})")
        body = re.sub(r"\n\s*(type|physicalType|inGroups)\s+[^;]*;", "", m.group(2))
        group = f"\n        inGroups        List<word> 1({typ});" if typ in ("wall", "empty") else ""
        body = f"\n        type            {typ};" + group + body
        text = text[: m.start(2)] + body + text[m.end(2):]
    write_text(bfile, text)


def _finish(case, meta, require_ok):
    write_json(Path(case) / "constant" / META, meta)
    info = check_mesh(case, meta)
    if require_ok and not info.ok:
        raise GeometryError(f"mesh of {meta.get('name', 'body')} fails checkMesh: {'; '.join(info.failures) or 'see log.checkMesh'}")
    return info


def gmsh_mesh(case_dir, outline, length, sharp_te=False, res=None, name="body", require_ok=True, spline=True,
              channel=None):
    """Mesh the plane around a body with gmsh and convert it with ``gmshToFoam``.

    Parameters
    ----------
    case_dir : str or Path
        Case directory (created; its ``constant/polyMesh`` is replaced).
    outline : array_like, complex (N,) or real (N, 2)
        Closed body outline [m] in the body frame.
    length : float
        Characteristic length L [m] (chord or diameter).
    sharp_te : bool
        The body has a sharp trailing edge (at its largest-x vertex): the
        wall nodes cluster there and it stays a corner.
    res : Resolution, optional
        Mesh settings (default ``resolution("medium")``).
    name : str
        Body name for messages.
    require_ok : bool
        Raise if ``checkMesh`` reports a failed check.
    spline : bool
        Interpolate the outline with a cubic spline when resampling (False:
        straight edges, for polygons with corners).
    channel : tuple of float, optional
        ``(x_min, x_max, y_min, y_max)`` [m]: a rectangular channel (a water
        tunnel) instead of the circular far field, with patches ``inlet``
        (x_min), ``outlet`` (x_max) and ``sides`` (slip walls); cells of
        ``res.far_size * L`` on its boundary.

    Returns
    -------
    MeshInfo
        Mesh statistics.

    Raises
    ------
    GeometryError
        The outline is invalid (e.g. self-intersecting) or cannot be meshed.
    ConfigError
        gmsh or OpenFOAM is not installed.
    """
    try:
        import gmsh
    except ImportError:
        raise ConfigError("gmsh is not installed; install with: pip install 'lateralline[cfd]' (or pip install gmsh)") from None
    res = resolution("medium") if res is None else res
    if not (np.isfinite(length) and length > 0):
        raise GeometryError(f"{name}: characteristic length {length!r} m must be positive")
    xy = as_outline(outline, name)
    wall = resample_outline(xy, res.n_wall, sharp_te=sharp_te, length=length, spline=spline)
    L = float(length)
    centre = polygon_centroid(wall)
    if channel is None:
        R = res.far_radius * L
        if np.max(np.hypot(*(wall - centre).T)) > 0.5 * R:
            raise GeometryError(f"{name}: outline extends beyond half the far-field radius {R:.3g} m; is length = {L!r} m right?")
    else:
        cx0, cx1, cy0, cy1 = (float(v) for v in channel)
        if not (cx0 < wall[:, 0].min() and cx1 > wall[:, 0].max() and cy0 < wall[:, 1].min() and cy1 > wall[:, 1].max()):
            raise GeometryError(f"{name}: the body does not fit inside the channel {tuple(channel)!r} m")
        R = float(np.max(np.hypot(np.array([cx0, cx1, cx1, cx0]) - centre[0], np.array([cy0, cy0, cy1, cy1]) - centre[1])))
    case = Path(case_dir)
    (case / "constant").mkdir(parents=True, exist_ok=True)
    _minimal_system(case)
    msh = case / "constant" / "body.msh"
    seg = np.hypot(*np.diff(np.vstack([wall, wall[:1]]), axis=0).T)
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        for k, v in _DETERMINISTIC.items():  # the same outline gives the same mesh, bit for bit (issue 25)
            gmsh.option.setNumber(k, v)
        gmsh.model.add(name)
        geo = gmsh.model.geo
        pts = [geo.addPoint(float(x), float(y), 0.0) for x, y in wall]
        lines = [geo.addLine(pts[i], pts[(i + 1) % len(pts)]) for i in range(len(pts))]
        for ln in lines:
            geo.mesh.setTransfiniteCurve(ln, 2)
        body_loop = geo.addCurveLoop(lines)
        if channel is None:
            c = geo.addPoint(centre[0], centre[1], 0.0)
            fp = [geo.addPoint(centre[0] + R * np.cos(a), centre[1] + R * np.sin(a), 0.0) for a in np.arange(4) * np.pi / 2]
            arcs = [geo.addCircleArc(fp[i], c, fp[(i + 1) % 4]) for i in range(4)]
            n_arc = max(4, int(np.ceil(0.5 * np.pi * R / (res.far_size * L))))
            for a in arcs:
                geo.mesh.setTransfiniteCurve(a, n_arc + 1)
            n_far = 4 * n_arc
        else:
            fp = [geo.addPoint(x, y, 0.0) for x, y in ((cx0, cy0), (cx1, cy0), (cx1, cy1), (cx0, cy1))]
            arcs = [geo.addLine(fp[i], fp[(i + 1) % 4]) for i in range(4)]
            n_far = 0
            for i, a in enumerate(arcs):
                n_edge = max(2, int(np.ceil((cx1 - cx0 if i % 2 == 0 else cy1 - cy0) / (res.far_size * L))))
                geo.mesh.setTransfiniteCurve(a, n_edge + 1)
                n_far += n_edge
        surf = geo.addPlaneSurface([geo.addCurveLoop(arcs), body_loop])
        geo.synchronize()
        fld = gmsh.model.mesh.field
        bl = fld.add("BoundaryLayer")
        fld.setNumbers(bl, "CurvesList", lines)
        fld.setNumber(bl, "Size", res.first_layer * L)
        fld.setNumber(bl, "Ratio", res.growth)
        fld.setNumber(bl, "Thickness", res.layer_thickness * L)
        fld.setNumber(bl, "Quads", 1)
        if sharp_te:
            fld.setNumbers(bl, "FanPointsList", [pts[0]])
        fld.setAsBoundaryLayer(bl)
        dist = fld.add("Distance")
        fld.setNumbers(dist, "CurvesList", lines)
        fld.setNumber(dist, "Sampling", 50)
        thr = fld.add("Threshold")
        fld.setNumber(thr, "InField", dist)
        fld.setNumber(thr, "SizeMin", float(np.median(seg)) * 1.5)
        fld.setNumber(thr, "SizeMax", res.far_size * L)
        fld.setNumber(thr, "DistMin", res.layer_thickness * L)
        fld.setNumber(thr, "DistMax", 0.6 * R)
        sizes = [thr]
        if res.wake_length > 0:
            # wake box [x_c, x_tail + wake_length] x [y_c -/+ half width]: wake_size inside, growing linearly
            # (rate 0.1) with the distance outside it (max(a, 0) written as (a + |a|) / 2 for gmsh's MathEval)
            x0, x1 = float(centre[0]), float(wall[:, 0].max()) + res.wake_length * L
            hw, yc = res.wake_half_width * L, float(centre[1])
            pos = lambda a: f"(({a}) + Fabs({a})) / 2"  # noqa: E731
            num = lambda v: f"({float(v):.15f})"  # noqa: E731  (MathEval parses neither 1e-18 nor "y - -0.1")
            dx = f"{pos(f'{num(x0)} - x')} + {pos(f'x - {num(x1)}')}"
            dy = pos(f"Fabs(y - {num(yc)}) - {num(hw)}")
            box = fld.add("MathEval")
            fld.setString(box, "F", f"{num(res.wake_size * L)} + 0.1 * Sqrt(({dx})^2 + ({dy})^2)")
            sizes.append(box)
        mn = fld.add("Min")
        fld.setNumbers(mn, "FieldsList", sizes)
        fld.setAsBackgroundMesh(mn)
        for k, v in {"Mesh.MeshSizeExtendFromBoundary": 0, "Mesh.MeshSizeFromPoints": 0, "Mesh.MeshSizeFromCurvature": 0,
                     "Mesh.Algorithm": 8, "Mesh.RecombineAll": 1, "Mesh.RecombinationAlgorithm": 1,
                     "Mesh.Smoothing": 5, "Mesh.MshFileVersion": 2.2, "Mesh.Binary": 0}.items():
            gmsh.option.setNumber(k, v)
        geo.mesh.setRecombine(2, surf)
        t = res.thickness * L
        geo.translate([(2, surf)], 0.0, 0.0, -0.5 * t)
        ext = geo.extrude([(2, surf)], 0.0, 0.0, t, numElements=[1], recombine=True)
        geo.synchronize()
        top, vol = ext[0][1], ext[1][1]
        lateral = [e[1] for e in ext[2:] if e[0] == 2]
        groups = {"farfield": [], "inlet": [], "outlet": [], "sides": [], "body": []}
        tol = 1e-6 * R
        for s in lateral:
            xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(2, s)
            if channel is None:
                rr = np.hypot(max(abs(xmin - centre[0]), abs(xmax - centre[0])), max(abs(ymin - centre[1]), abs(ymax - centre[1])))
                groups["farfield" if rr > 0.6 * R else "body"].append(s)
            elif abs(xmax - cx0) < tol:
                groups["inlet"].append(s)
            elif abs(xmin - cx1) < tol:
                groups["outlet"].append(s)
            elif abs(ymax - cy0) < tol or abs(ymin - cy1) < tol:
                groups["sides"].append(s)
            else:
                groups["body"].append(s)
        gmsh.model.addPhysicalGroup(3, [vol], name="fluid")
        gmsh.model.addPhysicalGroup(2, [surf, top], name="frontAndBack")
        for gname, ents in groups.items():
            if ents:
                gmsh.model.addPhysicalGroup(2, ents, name=gname)
        gmsh.model.mesh.generate(3)
        gmsh.write(str(msh))
    except Exception as exc:  # gmsh raises plain Exception with its message
        _no_space(case)
        raise GeometryError(f"{name}: gmsh could not mesh the outline: {' '.join(str(exc).split())[:200]}") from None
    finally:
        gmsh.finalize()
    poly = case / "constant" / "polyMesh"
    if poly.exists():
        shutil.rmtree(poly)
    try:
        canonical_msh(msh)  # gmsh numbers its nodes and elements differently each run
    except GeometryError:  # a truncated file: gmsh writes what fits on a full disk without a word
        _no_space(case)
        raise
    try:
        run_foam("gmshToFoam", case, [str(msh.resolve())])
    except OpenFOAMError as exc:
        shutil.rmtree(poly, ignore_errors=True)  # no partial mesh left behind
        _no_space(case)
        raise GeometryError(f"{name}: mesh conversion failed: {exc}") from None
    msh.unlink()
    outer = {"farfield": "patch"} if channel is None else {"inlet": "patch", "outlet": "patch", "sides": "patch"}
    _set_patch_types(case, {"body": "wall", **outer, "frontAndBack": "empty"})
    meta = dict(name=name, generator="gmsh", length=L, thickness=t, far_radius=R, centre=centre.tolist(),
                first_layer=res.first_layer * L, sharp_te=bool(sharp_te), resolution=asdict(res), wall=wall.tolist(),
                far_nodes=n_far, body_area=polygon_area(wall), channel=None if channel is None else [cx0, cx1, cy0, cy1])
    return _finish(case, meta, require_ok)
