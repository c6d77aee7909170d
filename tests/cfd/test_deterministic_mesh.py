"""The same outline gives the same OpenFOAM mesh, bit for bit (issue 25, class 6: a sweep twice gave 7 and 8 converged cases)."""

import hashlib

import numpy as np
import pytest

from lateralline.cfd.canonical import canonical_msh
from lateralline.cfd.run import missing_requirements

MISSING = missing_requirements()
needs_cfd = pytest.mark.skipif(bool(MISSING), reason="needs " + "; ".join(MISSING))

MSH = """$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
1
2 1 "fluid"
$EndPhysicalNames
$Nodes
{n}
{nodes}
$EndNodes
$Elements
{m}
{elements}
$EndElements
"""


def _write(path, perm_nodes, perm_elems, rotate):
    """Two unit quads side by side, with the node ids, the element order and each quad's starting node permuted."""
    xy = [(0, 0), (1, 0), (2, 0), (0, 1), (1, 1), (2, 1)]
    quads = [[0, 1, 4, 3], [1, 2, 5, 4]]
    ids = {k: int(perm_nodes[k]) + 1 for k in range(6)}
    nodes = "\n".join(f"{ids[k]} {x} {y} 0" for k, (x, y) in sorted(enumerate(xy), key=lambda kv: ids[kv[0]]))
    elems = []
    for j, e in enumerate(perm_elems):
        q = quads[e][rotate[j]:] + quads[e][:rotate[j]]
        elems.append(f"{j + 1} 3 2 1 1 " + " ".join(str(ids[v]) for v in q))
    path.write_text(MSH.format(n=6, nodes=nodes, m=2, elements="\n".join(elems)))


def test_canonical_msh_is_independent_of_numbering_order_and_start_node(tmp_path):
    a, b = tmp_path / "a.msh", tmp_path / "b.msh"
    _write(a, np.arange(6), [0, 1], [0, 0])
    _write(b, np.array([5, 3, 0, 4, 1, 2]), [1, 0], [2, 1])
    canonical_msh(a)
    canonical_msh(b)
    assert a.read_bytes() == b.read_bytes()
    # the quads keep their counter-clockwise orientation: the signed area of each is +1
    lines = a.read_text().splitlines()
    nodes = {int(ln.split()[0]): np.array(ln.split()[1:3], float) for ln in lines[lines.index("$Nodes") + 2:lines.index("$EndNodes")]}
    for ln in lines[lines.index("$Elements") + 2:lines.index("$EndElements")]:
        q = np.array([nodes[int(v)] for v in ln.split()[5:]])
        area = 0.5 * np.sum(q[:, 0] * np.roll(q[:, 1], -1) - np.roll(q[:, 0], -1) * q[:, 1])
        assert area == pytest.approx(1.0)


@needs_cfd
def test_gmsh_mesh_twice_gives_identical_polymesh(tmp_path):
    from lateralline.bodies import make_body
    from lateralline.cfd.library import cfd_body, library_settings
    from lateralline.cfd.mesh import gmsh_mesh
    from lateralline.offline import load_scenario

    cb = cfd_body(make_body(load_scenario("joukowski").body))
    res, _ = library_settings(quick=True)
    digests = []
    for k in range(2):
        gmsh_mesh(tmp_path / f"m{k}", cb.outline, cb.length, cb.sharp_te, res, name=cb.name)
        poly = tmp_path / f"m{k}" / "constant" / "polyMesh"
        digests.append({f: hashlib.sha256((poly / f).read_bytes()).hexdigest() for f in ("points", "faces", "owner", "neighbour", "boundary")})
    assert digests[0] == digests[1]


@needs_cfd
def test_a_full_disk_is_named_as_such_and_leaves_no_mesh(tmp_path):
    import errno
    import subprocess

    from lateralline.bodies import make_body
    from lateralline.cfd.library import cfd_body, library_settings
    from lateralline.cfd.mesh import gmsh_mesh
    from lateralline.offline import load_scenario

    mnt = tmp_path / "full"
    mnt.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", "size=96k", "tmpfs", str(mnt)], capture_output=True).returncode != 0:
        pytest.skip("mounting a small tmpfs needs root")
    try:
        cb = cfd_body(make_body(load_scenario("joukowski").body))
        res, _ = library_settings(quick=True)
        with pytest.raises(OSError) as info:
            gmsh_mesh(mnt / "case", cb.outline, cb.length, cb.sharp_te, res, name=cb.name)
        assert info.value.errno == errno.ENOSPC and "no space left" in str(info.value)
        assert not (mnt / "case" / "constant" / "polyMesh").exists()
    finally:
        subprocess.run(["umount", str(mnt)], capture_output=True)
