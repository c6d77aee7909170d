"""An OpenFOAM case produced by OpenFOAM itself (blockMesh + icoFoam, dictionaries written out explicitly) read by our reader.

References not from our code: OpenFOAM's own cell centres and volumes
(``postProcess -funcs '(writeCellCentres writeCellVolumes)'``), its field
files as foamlib parses them, and the no-slip wall.  Skips with a message
where OpenFOAM is not installed (apt-get install -y openfoam).
"""

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from foam_cases import run, write_cavity  # noqa: E402

from lateralline.errors import ModelFileError
from lateralline.io import import_snapshots, load_snapshots, read_snapshots

pytestmark = pytest.mark.requires("openfoam", "foamlib")


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    c = write_cavity(tmp_path_factory.mktemp("foam") / "cavity", n=10, end=0.02, every=2, fmt="binary")
    # a skewed, graded mesh, so that cell centres are not vertex averages
    bmd = c / "system" / "blockMeshDict"
    bmd.write_text(bmd.read_text().replace("(1 1 0) (0 1 0)", "(1.3 1 0) (0.2 1 0)").replace("(1 1 0.1) (0 1 0.1)", "(1.3 1 0.1) (0.2 1 0.1)")
                   .replace("simpleGrading (1 1 1)", "simpleGrading (3 0.5 1)"))
    run(c, "blockMesh")
    run(c, "icoFoam")
    run(c, "postProcess", "-funcs", "(writeCellCentres writeCellVolumes)", "-latestTime")
    return c


def test_cell_geometry_equals_openfoams(case):
    import foamlib

    s = read_snapshots(case)
    C = np.asarray(foamlib.FoamFieldFile(case / "0.02" / "C").internal_field)
    V = np.asarray(foamlib.FoamFieldFile(case / "0.02" / "V").internal_field)
    thickness = 0.01  # convertToMeters 0.1 x 0.1
    np.testing.assert_allclose(s.points().real, C[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.points().imag, C[:, 1], rtol=0, atol=1e-15)
    np.testing.assert_allclose(s.weights * thickness, V, rtol=1e-12)
    assert np.ptp(V) > 0.5 * V.mean()  # graded: the test would catch uniform-volume shortcuts


def test_fields_times_and_wall(case):
    import foamlib

    s = read_snapshots(case, patch="fixedWalls")
    U = np.asarray(foamlib.FoamFieldFile(case / "0.02" / "U").internal_field)
    p = np.asarray(foamlib.FoamFieldFile(case / "0.02" / "p").internal_field)
    assert np.array_equal(s.times, [0.01, 0.02])
    assert np.array_equal(s.u[-1], U[:, 0]) and np.array_equal(s.v[-1], U[:, 1])
    assert np.array_equal(s.p[-1], 1000.0 * p)  # kinematic pressure times the density
    assert s.attrs["no_slip"] is True and not np.any(s.probe_u) and s.probe_p.shape == (2, 30)  # 3 walls x 10 faces
    assert np.all(np.diff(s.probe_arc) > 0) and s.probe_theta[0] == 0.0
    lid = read_snapshots(case, patch="movingWall")
    assert np.array_equal(lid.probe_u, np.ones((2, 10))) and lid.attrs["no_slip"] is False


def test_import_of_the_case_and_errors(case, tmp_path):
    n = import_snapshots(case, tmp_path / "cav.nc")
    back = load_snapshots(tmp_path / "cav.nc")
    assert n == 2 and np.array_equal(back.u, read_snapshots(case).u)
    with pytest.raises(ModelFileError, match="no wall patch 'hull'; patches: movingWall, fixedWalls, frontAndBack"):
        read_snapshots(case, patch="hull")
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "constant" / "polyMesh").mkdir(parents=True)
    (broken / "1").mkdir()
    with pytest.raises(ModelFileError, match="points'?: missing"):
        read_snapshots(broken)
