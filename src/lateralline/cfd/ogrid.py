"""A structured ``blockMesh`` O-grid around a circular cylinder (four quarter-annulus blocks)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lateralline.errors import ConfigError

from .foamdict import Raw, write_foam_dict
from .geometry import polygon_area
from .mesh import _finish, _minimal_system
from .run import run_foam

__all__ = ["circle_ogrid_mesh"]


def circle_ogrid_mesh(case_dir, diameter=1.0, far_radius=25.0, n_around=192, first_layer=4e-3, n_radial=None,
                      thickness=0.1, require_ok=True):
    """Structured O-grid around a circle with ``blockMesh`` (four quarter-annulus blocks).

    Parameters
    ----------
    case_dir : str or Path
        Case directory (created).
    diameter : float
        Cylinder diameter D [m], centred at the origin.
    far_radius : float
        Far-field radius / D.
    n_around : int
        Cells around the circle (multiple of 4).
    first_layer : float
        First radial cell height / D (geometric grading from it).
    n_radial : int, optional
        Radial cells; default chosen so that the outermost cells are about
        square.
    thickness : float
        Span / D.
    require_ok : bool
        Raise if ``checkMesh`` fails.

    Returns
    -------
    MeshInfo
        Mesh statistics.
    """
    if n_around % 4 or n_around < 8:
        raise ConfigError(f"circle_ogrid_mesh: n_around = {n_around!r} must be a multiple of 4, >= 8")
    D, r0, R = float(diameter), 0.5 * float(diameter), far_radius * float(diameter)
    h0 = first_layer * D
    dth = 2 * np.pi / n_around
    if n_radial is None:
        n_radial = int(np.ceil(np.log(R / r0) / dth))  # square cells under geometric growth exp(dth)
    from scipy.optimize import brentq

    span = R - r0
    ratio = brentq(lambda q: h0 * (q**n_radial - 1) / (q - 1) - span, 1.0 + 1e-9, 2.0) if h0 * n_radial < span else 1.0
    expansion = ratio ** (n_radial - 1)
    t = thickness * D
    ang = np.deg2rad([-45.0, 45.0, 135.0, 225.0])
    verts = []
    for z in (-0.5 * t, 0.5 * t):
        for rad in (r0, R):
            verts += [(rad * np.cos(a), rad * np.sin(a), z) for a in ang]
    # vertex index: z-plane*8 + (0 inner / 4 outer) + k
    nq = n_around // 4
    blocks, edges = [], []
    for k in range(4):
        k1 = (k + 1) % 4
        i0, i1, o0, o1 = k, k1, 4 + k, 4 + k1
        blocks.append(f"hex ({i1} {i0} {o0} {o1} {i1 + 8} {i0 + 8} {o0 + 8} {o1 + 8}) ({nq} {n_radial} 1) simpleGrading (1 {expansion:.10g} 1)")
        mid = 0.5 * (ang[k] + ang[k] + np.pi / 2)
        for zp, base in ((-0.5 * t, 0), (0.5 * t, 8)):
            for rad, a, b in ((r0, i0, i1), (R, o0, o1)):
                edges.append(f"arc {a + base} {b + base} ({rad * np.cos(mid):.12g} {rad * np.sin(mid):.12g} {zp:.12g})")
    faces = lambda rows: [f"({' '.join(map(str, r))})" for r in rows]  # noqa: E731
    inner = [(k, k + 8, (k + 1) % 4 + 8, (k + 1) % 4) for k in range(4)]
    outer = [(4 + k, 4 + (k + 1) % 4, 4 + (k + 1) % 4 + 8, 4 + k + 8) for k in range(4)]
    fb = [(k, (k + 1) % 4, 4 + (k + 1) % 4, 4 + k) for k in range(4)] + [(8 + k, 12 + k, 12 + (k + 1) % 4, 8 + (k + 1) % 4) for k in range(4)]
    case = Path(case_dir)
    _minimal_system(case)
    write_foam_dict(case / "system" / "blockMeshDict", "blockMeshDict", {
        "scale": 1,
        "vertices": [Raw(f"({x:.12g} {y:.12g} {z:.12g})") for x, y, z in verts],
        "blocks": [Raw(b) for b in blocks],
        "edges": [Raw(e) for e in edges],
        "boundary": [Raw("body\n    {\n        type wall;\n        faces\n        (\n            " + "\n            ".join(faces(inner)) + "\n        );\n    }"),
                     Raw("farfield\n    {\n        type patch;\n        faces\n        (\n            " + "\n            ".join(faces(outer)) + "\n        );\n    }"),
                     Raw("frontAndBack\n    {\n        type empty;\n        faces\n        (\n            " + "\n            ".join(faces(fb)) + "\n        );\n    }")],
    }, location="system")
    run_foam("blockMesh", case)
    th = np.linspace(0.0, 2 * np.pi, n_around, endpoint=False) - np.pi / 4
    wall = np.column_stack([r0 * np.cos(th), r0 * np.sin(th)])
    meta = dict(name="circle", generator="blockMesh", length=D, thickness=t, far_radius=R, centre=[0.0, 0.0],
                first_layer=h0, sharp_te=False, n_radial=n_radial, expansion=expansion, wall=wall.tolist(),
                far_nodes=n_around, body_area=polygon_area(wall), arc_wall=True)
    return _finish(case, meta, require_ok)

