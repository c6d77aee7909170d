"""OpenFOAM machinery (lateralline.cfd): meshes, cases, readers, sweeps, errors.

The tests that run OpenFOAM use coarse ``quick`` meshes (hundreds to a few
thousand cells) and short runs: seconds each. They skip, saying what to
install, when OpenFOAM, gmsh, foamlib or dask are missing.
"""

from __future__ import annotations

import errno
import json
import math
import os
import shutil
import subprocess
import sys
import time

import numpy as np
import pytest

from lateralline.cfd.analysis import limit_cycle, steady_convergence
from lateralline.cfd.case import Flow, SteadyRANS, TransientLaminar, vortex_perturbation, wind_axes
from lateralline.cfd.foamdict import write_foam_dict
from lateralline.cfd.geometry import (
    as_outline,
    circle_outline,
    joukowski_outline,
    naca4_outline,
    polygon_area,
    read_outline,
)
from lateralline.cfd.run import fatal_message, foam_env, parse_residuals, require_openfoam
from lateralline.errors import ConfigError, GeometryError, LateralLineError

needs_cfd = pytest.mark.requires("cfd")


def one_line(exc):
    msg = str(exc.value)
    assert "\n" not in msg, msg
    return msg


# ---------------------------------------------------------------- no OpenFOAM needed

def test_import_does_not_need_optional_packages():
    code = ("import sys, lateralline, lateralline.cfd.sweep, lateralline.cfd.solve, lateralline.cfd.read; "
            "bad = [m for m in ('gmsh', 'foamlib', 'dask', 'distributed') if m in sys.modules]; print(bad); "
            "sys.exit(1 if bad else 0)")
    r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr


def test_outline_checks():
    sq = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float)
    cw = as_outline(sq[::-1])
    assert polygon_area(cw) == pytest.approx(1.0)  # reversed to counter-clockwise
    bow = np.array([[0, 0], [1, 1], [1, 0], [0, 1]], float)  # a figure eight
    with pytest.raises(GeometryError) as e:
        as_outline(bow, "bowtie")
    assert "intersects itself" in one_line(e)
    with pytest.raises(GeometryError):
        as_outline(np.array([[0, 0], [1, 0], [2, 0]], float))  # no area
    xy, a, eps = joukowski_outline(0.192, 0.038)
    assert np.ptp(xy[:, 0]) == pytest.approx(0.192, rel=1e-4)
    assert np.ptp(xy[:, 1]) == pytest.approx(0.038, rel=1e-3)
    assert a == pytest.approx(0.04687, abs=2e-5) and eps == pytest.approx(0.181, abs=1e-3)


def test_naca_formula_thickness():
    xy = naca4_outline("NACA0012", 1.0, 401)
    assert np.ptp(xy[:, 1]) == pytest.approx(0.12, rel=2e-3)  # maximum thickness 12 % at x ~ 0.3
    assert xy[0, 0] == pytest.approx(1.0) and xy[:, 0].min() == pytest.approx(0.0, abs=1e-12)


def test_limit_cycle_on_a_known_signal():
    t = np.sort(np.random.default_rng(1).uniform(0, 60, 6000))  # unequal steps
    f, L, Q = 0.165, 2.0, 2.0  # St = f L / Q = 0.165
    cl = 0.33 * np.sin(2 * np.pi * f * t + 0.3)
    cd = 1.33 + 0.01 * np.sin(4 * np.pi * f * t)
    lc = limit_cycle(t, cl, cd, L, Q, t_min=10.0)
    assert lc.strouhal == pytest.approx(0.165, rel=2e-3)
    assert lc.strouhal_fft == pytest.approx(0.165, rel=5e-3)
    assert lc.cd_mean == pytest.approx(1.33, abs=2e-3)
    assert lc.cl_amplitude == pytest.approx(0.33, rel=1e-2)
    assert lc.settled and lc.periods >= 7


def test_log_parsing_and_convergence_verdict():
    log = "".join(f"Time = {i}\nsmoothSolver:  Solving for Ux, Initial residual = {10.0 ** -i}, Final residual = 1e-9, "
                  f"No Iterations 2\nGAMG:  Solving for p, Initial residual = {2 * 10.0 ** -i}, Final residual = 1e-9, "
                  "No Iterations 3\n" for i in range(1, 6))
    t, res = parse_residuals(log)
    assert t.tolist() == [1, 2, 3, 4, 5] and res["p"][-1] == pytest.approx(2e-5)
    n = 300
    coeffs = {"Cl": np.full(n, 0.4), "Cd": np.full(n, 0.02)}
    ok = steady_convergence(log + "\nSIMPLE solution converged in 5 iterations\n", coeffs)
    assert ok.converged, ok.reason
    coeffs["Cl"] = 0.4 + 0.05 * np.sin(np.arange(n))  # oscillating lift: not converged
    bad = steady_convergence(log + "\nSIMPLE solution converged in 5 iterations\n", coeffs)
    assert not bad.converged and "not settled" in bad.reason
    assert "cannot find file" in fatal_message("\n--> FOAM FATAL ERROR: \ncannot find file \"x\"\n\n    From function f\n")


def test_wind_axes_and_flow():
    drag, lift = wind_axes(30.0)
    assert np.dot(drag, lift) == pytest.approx(0.0, abs=1e-15)
    assert Flow(2.0, 30.0).velocity == pytest.approx([math.sqrt(3), 1.0])  # (Q cos a, Q sin a)
    assert lift[1] > 0 and lift[0] < 0  # lift is up for flow from -x
    with pytest.raises(ConfigError) as e:
        Flow(-1.0, 0.0)
    assert "speed" in one_line(e)


def test_openfoam_missing_is_one_line(monkeypatch):
    monkeypatch.setenv("PATH", "")
    with pytest.raises(ConfigError) as e:
        require_openfoam()
    assert "apt-get install -y openfoam" in one_line(e)
    env = foam_env()
    env["FOAM_ETC"] = "/nonexistent/etc"
    env["PATH"] = os.defpath + ":/usr/bin"
    if shutil.which("simpleFoam", path=env["PATH"]):
        with pytest.raises(ConfigError) as e:
            require_openfoam(env=env)
        assert "FOAM_ETC" in one_line(e)


@pytest.mark.requires("foamlib")
def test_foam_dictionary_syntax_reads_back(tmp_path):
    import foamlib
    write_foam_dict(tmp_path / "d", "d", {"a": 1.5, "b": "(1 0 0)", "c": {"d": "uniform 0", '"(k|omega)"': 1e-6},
                                          "e": ["(0 0 0)", "(1 2 3)"], "f": True})
    d = foamlib.FoamFile(tmp_path / "d")
    assert d["a"] == 1.5 and list(d["b"]) == [1, 0, 0] and d["c"]["d"] == 0 and d["c"]['"(k|omega)"'] == 1e-6
    assert np.allclose(np.asarray(d["e"], float), [[0, 0, 0], [1, 2, 3]]) and d["f"] is True


# ---------------------------------------------------------------- meshes

@needs_cfd
def test_mesh_circle_area_and_quality(tmp_path):
    from lateralline.cfd.mesh import gmsh_mesh, read_mesh_meta, resolution
    from lateralline.cfd.read import read_cell_geometry

    res = resolution("quick", "laminar")
    info = gmsh_mesh(tmp_path / "c", circle_outline(1.0, 400), 1.0, res=res, name="circle")
    assert info.ok and info.cells > 300 and info.wall_faces == res.n_wall
    assert info.max_non_orthogonality < 70 and np.isfinite(info.max_skewness) and info.max_aspect_ratio > 1
    meta = read_mesh_meta(tmp_path / "c")
    geo = read_cell_geometry(tmp_path / "c")
    # independent reference: inscribed regular polygons of the far circle and of the body circle
    R, n_far, m = res.far_radius, meta["far_nodes"], res.n_wall
    expected = 0.5 * n_far * R**2 * math.sin(2 * math.pi / n_far) - 0.5 * m * 0.25 * math.sin(2 * math.pi / m)
    assert geo["area"].sum() == pytest.approx(expected, rel=2e-3)
    assert np.all(geo["area"] > 0)
    r = np.hypot(geo["wall_x"], geo["wall_y"])
    assert np.all(r <= 0.5 + 1e-9) and np.all(r >= 0.5 * math.cos(1.1 * math.pi / m))  # face centres on chords of the circle


@needs_cfd
def test_blockmesh_ogrid_circle(tmp_path):
    from lateralline.cfd.ogrid import circle_ogrid_mesh
    from lateralline.cfd.read import read_cell_geometry

    info = circle_ogrid_mesh(tmp_path / "o", diameter=1.0, far_radius=10.0, n_around=64, first_layer=0.01)
    assert info.ok and info.generator == "blockMesh" and info.wall_faces == 64
    assert info.max_non_orthogonality < 1.0  # an orthogonal O-grid
    geo = read_cell_geometry(tmp_path / "o")
    # arcs are exact in blockMesh up to the face discretisation: between inscribed polygon and circle areas
    exact = math.pi * (100.0 - 0.25)
    assert 0.995 * exact < geo["area"].sum() < exact
    assert info.cells == 64 * int(np.ceil(np.log(20.0) / (2 * np.pi / 64)))


@needs_cfd
def test_mesh_naca0012_keeps_sharp_trailing_edge(tmp_path):
    from lateralline.cfd.mesh import gmsh_mesh, read_mesh_meta, resolution

    info = gmsh_mesh(tmp_path / "n", naca4_outline("0012", 1.0), 1.0, sharp_te=True, res=resolution("quick"), name="NACA0012")
    assert info.ok and info.wall_faces == 48
    wall = np.asarray(read_mesh_meta(tmp_path / "n")["wall"])
    assert wall[0] == pytest.approx([1.0, 0.0], abs=1e-9)  # node 0 is the trailing edge itself
    assert polygon_area(wall) == pytest.approx(0.685 * 0.12, rel=0.02)  # NACA 4-digit area ~ 0.685 t c


@needs_cfd
def test_wake_box_of_an_off_axis_body(tmp_path):
    """The wake refinement's expression takes any centre (here y = -1e-18 and x < 0: exponents and signs)."""
    from lateralline.cfd.mesh import gmsh_mesh, resolution

    xy, _, _ = joukowski_outline(0.192, 0.038, n=200)
    xy = xy + [-0.3, -1e-18]
    info = gmsh_mesh(tmp_path / "w", xy, 0.192, sharp_te=True, res=resolution("quick", wake_length=1.0, wake_size=0.05),
                     name="off-axis")
    plain = gmsh_mesh(tmp_path / "p", xy, 0.192, sharp_te=True, res=resolution("quick"), name="no wake box")
    assert info.ok and info.cells > 1.2 * plain.cells  # the wake box adds cells


@needs_cfd
def test_mesh_from_coordinate_file(tmp_path):
    from lateralline.cfd.mesh import gmsh_mesh, resolution

    th = np.linspace(0, 2 * np.pi, 91)[:-1]
    f = tmp_path / "ellipse.dat"
    f.write_text("ellipse 2:1 (Selig-style title line)\n" + "".join(f"{0.5 * np.cos(t):.6f}  {0.25 * np.sin(t):.6f}\n" for t in th))
    xy = read_outline(f)
    assert xy.shape == (90, 2)
    info = gmsh_mesh(tmp_path / "e", xy, 1.0, res=resolution("quick"), name="ellipse")
    assert info.ok and info.cells > 300


@needs_cfd
def test_self_intersecting_outline_cannot_be_meshed(tmp_path):
    from lateralline.cfd.mesh import gmsh_mesh, resolution

    th = np.linspace(0, 2 * np.pi, 200, endpoint=False)
    eight = np.column_stack([np.sin(th), np.sin(th) * np.cos(th)])
    with pytest.raises(GeometryError) as e:
        gmsh_mesh(tmp_path / "bad", eight, 1.0, res=resolution("quick"), name="figure-eight")
    assert "figure-eight" in one_line(e) and "intersects itself" in str(e.value)


# ---------------------------------------------------------------- cases

@needs_cfd
def test_steady_laminar_cylinder_re20_drag_and_mass(tmp_path):
    from lateralline.cfd.mesh import resolution
    from lateralline.cfd.read import PointInterpolator, boundary_flux, read_fields
    from lateralline.cfd.solve import solve_steady

    flow = Flow(1.0, 0.0, nu=0.05, rho=1000.0)  # Re = 20: steady, attached wake bubble
    res = resolution("quick", "laminar", far_radius=30.0, n_wall=64)
    r = solve_steady(tmp_path / "re20", flow, SteadyRANS(iterations=500, turbulence="laminar"),
                     outline=circle_outline(1.0, 256), length=1.0, res=res)
    assert r.converged, r.reason
    # Dennis & Chang (1970) CD = 2.045 at Re = 20; Fornberg (1980) 2.00; Tritton's experiments ~ 2.1
    assert r.cd == pytest.approx(2.05, rel=0.05)
    assert abs(r.cl) < 0.03
    f = read_fields(tmp_path / "re20")
    n = f.x.size
    for a in (f.u, f.v, f.p, f.area):
        assert a.shape == (n,) and np.all(np.isfinite(a))
    assert f.wall_p.shape == (64,) and f.wall_x.shape == (64,)
    assert f.wall_x[np.argmax(f.wall_p)] < -0.45  # the stagnation point is at the front
    # the pressure is in Pa: 0.5 rho U^2 = 500 Pa; stagnation Cp at Re = 20 is above 1 (viscous)
    assert 1.0 < f.wall_p.max() / 500.0 < 1.6
    flux = boundary_flux(tmp_path / "re20")
    assert abs(flux["farfield"]) < 1e-6 * 1.0 * 2 * 30.0 * 0.1  # in = out to 1e-6 of Q * 2R * span
    assert flux["body"] == 0.0
    ip = PointInterpolator(f, np.array([-5.0, 0.0, 0.0]), np.array([0.0, 0.0, 0.3]))
    u = ip(f.u)
    assert np.isnan(u[1]) and not np.isnan(u[0]) and np.isnan(u[2])  # (0, 0) and (0, 0.3) inside the body
    assert u[0] == pytest.approx(0.9, abs=0.1)  # upstream, slowed towards the stagnation point


@needs_cfd
def test_transient_cylinder_sheds_and_probes_agree(tmp_path):
    from lateralline.cfd.mesh import gmsh_mesh, resolution
    from lateralline.cfd.read import read_fields, read_probes
    from lateralline.cfd.solve import solve_transient

    case = tmp_path / "cyl"
    res = resolution("quick", "laminar", wake_length=6.0, wake_size=0.25, wake_half_width=1.0)
    gmsh_mesh(case, circle_outline(1.0, 256), 1.0, res=res, name="cylinder")
    flow = Flow(1.0, 0.0, nu=0.01, rho=1.0)  # Re = 100
    probes = circle_outline(1.0, 8)
    out = solve_transient(case, flow, TransientLaminar(end_time=40.0, max_courant=0.9, delta_t=0.01), probes=probes,
                          initial_velocity=lambda x, y: vortex_perturbation(x, y, flow), t_stats=20.0)
    lc = out["limit_cycle"]
    # a coarse mesh in a small domain (8 D): shedding at roughly the right frequency and drag
    assert lc.strouhal == pytest.approx(0.165, rel=0.15)
    assert lc.cd_mean == pytest.approx(1.35, rel=0.12)
    assert 0.15 < lc.cl_amplitude < 0.6
    assert out["max_courant"] < 1.5
    t, pts, p = read_probes(case)
    assert p.shape == (len(t), 8) and np.all(np.diff(t) > 0) and pts.shape == (8, 3)
    f = read_fields(case)
    assert t[-1] == pytest.approx(f.time)
    for k, (x, y) in enumerate(probes):  # both are wall-face values: a probe on a wall node may take either face's
        d = np.hypot(f.wall_x - x, f.wall_y - y)
        ties = np.flatnonzero(d <= d.min() * (1 + 1e-6) + 1e-12)
        assert np.min(np.abs(f.wall_p[ties] - p[-1, k])) < 1e-9


@needs_cfd
def test_steady_run_stops_when_forces_settle(tmp_path):
    from lateralline.cfd.mesh import resolution
    from lateralline.cfd.solve import solve_steady

    xy, _, _ = joukowski_outline()
    solver = SteadyRANS(iterations=5000, min_iterations=200, stop_window=100, stop_tol=1e-3, residual_p=1e-12,
                        residual_U=1e-12, residual_turb=1e-12)  # residual targets out of reach: only the early stop ends it
    r = solve_steady(tmp_path / "f", Flow(0.3, 4.0), solver, outline=xy, length=0.192, sharp_te=True, res=resolution("quick"))
    assert r.converged, r.reason
    assert 200 <= r.iterations < 5000
    assert (tmp_path / "f" / str(r.iterations) / "U").is_file()  # the fields of the last iteration were written


# ---------------------------------------------------------------- sweeps

def _foil_cases(alphas=(-4.0, 0.0, 4.0), iterations=150):
    from lateralline.cfd.mesh import resolution
    from lateralline.cfd.sweep import BodyOutline, library_cases

    xy, _, _ = joukowski_outline()
    gx, gy = np.meshgrid(np.linspace(-0.192, 0.192, 9), np.linspace(-0.096, 0.096, 5))
    return library_cases(BodyOutline(xy, 0.192, True, "joukowski"), [0.3], alphas, res=resolution("quick"),
                         solver=SteadyRANS(iterations=iterations), field_points=np.column_stack([gx.ravel(), gy.ravel()]),
                         surface_points=xy[::20])


@needs_cfd
def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    from lateralline.cfd.sweep import load_library, run_sweep

    cases = _foil_cases()
    seen = []

    def stop_after_two(state):
        seen.append(state["done"])
        if state["done"] == 2:
            raise KeyboardInterrupt  # the user stops the sweep after two cases

    with pytest.raises(KeyboardInterrupt):
        run_sweep(cases, tmp_path, scheduler="serial", progress=stop_after_two)
    records = {p.parent.name: json.loads(p.read_text()) for p in tmp_path.glob("cases/*/done.json")}
    assert len(records) == 2
    (tmp_path / "cases" / cases[2].name / "case").mkdir(parents=True)  # debris of the interrupted third case
    r = run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    assert r["ran"] == [cases[2].name] and sorted(r["skipped"]) == sorted(records)
    for name, rec in records.items():  # finished cases untouched
        assert json.loads((tmp_path / "cases" / name / "done.json").read_text())["finished_at"] == rec["finished_at"]
    again = run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    assert again["ran"] == [] and len(again["skipped"]) == 3
    lib = load_library(tmp_path)
    assert lib["alpha_deg"].tolist() == [-4.0, 0.0, 4.0]
    assert lib["field_u"].shape == (3, 45) and lib["surface_p"].shape == (3, 20) and lib["field_u"].dtype == np.float32
    # a symmetric foil: CL(-a) = -CL(a), CL(0) = 0 (to the asymmetry of the unstructured quick mesh); lift up for alpha > 0
    assert lib["cl"][2] > 0.2 and lib["cl"][0] == pytest.approx(-lib["cl"][2], rel=0.06)  # quick mesh: not symmetric
    assert abs(lib["cl"][1]) < 0.02 and np.all(lib["cd"] > 0)


@needs_cfd
def test_two_worker_dask_cluster_runs_a_sweep(tmp_path):
    from lateralline.cfd.sweep import load_library, run_sweep

    states = []
    r = run_sweep(_foil_cases((0.0, 4.0)), tmp_path, n_workers=2, progress=states.append)
    assert sorted(r["done"]) == sorted(r["ran"]) and len(r["ran"]) == 2 and not r["failed"]
    assert states[-1]["done"] == 2 and states[-1]["running"] == 0
    lib = load_library(tmp_path)
    assert lib["cl"][1] > lib["cl"][0] + 0.2
    pids = {json.loads(p.read_text())["pid"] for p in tmp_path.glob("cases/*/done.json")}
    assert os.getpid() not in pids  # ran in worker processes


@needs_cfd
def test_failed_case_is_retried_once_and_reported(tmp_path):
    from dataclasses import replace

    from lateralline.cfd.sweep import run_sweep

    good, bad = _foil_cases((0.0, 4.0))
    bad = replace(bad, timeout=1e-3)  # the solver is killed at once
    msgs = []
    r = run_sweep([good, bad], tmp_path, scheduler="serial", progress=lambda s: msgs.append(s["last"]))
    assert r["ran"] == [good.name] and list(r["failed"]) == [bad.name]
    assert "did not finish" in r["failed"][bad.name]
    assert sum("retrying" in m for m in msgs) == 1 and (tmp_path / "cases" / bad.name / "failed.json").is_file()


@needs_cfd
def test_scheduler_that_does_not_answer(tmp_path):
    from lateralline.cfd.sweep import run_sweep

    t0 = time.perf_counter()
    with pytest.raises(ConfigError) as e:
        run_sweep(_foil_cases((0.0,)), tmp_path, scheduler="tcp://127.0.0.1:9", connect_timeout=1.0, progress=False)
    assert "did not answer" in one_line(e) and "127.0.0.1:9" in str(e.value)
    assert time.perf_counter() - t0 < 20


def test_unwritable_output_directory(tmp_path):
    from lateralline.cfd.sweep import run_sweep

    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(ConfigError) as e:
        run_sweep(_foil_cases((0.0,)), blocker / "out", scheduler="serial", progress=False)
    assert "not writable" in one_line(e)


@needs_cfd
def test_full_disk_stops_with_one_line_and_keeps_finished_cases(tmp_path, monkeypatch):
    import lateralline.cfd.sweep as sweep

    real = sweep.write_npz
    calls = []

    def flaky(path, **arrays):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, **arrays)

    monkeypatch.setattr(sweep, "write_npz", flaky)
    cases = _foil_cases((0.0, 4.0))
    with pytest.raises(ConfigError) as e:
        sweep.run_sweep(cases, tmp_path, scheduler="serial", progress=False)
    msg = one_line(e)
    assert "No space left on device" in msg and "1 finished cases kept" in msg
    assert (tmp_path / "cases" / cases[0].name / "done.json").is_file()
    assert not (tmp_path / "cases" / cases[1].name / "done.json").exists()
    assert isinstance(e.value, LateralLineError)
