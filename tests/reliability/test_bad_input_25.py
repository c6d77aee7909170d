"""The malformed and nonsense inputs of issue 25: one line, exit != 0, nothing written (classes 1, 2, 3, 6).

Each case runs the real command (typer's CliRunner) in a directory whose files are compared before and after.
"""

import hashlib
import os
import re
import sys
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline.cli import app
from lateralline.flow import SnapshotSet
from lateralline.io import save_snapshots

sys.path.insert(0, str(Path(__file__).parents[1] / "io"))
from foam_cases import have_openfoam, run, write_cavity  # noqa: E402

runner = CliRunner()


def _state(root):
    return {str(p.relative_to(root)): hashlib.sha256(p.read_bytes()).hexdigest() if p.is_file() else "" for p in sorted(root.rglob("*"))}


def _refused(root, args, pattern):
    before = _state(root)
    cwd = os.getcwd()
    os.chdir(root)
    try:
        r = runner.invoke(app, args)
    finally:
        os.chdir(cwd)
    lines = [ln for ln in r.stderr.strip().splitlines() if ln.strip()]
    assert r.exit_code != 0, r.output
    assert len(lines) == 1 and "Traceback" not in r.output, r.output
    assert re.search(pattern, lines[0]), lines[0]
    assert _state(root) == before
    return lines[0]


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    root = tmp_path_factory.mktemp("bad")
    (root / "empty.mat").write_bytes(b"")
    np.savez(root / "str.npz", u=np.array(["a", "b"]), v=np.array(["c"]))
    (root / "empty.vtk").write_bytes(b"")
    (root / "params_empty.csv").write_bytes(b"")
    (root / "params_bin.csv").write_bytes(bytes(range(256)))
    x, y = np.linspace(0, 1, 5), np.linspace(0, 1, 4)
    good = dict(speed=np.array([0.3, 0.4]), alpha=np.array([0.0, 0.1]), x=x, y=y, mask=np.ones((4, 5), bool),
                u=np.ones((2, 20)), v=np.zeros((2, 20)))
    save_snapshots(SnapshotSet(**good), root / "good.nc")
    import h5py

    for name, key, index, value in (("nan", "u", 3, np.nan), ("negspeed", "speed", 0, -1.0), ("bigalpha", "alpha", 0, 1e308),
                                    ("nanx", "x", 0, np.nan)):
        path = root / f"{name}.nc"
        path.write_bytes((root / "good.nc").read_bytes())
        with h5py.File(path, "r+") as f:
            a = f[key][...]
            a.flat[index] = value
            f[key][...] = a
    (root / "new\nline.csv").write_text("t,p1\n0,1\n")
    # small files that declare huge arrays: an .npz member header of 1e6 x 1e6 doubles, a compressed HDF5 dataset of 800 GB
    import io
    import zipfile

    hdr = io.BytesIO()
    np.lib.format.write_array_header_1_0(hdr, {"descr": "<f8", "fortran_order": False, "shape": (1000000, 1000000)})
    with zipfile.ZipFile(root / "huge.npz", "w") as z:
        z.writestr("u.npy", b"\x93NUMPY\x01\x00" + hdr.getvalue()[8:] + b"\0" * 64)
    with h5py.File(root / "huge.nc", "w") as f:
        f.attrs["lateralline_kind"] = "SnapshotSet"
        f.create_dataset("u", shape=(100000, 1000000), dtype="f8", chunks=(1, 1000), compression="gzip")
    return root


@pytest.mark.parametrize("args, pattern", [
    (["import", "empty.mat", "--out", "o.nc"], r"'empty.mat': cannot be read"),
    (["import", "str.npz", "--out", "o.nc"], r"'str.npz': cannot be read"),
    (["import", "empty.vtk", "--out", "o.nc"], r"'empty.vtk': not a readable VTK file"),
    (["import", "good.nc", "--format", "netcdf", "--parameters", "params_empty.csv", "--out", "o.nc"], r"params_empty.csv' is empty"),
    (["import", "good.nc", "--parameters", "params_bin.csv", "--out", "o.nc"], r"not UTF-8"),
    (["import", "nan.nc", "--out", "o.nc"], r"'nan.nc': 1 non-finite .* in 'u'"),
    (["import", "negspeed.nc", "--out", "o.nc"], r"speed -1 m/s"),
    (["import", "bigalpha.nc", "--out", "o.nc"], r"beyond one turn"),
    (["import", "nanx.nc", "--out", "o.nc"], r"non-finite .* in 'x'"),
    (["import", "new\nline.csv", "--out", "o.nc"], r"new\\nline.csv"),
    (["import", "huge.npz", "--out", "o.nc"], r"declare 8e\+03 GB, over the read budget of 4 GB"),
    (["import", "huge.nc", "--out", "o.nc"], r"declare 800 GB, over the read budget of 4 GB"),
    (["wake", "--sensors", "2", "--noise", "0.05", "--seeds", "1000000000", "--out", "o"], r"--seeds 1000000000 .* over the limit"),
    (["cfd", "joukowski", "--workers", "1000000", "--out", "o"], r"--workers 1000000: .* GB.* run.memory_limit_gb"),
    (["cfd", "joukowski", "--scheduler", "ucx://127.0.0.1:1", "--out", "o"], r"not an address tcp://HOST:PORT"),
    (["cfd", "joukowski", "--scheduler", "tls://127.0.0.1:1", "--out", "o"], r"not an address"),
    (["cfd", "joukowski", "--scheduler", "http://127.0.0.1:1", "--out", "o"], r"not an address"),
    (["cfd", "joukowski", "--scheduler", "", "--out", "o"], r"not an address"),
    (["cfd", "joukowski", "--scheduler", "tcp://[::1:1", "--out", "o"], r"not an address"),
])
def test_one_line_and_nothing_written(files, args, pattern):
    _refused(files, args, pattern)


@pytest.mark.skipif(not have_openfoam(), reason="OpenFOAM is not installed (apt-get install -y openfoam)")
def test_damaged_openfoam_cases_are_refused_before_the_parser_runs(tmp_path):
    """Truncated and huge-count files used to keep foamlib busy for minutes; now a size check refuses them first."""
    pytest.importorskip("foamlib")
    case = write_cavity(tmp_path / "cav", n=10, end=0.02, every=2)
    run(case, "blockMesh")
    run(case, "icoFoam")
    damaged = {}
    for name in ("trU", "trP", "huge", "rand"):
        d = tmp_path / name
        os.system(f"cp -r '{case}' '{d}'")
        damaged[name] = d
    (damaged["trU"] / "0.02" / "U").write_bytes((case / "0.02" / "U").read_bytes()[:3000])
    pts = (case / "constant" / "polyMesh" / "points").read_bytes()
    (damaged["trP"] / "constant" / "polyMesh" / "points").write_bytes(pts[:3000])
    (damaged["huge"] / "constant" / "polyMesh" / "points").write_bytes(re.sub(rb"\n(\d+)\n\(", b"\n999999999999\n(", pts, count=1))
    (damaged["rand"] / "0.02" / "U").write_bytes(np.random.default_rng(0).bytes(16000))
    _refused(tmp_path, ["import", "trU", "--out", "o.nc"], r"'trU/0.02/U': the list of 100 entries never closes")
    _refused(tmp_path, ["import", "trP", "--out", "o.nc"], r"points': the list of \d+ entries never closes")
    _refused(tmp_path, ["import", "huge", "--out", "o.nc"], r"declares 999999999999 entries")
    _refused(tmp_path, ["import", "rand", "--out", "o.nc"], r"'rand/0.02/U': not a readable OpenFOAM file")
    for density in ("-1", "0"):
        _refused(tmp_path, ["import", "cav", "--density", density, "--out", "o.nc"], r"--density .* must be a positive number")
    r = runner.invoke(app, ["import", str(case), "--out", str(tmp_path / "ok.nc")])
    assert r.exit_code == 0, r.output  # the undamaged case still reads


def test_a_second_sweep_into_a_locked_directory_is_refused(tmp_path):
    import fcntl

    from lateralline.cfd.library import LOCK, _locked

    out = tmp_path / "sweep"
    out.mkdir()
    fd = os.open(out / LOCK, os.O_RDWR | os.O_CREAT)
    fcntl.flock(fd, fcntl.LOCK_EX)  # another run holds it
    os.pwrite(fd, b"4242", 0)
    from lateralline.errors import ConfigError

    with pytest.raises(ConfigError, match=r"in use by another `lateralline cfd` \(process 4242\)"):
        with _locked(out):
            pass
    os.close(fd)
    with _locked(out):  # released: the next run goes ahead
        pass
