"""The shipped viscous snapshot libraries (default Joukowski robot, NACA 0012 of the same chord), made with OpenFOAM.

Run:  python scripts/cfd_joukowski_library.py [--workers 2] [--out DIR]     (resumable: rerun after an interruption)
      python scripts/cfd_joukowski_library.py --timing                       (also time a subset with 1 and 2 workers)
      python scripts/cfd_joukowski_library.py --body naca0012 --workers 1    (the second body: NACA 0012, chord 0.192 m)

Body: symmetric Joukowski foil, chord 0.192 m, thickness 0.038 m (the package's default robot), in the frame of the
map z = zeta + a^2 / zeta (trailing edge at z = 2a). Water: nu = 1.0e-6 m^2/s, rho = 1000 kg/m^3.
Grid of cases (reduced from the potential-flow library's 0.02 m/s x 2 deg): Q = 0.2, 0.25, 0.3, 0.35, 0.4 m/s
(Re = 3.8e4 ... 7.7e4) x alpha = -20, -16, ..., 20 deg (55 entries). Computed: alpha = 0, 4, ..., 20 (30 steady
RANS cases: simpleFoam, k-omega SST, the gmsh ``medium`` mesh, stopped when CL and CD have settled, at most 1200
iterations; a case that does not settle - the stalled foil at large alpha - is kept with converged = False and its
reason). The foil is symmetric, so alpha < 0 is the mirror image y -> -y of +|alpha| (v -> -v, CL -> -CL,
Cm -> -Cm, surface angle theta -> -theta); entries flagged ``mirrored``. ``--no-mirror`` computes them instead.

``--body naca0012``: a NACA 0012 (closed trailing edge, x^4 coefficient -0.1036) of the same chord 0.192 m, mid-chord
at the origin (the frame of the scenario's panel body, ``body.kind = "contour"``, ``contour = "NACA0012"``), same cases,
mesh and solver; surface points are 360 points uniform in arc length from the trailing edge counter-clockwise (upper
surface first), surface_theta = 2 pi s / S [rad] (s the arc length from the trailing edge, S the perimeter).

Writes src/lateralline/data/<body>_viscous_library.npz (float32): per case speed, alpha, converged, CL, CD, Cm;
u, v, p on the scenario's default field grid [-L, L] x [-L/2, L/2], 141 x 71 points (NaN inside the body), and the
surface pressure at the 360 probe-ring points (circle-plane angles 0, 1, ..., 359 deg, 0 = trailing edge).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import time
from pathlib import Path

import numpy as np

from lateralline.cfd.case import SteadyRANS
from lateralline.cfd.geometry import joukowski_outline, naca4_outline
from lateralline.cfd.mesh import resolution
from lateralline.cfd.sweep import BodyOutline, library_cases, load_library, run_sweep
from lateralline.io.files import write_json, write_npz

ROOT = Path(__file__).resolve().parent.parent
CHORD, THICK, NU, RHO = 0.192, 0.038, 1.0e-6, 1000.0
SPEEDS = (0.2, 0.25, 0.3, 0.35, 0.4)
ALPHAS = tuple(float(a) for a in range(-20, 21, 4))


def _q(a):
    """float32 with the 11 lowest mantissa bits rounded off (relative precision 1.2e-4) so the file compresses."""
    b = np.ascontiguousarray(np.asarray(a, dtype=np.float32)).view(np.uint32)
    fin = np.isfinite(b.view(np.float32))
    return np.where(fin, (b + np.uint32(0x400)) & np.uint32(0xFFFFF800), b).view(np.float32)


def _joukowski():
    xy, a, eps = joukowski_outline(CHORD, THICK, n=800)
    th = np.deg2rad(np.arange(360.0))
    zeta = -eps * a + a * (1 + eps) * np.exp(1j * th)
    zs = zeta + a * a / zeta
    meta = {"shape": "symmetric Joukowski", "chord_m": CHORD, "thickness_m": THICK, "a_m": a, "eps": eps,
            "frame": "map frame z = zeta + a^2/zeta, trailing edge at z = 2a, x head to tail"}
    return (BodyOutline(xy, CHORD, True, "joukowski"), th, np.column_stack([zs.real, zs.imag]), meta,
            "circle-plane angles 0..359 deg (0 = trailing edge, counter-clockwise), p [Pa]")


def _naca0012():
    xy = naca4_outline("0012", chord=CHORD, n_side=401, closed_te=True)
    xy = xy - [CHORD / 2, 0.0]  # mid-chord at the origin, as the scenario's panel body (bodies.panel_body(chord=...))
    closed = np.vstack([xy, xy[:1]])
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(closed, axis=0).T))])
    frac = np.arange(360.0) / 360.0
    surf = np.column_stack([np.interp(frac * s[-1], s, closed[:, 0]), np.interp(frac * s[-1], s, closed[:, 1])])
    meta = {"shape": "NACA 0012 (closed trailing edge, x^4 coefficient -0.1036)", "chord_m": CHORD,
            "thickness_m": 0.12 * CHORD, "perimeter_m": float(s[-1]),
            "frame": "mid-chord at the origin, leading edge at x = -c/2, trailing edge at x = +c/2, x head to tail"}
    return (BodyOutline(xy, CHORD, True, "naca0012"), 2.0 * np.pi * frac, surf, meta,
            "360 points uniform in arc length s from the trailing edge, counter-clockwise (upper surface first); "
            "surface_theta = 2 pi s / S [rad], S the perimeter; p [Pa]")


BODIES = {"joukowski": _joukowski, "naca0012": _naca0012}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=None, help="sweep directory (default /tmp/lateralline_<body>_library)")
    ap.add_argument("--mesh", default="medium")
    ap.add_argument("--iterations", type=int, default=1200)
    ap.add_argument("--no-mirror", action="store_true", help="compute alpha < 0 instead of mirroring alpha > 0")
    ap.add_argument("--speeds", type=float, nargs="+", default=list(SPEEDS), help="free-stream speeds [m/s]")
    ap.add_argument("--alphas", type=float, nargs="+", default=list(ALPHAS), help="angles of attack [deg]")
    ap.add_argument("--body", choices=sorted(BODIES), default="joukowski", help="which body's library")
    ap.add_argument("--data-out", default=None, help="the .npz written (default src/lateralline/data/<body>_viscous_library.npz)")
    ap.add_argument("--timing", action="store_true", help="time the 4 cases at Q = 0.3, alpha = -4..8 with 1 and 2 workers first")
    ap.add_argument("--scheduler", default=None, help="address of a running Dask scheduler (default: a local cluster)")
    args = ap.parse_args(argv)
    args.out = args.out or f"/tmp/lateralline_{args.body}_library"
    body, th, surf, body_meta, surface_meta = BODIES[args.body]()
    data_out = args.data_out or str(ROOT / "src" / "lateralline" / "data" / f"{args.body}_viscous_library.npz")
    L = CHORD
    gx, gy = np.linspace(-L, L, 141), np.linspace(-L / 2, L / 2, 71)
    GX, GY = np.meshgrid(gx, gy)
    res = resolution(args.mesh, "rans")
    solver = SteadyRANS(iterations=args.iterations)
    common = dict(res=res, solver=solver, field_points=np.column_stack([GX.ravel(), GY.ravel()]), surface_points=surf,
                  nu=NU, rho=RHO)
    timing = {}
    if args.timing:
        sub = library_cases(body, [0.3], [-4.0, 0.0, 4.0, 8.0], **common)
        for n in (1, 2):
            d = Path(args.out + f"_timing{n}")
            shutil.rmtree(d, ignore_errors=True)
            t0 = time.perf_counter()
            s = run_sweep(sub, d, n_workers=n, progress=False)
            timing[f"{n}_workers_s"] = time.perf_counter() - t0
            lib = load_library(d)
            timing[f"{n}_workers_case_wall_s"] = lib["wall_time"].tolist()
            print(f"timing: 4 cases with {n} worker(s): {timing[f'{n}_workers_s']:.0f} s (mesh included; {s['failed'] or 'no failures'})")
        timing["load_average_after"] = os.getloadavg()
        timing["cases"] = "Q = 0.3 m/s, alpha = -4, 0, 4, 8 deg (all converge), medium mesh, mesh generation included"
    alphas = args.alphas if args.no_mirror else [a for a in args.alphas if a >= 0]
    cases = library_cases(body, args.speeds, alphas, **common)
    t0 = time.perf_counter()
    s = run_sweep(cases, args.out, scheduler=args.scheduler, n_workers=args.workers)
    wall = time.perf_counter() - t0
    lib = load_library(args.out)
    keep = np.isin(lib["name"], [c.name for c in cases])
    lib = {k: v[keep] for k, v in lib.items()}
    lib_all = {k: lib[k] for k in ("finished_at", "wall_time", "cpu_time")}
    if keep.sum() != len(cases):
        print(f"warning: {len(cases) - int(keep.sum())} cases missing (failed: {s['failed']})")
    lib["mirrored"] = np.zeros(len(lib["name"]), bool)
    lib["field_u"], lib["field_v"], lib["field_p"] = (lib[k].reshape(-1, len(gy), len(gx)) for k in ("field_u", "field_v", "field_p"))
    if not args.no_mirror:
        m = lib["alpha_deg"] > 0
        mir = {k: v[m].copy() for k, v in lib.items()}
        mir["alpha_deg"] = -mir["alpha_deg"]
        for k in ("cl", "cm"):
            mir[k] = -mir[k]
        mir["field_u"], mir["field_p"] = mir["field_u"][:, ::-1, :], mir["field_p"][:, ::-1, :]
        mir["field_v"] = -mir["field_v"][:, ::-1, :]
        mir["surface_p"] = mir["surface_p"][:, (-np.arange(360)) % 360]  # theta -> -theta
        mir["mirrored"][:] = True
        mir["name"] = np.array([f"Q{q:.3f}_a{a:+05.1f}" for q, a in zip(mir["speed"], mir["alpha_deg"])])
        lib = {k: np.concatenate([lib[k], mir[k]]) for k in ("name", "reason", "speed", "alpha_deg", "converged", "cl", "cd",
                                                               "cm", "iterations", "wall_time", "mirrored", "field_u",
                                                               "field_v", "field_p", "surface_p")}
        o = np.lexsort((lib["alpha_deg"], lib["speed"]))
        lib = {k: v[o] for k, v in lib.items()}
    n = len(lib["name"])
    mesh_info = json.loads(next((Path(args.out) / "meshes").glob("*/mesh.json")).read_text())
    meta = {
        "body": body_meta,
        "fluid": {"nu_m2_s": NU, "rho_kg_m3": RHO},
        "solver": "OpenFOAM v1912 simpleFoam, k-omega SST (fully turbulent), Tu 0.5 %, nu_t/nu = 1",
        "stopping": f"CL, CD varied < {solver.stop_tol:g} over {solver.stop_window} iterations, or {solver.iterations} iterations",
        "mesh": mesh_info,
        "field_grid": "x in [-L, L] (141), y in [-L/2, L/2] (71), L = chord; u, v, p shape (case, y, x); NaN inside the body",
        "surface": surface_meta,
        "sweep_wall_time_s_this_run": wall, "sweep_workers": args.workers, "cases_run_now": len(s["ran"]),
        "sweep_span_s": float(np.max(lib_all["finished_at"]) - np.min(lib_all["finished_at"] - lib_all["wall_time"])),
        "case_wall_time_sum_s": float(np.sum(lib_all["wall_time"])), "case_solver_cpu_time_sum_s": float(np.nansum(lib_all["cpu_time"])),
        "timing": timing, "script": f"scripts/cfd_joukowski_library.py --body {args.body}",
        "not_converged": {str(nm): str(r) for nm, r, c in zip(lib["name"], lib["reason"], lib["converged"]) if not c},
        "mirrored": "alpha < 0 entries are mirror images of alpha > 0 (symmetric foil)" if not args.no_mirror else "none",
    }
    shape = (n, len(gy), len(gx))
    out = Path(data_out)
    write_npz(
        out, speed=lib["speed"].astype(np.float32), alpha_deg=lib["alpha_deg"].astype(np.float32), converged=lib["converged"],
        cl=lib["cl"].astype(np.float32), cd=lib["cd"].astype(np.float32), cm=lib["cm"].astype(np.float32),
        iterations=lib["iterations"].astype(np.int32), x=gx.astype(np.float32), y=gy.astype(np.float32),
        u=_q(lib["field_u"].reshape(shape)), v=_q(lib["field_v"].reshape(shape)), p=_q(lib["field_p"].reshape(shape)),
        mirrored=lib["mirrored"],
        surface_theta=th.astype(np.float32), surface_x=surf[:, 0].astype(np.float32), surface_y=surf[:, 1].astype(np.float32),
        surface_p=_q(lib["surface_p"]), meta=np.array(json.dumps(meta)),
    )
    write_json(out.with_suffix(".json") if out.parent != ROOT / "src" / "lateralline" / "data"
                      else ROOT / "docs" / "data" / f"cfd_{args.body}_library.json",
                      {**meta, "cases": [{"name": str(nm), "speed": float(q), "alpha_deg": float(al), "converged": bool(c),
                                          "cl": float(cl), "cd": float(cd), "cm": float(cm), "wall_time_s": float(w),
                                          "mirrored": bool(mi)}
                                         for nm, q, al, c, cl, cd, cm, w, mi in zip(lib["name"], lib["speed"], lib["alpha_deg"],
                                                                                     lib["converged"], lib["cl"], lib["cd"],
                                                                                     lib["cm"], lib["wall_time"], lib["mirrored"])]})
    print(f"wrote {out} ({out.stat().st_size / 1e6:.2f} MB): {n} cases, {int(lib['converged'].sum())} converged; sweep {wall:.0f} s")


if __name__ == "__main__":
    main()
