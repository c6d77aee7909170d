"""A gmsh mesh file in a canonical order, so that the same outline gives the same OpenFOAM mesh bit for bit.

gmsh produces the same nodes and elements for the same input, but their
numbering and order change from run to run (its containers are ordered by
memory address), so gmshToFoam's points, faces and cells come in another
order each time and the solver's round-off, iterations and convergence with
them (issue 25: 7 against 8 converged cases of one sweep).
:func:`canonical_msh` rewrites a version-2.2 ASCII ``.msh`` with the nodes
sorted by their coordinates and the elements by type, physical group and
sorted node coordinates, each element's nodes started at its lowest one
(cyclic order, hence orientation, kept).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..errors import GeometryError

__all__ = ["canonical_msh"]


def _section(lines, name):
    try:
        start = lines.index(f"${name}")
        end = lines.index(f"$End{name}", start)
    except ValueError:
        raise GeometryError(f"gmsh mesh file has no ${name} section") from None
    return start, end


#: element types whose nodes are rings (one, or a bottom and a top of the same size): triangle, quad, hexahedron, prism
_RINGS = {2: 1, 3: 1, 5: 2, 6: 2}


def _rotated(etype, conn):
    """The element's nodes started at its lowest bottom node, the cyclic order (and so the orientation) kept."""
    rings = _RINGS.get(etype)
    if rings is None:
        return conn
    n = len(conn) // rings
    shift = int(np.argmin(conn[:n]))
    return [v for r in range(rings) for v in conn[r * n + shift:(r + 1) * n] + conn[r * n:r * n + shift]]


def canonical_msh(path):
    """Rewrite a gmsh 2.2 ASCII mesh file with nodes and elements in a canonical order.

    Parameters
    ----------
    path : str or pathlib.Path
        The ``.msh`` file (``Mesh.MshFileVersion = 2.2``, ``Mesh.Binary = 0``),
        rewritten in place.

    Raises
    ------
    GeometryError
        If the file lacks its ``$Nodes`` or ``$Elements`` section.
    """
    path = Path(path)
    lines = path.read_text().splitlines()
    n0, n1 = _section(lines, "Nodes")
    nodes = np.array([ln.split() for ln in lines[n0 + 2:n1]], dtype=float)  # id x y z
    ids = nodes[:, 0].astype(np.int64)
    xyz = np.round(nodes[:, 1:], 12)
    order = np.lexsort((xyz[:, 2], xyz[:, 1], xyz[:, 0]))
    new_id = {int(ids[k]): i + 1 for i, k in enumerate(order)}
    node_lines = [f"{i + 1} " + " ".join(lines[n0 + 2 + k].split()[1:]) for i, k in enumerate(order)]
    e0, e1 = _section(lines, "Elements")
    keyed = []
    pos = {int(i): xyz[k] for k, i in enumerate(ids)}
    for ln in lines[e0 + 2:e1]:
        f = [int(v) for v in ln.split()]
        etype, ntags = f[1], f[2]
        tags, conn = f[3:3 + ntags], _rotated(etype, [new_id[v] for v in f[3 + ntags:]])
        centre = np.mean([pos[v] for v in f[3 + ntags:]], axis=0)
        corners = tuple(sorted(conn))
        keyed.append(((etype, tuple(tags), *np.round(centre, 12), corners), (etype, tags, conn)))
    keyed.sort(key=lambda item: item[0])
    elem_lines = [" ".join(str(v) for v in (i + 1, etype, len(tags), *tags, *conn)) for i, (_, (etype, tags, conn)) in enumerate(keyed)]
    out = lines[:n0 + 2] + node_lines + lines[n1:e0 + 2] + elem_lines + lines[e1:]
    path.write_text("\n".join(out) + "\n")
