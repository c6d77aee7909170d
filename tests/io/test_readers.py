"""Readers: each format written with its own library (xarray/h5netcdf, scipy.io, h5py, numpy, csv text, meshio), read with ours, compared exactly.

Malformed inputs: one line naming the file and the problem, nothing written.
"""

import numpy as np
import pytest

from lateralline.bodies import joukowski_foil
from lateralline.errors import ModelFileError
from lateralline.flow import FieldGrid, SnapshotSet, generate_library
from lateralline.io import import_snapshots, load_snapshots, read_snapshots, save_snapshots

RNG = np.random.default_rng(7)
M, P, S = 4, 30, 5


def scattered():
    return SnapshotSet(
        u=RNG.normal(size=(M, P)), v=RNG.normal(size=(M, P)), p=RNG.normal(size=(M, P)), times=np.arange(M) * 0.1,
        field_points=RNG.normal(size=P) + 1j * RNG.normal(size=P), weights=RNG.uniform(0.1, 1, P),
        probe_theta=np.linspace(0, 6, S), probe_u=np.zeros((M, S)), probe_v=np.zeros((M, S)), probe_p=RNG.normal(size=(M, S)),
        probe_z=np.exp(1j * np.linspace(0, 6, S)), probe_arc=np.linspace(0, 6, S) * 1.0, attrs={"no_slip": True, "source": "test"},
    )


FIELDS = ("u", "v", "p", "times", "speed", "alpha", "weights", "probe_theta", "probe_u", "probe_v", "probe_p", "probe_z", "probe_arc")


def assert_same(a, b, fields=FIELDS):
    for name in fields:
        x, y = getattr(a, name), getattr(b, name)
        assert (x is None) == (y is None), name
        if x is not None:
            assert np.array_equal(x, y), name
    assert np.array_equal(a.points(), b.points())


def test_netcdf_round_trip_scattered(tmp_path):
    s = scattered()
    save_snapshots(s, tmp_path / "s.nc")
    back = read_snapshots(tmp_path / "s.nc")
    assert_same(s, back)
    assert back.attrs["no_slip"] is True and not back.is_structured


def test_netcdf_round_trip_grid_library(tmp_path):
    grid = FieldGrid(-0.2, 0.2, -0.1, 0.1, 15, 9)
    lib = generate_library(joukowski_foil(), grid, [0.2, 0.3], [0.0, 0.1], np.radians([160.0, 200.0]))
    save_snapshots(lib, tmp_path / "lib.nc")
    back = load_snapshots(tmp_path / "lib.nc")
    assert_same(lib, back)
    assert np.array_equal(back.mask, lib.mask) and back.attrs["body"] == lib.attrs["body"]


def test_netcdf_written_by_xarray_from_the_documented_layout(tmp_path):
    import xarray as xr

    u, v = RNG.normal(size=(3, 6)), RNG.normal(size=(3, 6))
    px, py = RNG.normal(size=6), RNG.normal(size=6)
    ds = xr.Dataset(
        {"u": (("snapshot", "point"), u, {"units": "m/s"}), "v": (("snapshot", "point"), v, {"units": "m/s"}),
         "point_x": ("point", px, {"units": "m"}), "point_y": ("point", py, {"units": "m"}),
         "speed": ("snapshot", [0.2, 0.3, 0.4], {"units": "m/s"}), "alpha": ("snapshot", [0.0, 0.1, 0.2], {"units": "rad"}),
         "probe_theta": ("probe", np.zeros(0))},
        attrs={"lateralline_kind": "SnapshotSet", "layout_version": 2},
    )
    ds.to_netcdf(tmp_path / "x.nc", engine="h5netcdf")
    back = read_snapshots(tmp_path / "x.nc")
    assert np.array_equal(back.u, u) and np.array_equal(back.points(), px + 1j * py) and np.array_equal(back.speed, [0.2, 0.3, 0.4])


def test_version_1_files_still_load(tmp_path):
    import xarray as xr

    mask = np.array([[True, False], [True, True]])
    u = RNG.normal(size=(2, 3))
    xr.Dataset(
        {"speed": ("snapshot", [0.2, 0.3]), "alpha": ("snapshot", [0.0, 0.1]), "mask": (("y", "x"), mask.astype(np.int8)),
         "u": (("snapshot", "point"), u), "v": (("snapshot", "point"), -u), "probe_theta": ("probe", [1.0]),
         "probe_u": (("snapshot", "probe"), [[1.0], [2.0]]), "probe_v": (("snapshot", "probe"), [[3.0], [4.0]])},
        coords={"x": ("x", [0.0, 1.0]), "y": ("y", [0.0, 2.0])}, attrs={"lateralline_kind": "SnapshotSet"},
    ).to_netcdf(tmp_path / "v1.nc", engine="h5netcdf")
    back = load_snapshots(tmp_path / "v1.nc")
    assert np.array_equal(back.mask, mask) and np.array_equal(back.u, u) and np.array_equal(back.probe_v, [[3.0], [4.0]])


def test_mat_v5_round_trip(tmp_path):
    import scipy.io

    s = scattered()
    z = s.points()
    scipy.io.savemat(tmp_path / "s.mat", {"U": s.u, "V": s.v, "p": s.p, "point_x": z.real, "point_y": z.imag, "weights": s.weights,
                                           "time": s.times, "speed": np.full(M, 0.3), "alpha_deg": np.arange(M) * 2.0})
    back = read_snapshots(tmp_path / "s.mat", names={"u": "U", "v": "V"})
    assert_same(s, back, ("u", "v", "p", "times", "weights"))
    assert np.array_equal(back.alpha, np.radians(np.arange(M) * 2.0))


def test_mat_v73_round_trip_with_h5py(tmp_path):
    import h5py

    s = scattered()
    path = tmp_path / "s73.mat"
    with h5py.File(path, "w", userblock_size=512) as f:
        for name, value in {"u": s.u, "v": s.v, "x": s.points().real, "y": s.points().imag, "weights": s.weights}.items():
            arr = np.atleast_2d(value)
            f.create_dataset(name, data=arr.T)  # MATLAB writes column-major: HDF5 sees the axes reversed
            f[name].attrs["MATLAB_class"] = np.bytes_("double")
    with open(path, "r+b") as f:
        # MATLAB's 128-byte header: text, subsystem offset, version 0x0200, endian indicator
        f.write(b"MATLAB 7.3 MAT-file, Platform: GLNXA64, Created on: Mon Jan  1 00:00:00 2024 HDF5 schema 1.00 .".ljust(116)
                + b"\x00" * 8 + b"\x00\x02" + b"IM")
    back = read_snapshots(path)
    assert np.array_equal(back.u, s.u) and np.array_equal(back.v, s.v) and np.array_equal(back.weights, s.weights)
    assert np.array_equal(back.points(), s.points())


def test_npz_round_trip_and_pickle_refused(tmp_path):
    s = scattered()
    z = s.points()
    np.savez(tmp_path / "s.npz", u=s.u, v=s.v, p=s.p, points=np.column_stack([z.real, z.imag]), weights=s.weights, time=s.times)
    assert_same(s, read_snapshots(tmp_path / "s.npz"), ("u", "v", "p", "times", "weights"))
    np.savez(tmp_path / "obj.npz", u=np.array([{"a": 1}], dtype=object), v=s.v)
    with pytest.raises(ModelFileError, match="never unpickled"):
        read_snapshots(tmp_path / "obj.npz")


def write_piv(folder, names, x, y, fields, sep=",", units=("m", "m/s")):
    folder.mkdir(exist_ok=True)
    for name, (u, v) in zip(names, fields):
        lines = [sep.join([f"x [{units[0]}]", f"y [{units[0]}]", f"u [{units[1]}]", f"v [{units[1]}]"])]
        lines += [sep.join(repr(float(c)) for c in row) for row in zip(x, y, u, v)]
        (folder / name).write_text("# exported\n" + "\n".join(lines) + "\n")


def test_piv_csv_with_a_name_pattern_and_tsv_with_a_side_table(tmp_path):
    x, y = RNG.uniform(0, 1, 20), RNG.uniform(0, 1, 20)
    fields = [(RNG.normal(size=20), RNG.normal(size=20)) for _ in range(3)]
    names = ["Q0.2_a-4.csv", "Q0.3_a0.csv", "Q0.4_a4.csv"]
    write_piv(tmp_path / "csv", names, x, y, fields)
    s = read_snapshots(tmp_path / "csv", pattern=r"Q(?P<speed>[0-9.]+)_a(?P<alpha_deg>-?[0-9.]+)\.csv")
    assert np.array_equal(s.u, np.array([f[0] for f in fields])) and np.array_equal(s.points(), x + 1j * y)
    assert np.array_equal(s.speed, [0.2, 0.3, 0.4]) and np.array_equal(s.alpha, np.radians([-4.0, 0.0, 4.0]))
    tsv = ["run1.tsv", "run2.tsv", "run3.tsv"]
    write_piv(tmp_path / "tsv", tsv, x, y, fields, sep="\t", units=("mm", "mm/s"))
    (tmp_path / "params.csv").write_text("file,time\nrun1.tsv,0.0\nrun2.tsv,0.5\nrun3.tsv,1.0\n")
    t = read_snapshots(tmp_path / "tsv", parameters=tmp_path / "params.csv")
    assert np.array_equal(t.times, [0.0, 0.5, 1.0]) and np.array_equal(t.v, np.array([f[1] for f in fields]) * 1e-3)
    assert np.array_equal(t.points(), x * 1e-3 + 1j * (y * 1e-3))


def test_vtk_point_and_cell_data_through_meshio(tmp_path):
    import meshio

    pts = np.array([[0, 0, 0], [2, 0, 0], [2, 1, 0], [0, 1, 0], [3, 0, 0], [3, 1, 0]], float)
    quads = np.array([[0, 1, 2, 3], [1, 4, 5, 2]])
    u = np.array([[1.5, -2.0, 0.0], [0.25, 4.0, 0.0]])
    meshio.Mesh(pts, [("quad", quads)], cell_data={"U": [u], "p": [np.array([5.0, 6.0])]}).write(tmp_path / "c.vtu")
    s = read_snapshots(tmp_path / "c.vtu")
    assert np.array_equal(s.u[0], u[:, 0]) and np.array_equal(s.p[0], [5.0, 6.0])
    assert np.array_equal(s.weights, [2.0, 1.0]) and np.array_equal(s.points(), [1.0 + 0.5j, 2.5 + 0.5j])  # rectangle areas, centres
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    pu = RNG.normal(size=(6, 3))
    meshio.Mesh(pts, [("triangle", tri)], point_data={"U": pu}).write(tmp_path / "p.vtk")
    s = read_snapshots(tmp_path / "p.vtk")
    assert np.array_equal(s.u[0], pu[:, 0]) and np.array_equal(s.v[0], pu[:, 1]) and s.weights is None


def test_import_streams_files_into_one_file(tmp_path):
    x, y = RNG.uniform(0, 1, 10), RNG.uniform(0, 1, 10)
    fields = [(RNG.normal(size=10), RNG.normal(size=10)) for _ in range(5)]
    write_piv(tmp_path / "in", [f"t{k}.csv" for k in range(5)], x, y, fields)
    seen = []
    n = import_snapshots(tmp_path / "in", tmp_path / "out.nc", pattern=r"t(?P<time>\d+)", progress=lambda k, m: seen.append((k, m)),
                         dtype="float32")
    assert n == 5 and seen == [(k, 5) for k in range(1, 6)]
    back = load_snapshots(tmp_path / "out.nc")
    assert np.array_equal(back.u, np.array([f[0] for f in fields]).astype(np.float32).astype(float))
    assert np.array_equal(back.times, np.arange(5.0))


# ------------------------------------------------------------------ malformed inputs
def test_missing_column_names_the_file_and_the_columns_found(tmp_path):
    (tmp_path / "a.csv").write_text("x,y,u\n0,0,1\n")
    with pytest.raises(ModelFileError, match=r"a\.csv: no column 'v'; columns found: x, y, u"):
        read_snapshots(tmp_path / "a.csv")


def test_nan_field_is_refused(tmp_path):
    (tmp_path / "a.csv").write_text("x,y,u,v\n0,0,1,2\n1,0,nan,2\n")
    with pytest.raises(ModelFileError, match=r"a\.csv: 1 missing \(NaN\) values in column 'u', first on data line 2"):
        read_snapshots(tmp_path / "a.csv")
    np.savez(tmp_path / "n.npz", u=np.array([[1.0, np.nan]]), v=np.zeros((1, 2)), x=np.zeros(2), y=np.ones(2))
    with pytest.raises(ModelFileError, match=r"n\.npz: 1 non-finite .* in 'u'"):
        read_snapshots(tmp_path / "n.npz")


def test_mismatched_point_counts_leave_nothing_behind(tmp_path):
    write_piv(tmp_path / "in", ["t0.csv"], [0.0, 1.0], [0.0, 0.0], [([1.0, 2.0], [0.0, 0.0])])
    write_piv(tmp_path / "in", ["t1.csv"], [0.0, 1.0, 2.0], [0.0, 0.0, 0.0], [([1.0, 2.0, 3.0], [0.0, 0.0, 0.0])])
    with pytest.raises(ModelFileError, match=r"t1\.csv: 3 field points, the first (input|file) has 2"):
        import_snapshots(tmp_path / "in", tmp_path / "out.nc")
    assert list(tmp_path.glob("*out.nc*")) == []
    with pytest.raises(ModelFileError, match=r"t1\.csv: 3 field points"):
        read_snapshots(tmp_path / "in")


@pytest.mark.parametrize("suffix", [".nc", ".npz", ".mat"])
def test_truncated_files(tmp_path, suffix):
    import scipy.io

    s = scattered()
    full = tmp_path / f"full{suffix}"
    if suffix == ".nc":
        save_snapshots(s, full)
    elif suffix == ".npz":
        np.savez(full, u=s.u, v=s.v, x=s.points().real, y=s.points().imag)
    else:
        scipy.io.savemat(full, {"u": s.u, "v": s.v, "x": s.points().real, "y": s.points().imag})
    cut = tmp_path / f"cut{suffix}"
    cut.write_bytes(full.read_bytes()[: full.stat().st_size // 2])
    with pytest.raises(ModelFileError, match=f"cut\\{suffix}"):
        read_snapshots(cut)


def test_unknown_format(tmp_path):
    (tmp_path / "a.xyz").write_text("1 2 3\n")
    with pytest.raises(ModelFileError, match=r"a\.xyz': unknown snapshot format '\.xyz'; known: netcdf"):
        read_snapshots(tmp_path / "a.xyz")


def test_mat_with_wrong_names_lists_the_names_found(tmp_path):
    import scipy.io

    scipy.io.savemat(tmp_path / "w.mat", {"Ux": np.ones((2, 3)), "Uy": np.ones((2, 3)), "X": np.zeros(3)})
    with pytest.raises(ModelFileError, match=r"w\.mat: no variable 'u' \(velocity u\); variables found: Ux, Uy, X"):
        read_snapshots(tmp_path / "w.mat")


def test_cli_import_error_is_one_line_and_writes_nothing(tmp_path):
    from typer.testing import CliRunner

    from lateralline.cli import app

    (tmp_path / "w.mat").write_bytes(b"not a mat file at all" * 10)
    res = CliRunner().invoke(app, ["import", str(tmp_path / "w.mat"), "--out", str(tmp_path / "o.nc")])
    assert res.exit_code == 3 and len(res.output.strip().splitlines()) == 1 and "w.mat" in res.output
    assert not (tmp_path / "o.nc").exists()


def test_scenario_library_file_is_the_imported_library(tmp_path):
    from lateralline.bodies import make_body
    from lateralline.offline import build_layout, build_library, load_scenario

    sc = load_scenario("joukowski", ["field.nx=21", "field.ny=11", "library.alpha_step_deg=10"])
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    lib = build_library(sc, body, layout)
    save_snapshots(lib, tmp_path / "lib.nc")
    (tmp_path / "s.toml").write_text('[field]\nnx = 21\nny = 11\n[library]\nalpha_step_deg = 10.0\nfile = "lib.nc"\n')
    sc2 = load_scenario(tmp_path / "s.toml")
    assert sc2.library.file == str((tmp_path / "lib.nc").resolve())
    assert_same(lib, build_library(sc2, body, layout))
    save_snapshots(scattered(), tmp_path / "sc.nc")
    with pytest.raises(ModelFileError, match="no flow parameters"):
        build_library(load_scenario("joukowski", [f"library.file='{tmp_path / 'sc.nc'}'"]), body, layout)
