"""Cylinder wake at Re = 100 with OpenFOAM (pimpleFoam, laminar): validation and the shipped limit cycle.

Run:  python scripts/cfd_cylinder_re100.py            (about 10 min on 2 cores; needs OpenFOAM, gmsh, foamlib)
      python scripts/cfd_cylinder_re100.py --quick    (a coarse smoke run of this script, ~30 s; writes to /tmp)

D = 1 m, U = 1 m/s, nu = 0.01 m^2/s (Re = 100), rho = 1 kg/m^3 (so Pa = kinematic pressure); cylinder at the
origin, free stream along +x. Steps:

1. gmsh mesh: 160 wall faces, first cell 0.004 D, 8 % growth to 0.08 D of quad layers, wake box
   x in [0, 16] D, |y| < 2.5 D at 0.1 D cells (growing 0.1 per unit distance outside it), far field a circle of
   40 D radius (freestream inlet/outlet conditions).
2. Start from the free stream plus an off-axis Lamb-Oseen vortex (written explicitly as the initial field), so
   shedding starts within ~20 D/U instead of ~100; run to t = T1 (default 100).
3. Continue to T1 + 30 writing the fields every 0.15 (200 snapshots, ~5 shedding periods).
4. Strouhal number (upward zero crossings of CL over whole periods, FFT peak as a cross-check), mean CD,
   CL amplitude over the last whole periods.
5. POD of the limit cycle (area-weighted, mean removed, cells inside the DNS box x in [-5, 15], y in [-5, 5]);
   leading pair interpolated onto the Nek5000 DNS points and compared with the DNS's leading POD pair (mass-
   weighted POD of the DNS limit cycle from its coefficients): principal-angle cosines.
6. Writes docs/data/cfd_cylinder_re100.json (numbers) and src/lateralline/data/cylinder_re100_openfoam.npz
   (float32: u, v, p on an 81 x 41 grid over the DNS box and p at 128 surface points, at the 200 snapshot times).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from lateralline.cfd.case import Flow, TransientLaminar, vortex_perturbation
from lateralline.cfd.geometry import circle_outline
from lateralline.cfd.mesh import Resolution, gmsh_mesh
from lateralline.cfd.read import PointInterpolator, read_fields, read_probes
from lateralline.cfd.run import require_openfoam
from lateralline.cfd.solve import solve_transient
from lateralline.io.files import write_json, write_npz
from lateralline.io.openfoam import time_directories

ROOT = Path(__file__).resolve().parent.parent
DNS = ROOT.parent.parent / "shared" / "data" / "cylinder-re100-nek5000" / "cyl_re100_nek_pod.npz"
DNS_ALT = Path("/work/shared/data/cylinder-re100-nek5000/cyl_re100_nek_pod.npz")
BOX = (-5.0, 15.0, -5.0, 5.0)
N_SURF = 128


def dns_pair(path):
    """Leading POD pair of the DNS limit cycle, mass-weighted, from its coefficients."""
    d = np.load(path, allow_pickle=False)
    a = d["a"]
    t = d["t"]
    lc = t >= t[-1] - 100.0  # last 100 time units: the limit cycle of the DNS record
    af = a[lc] - a[lc].mean(axis=0)
    lam, vec = np.linalg.eigh(af.T @ af)
    order = np.argsort(lam)[::-1]
    modes = np.einsum("kcn,kj->jcn", d["modes_uv"], vec[:, order[:2]])  # (2, 2, N)
    energy = lam[order] / lam.sum()
    return d["x"], d["y"], d["mass_weights"], modes, energy


def principal_cosines(b1, b2, w):
    """Cosines of the principal angles between span(b1) and span(b2) under the weights w (columns = vectors)."""
    sw = np.sqrt(w)[:, None]
    q1, _ = np.linalg.qr(sw * b1)
    q2, _ = np.linalg.qr(sw * b2)
    return np.linalg.svd(q1.T @ q2, compute_uv=False)


def our_pod(case, times, box, n_keep=4):
    """Area-weighted POD (mean removed) of our snapshots at the cell centres inside the box."""
    f0 = read_fields(case, times[0])
    inb = (f0.x >= box[0]) & (f0.x <= box[1]) & (f0.y >= box[2]) & (f0.y <= box[3])
    U = []
    for t in times:
        f = read_fields(case, t)
        U.append(np.concatenate([f.u[inb], f.v[inb]]))
    X = np.array(U).T  # (2 n, T)
    X = X - X.mean(axis=1, keepdims=True)
    w = np.concatenate([f0.area[inb], f0.area[inb]])
    K = X.T @ (w[:, None] * X)
    lam, V = np.linalg.eigh(K)
    order = np.argsort(lam)[::-1]
    lam, V = lam[order], V[:, order]
    modes = X @ V[:, :n_keep] / np.sqrt(lam[:n_keep])
    return f0, inb, modes, lam / lam.sum()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="coarse smoke run of the script (results to /tmp)")
    ap.add_argument("--work", default=None, help="case directory (default /tmp/lateralline_cyl_re100[_quick])")
    ap.add_argument("--t1", type=float, default=None, help="end of the spin-up [D/U] (default 100; quick 30)")
    ap.add_argument("--n-procs", type=int, default=1, help="MPI processes for pimpleFoam")
    ap.add_argument("--n-wall", type=int, default=None, help="cells around the cylinder (default 160)")
    ap.add_argument("--wake-size", type=float, default=None, help="cell size in the wake box [D] (default 0.1)")
    ap.add_argument("--far-radius", type=float, default=40.0, help="far-field radius [D]")
    ap.add_argument("--max-co", type=float, default=0.9, help="largest Courant number")
    ap.add_argument("--domain", choices=["unconfined", "dns"], default="unconfined",
                    help="unconfined: far-field circle (the validation and the shipped data); dns: the Nek5000 DNS's own "
                         "domain, a channel x in [-5, 15], y in [-5, 5] with uniform inflow, slip side walls and a "
                         "zero-pressure outlet (no data file written)")
    args = ap.parse_args(argv)
    require_openfoam()
    quick = args.quick
    dns_domain = args.domain == "dns"
    tag = "_dns_domain" if dns_domain else ""
    work = Path(args.work or ("/tmp/lateralline_cyl_re100" + tag + ("_quick" if quick else "")))
    json_out = (Path("/tmp") if quick else ROOT / "docs" / "data") / f"cfd_cylinder_re100{tag}.json"
    npz_out = (Path("/tmp") if quick else ROOT / "src" / "lateralline" / "data") / "cylinder_re100_openfoam.npz"
    json_out.parent.mkdir(parents=True, exist_ok=True)
    n_wall = args.n_wall or (64 if quick else 160)
    wake = args.wake_size or (0.3 if quick else 0.1)
    t1 = args.t1 or (30.0 if quick else 100.0)
    t_span, dt_write = (12.0, 0.3) if quick else (30.0, 0.15)
    flow = Flow(1.0, 0.0, nu=0.01, rho=1.0)
    res = Resolution(n_wall=n_wall, first_layer=0.004 if not quick else 0.01, growth=1.08 if not quick else 1.2,
                     layer_thickness=0.08, far_radius=args.far_radius if not quick else 15.0, far_size=3.0,
                     wake_length=15.5, wake_half_width=2.5, wake_size=wake, thickness=0.1)
    if dns_domain:
        res = Resolution(**{**res.__dict__, "far_size": 0.25, "wake_length": 14.5})
    t0 = time.perf_counter()
    mesh = gmsh_mesh(work, circle_outline(1.0, 1024), 1.0, sharp_te=False, res=res, name="cylinder",
                     channel=BOX if dns_domain else None)
    t_mesh = time.perf_counter() - t0
    print(f"mesh: {mesh.cells} cells, {mesh.wall_faces} around, checkMesh {'OK' if mesh.ok else mesh.failures} ({t_mesh:.1f} s)")
    th = 2 * np.pi * np.arange(N_SURF) / N_SURF
    surf = 0.5 * np.column_stack([np.cos(th), np.sin(th)])  # 0 = rear stagnation point, counter-clockwise
    solver = TransientLaminar(end_time=t1, max_courant=args.max_co, delta_t=0.002)
    r1 = solve_transient(work, flow, solver, probes=surf, n_procs=args.n_procs,
                         initial_velocity=lambda x, y: vortex_perturbation(x, y, flow, centre=(1.0, 0.5), circulation=1.0, core=0.25))
    print(f"spin-up to t = {t1:g}: {r1['steps']} steps, {r1['wall_time']:.0f} s, max Co {r1['max_courant']:.2f}")
    r2 = solve_transient(work, flow, solver, probes=surf, restart=True, end_time=t1 + t_span, write_interval=dt_write,
                         t_stats=t1 - (10.0 if quick else 30.0), n_procs=args.n_procs)
    print(f"sampling to t = {t1 + t_span:g}: {r2['steps']} steps, {r2['wall_time']:.0f} s")
    if "limit_cycle" not in r2:
        sys.exit(f"no limit cycle: {r2.get('limit_cycle_error')}")
    lc = r2["limit_cycle"]
    coeffs = r2["coeffs"]
    tt = coeffs["time"]
    dts = np.diff(tt)
    print(f"St = {lc.strouhal:.4f} (FFT {lc.strouhal_fft:.4f}), mean CD = {lc.cd_mean:.4f}, CL amplitude = {lc.cl_amplitude:.4f},"
          f" {lc.periods} periods in [{lc.t_start:.1f}, {lc.t_end:.1f}], settled {lc.settled} (drift {lc.amplitude_drift:.2%})")

    # snapshots of the sampling run
    snaps = [t for t, _ in time_directories(work) if t > t1 + 1e-9]
    f0 = read_fields(work, snaps[0])
    gx = np.linspace(BOX[0], BOX[1], 81)
    gy = np.linspace(BOX[2], BOX[3], 41)
    GX, GY = np.meshgrid(gx, gy)
    ip = PointInterpolator(f0, GX.ravel(), GY.ravel())
    ang = np.arctan2(f0.wall_y, f0.wall_x)
    o = np.argsort(ang)
    angp = np.concatenate([ang[o] - 2 * np.pi, ang[o], ang[o] + 2 * np.pi])
    uu, vv, pp, ws = [], [], [], []
    for t in snaps:
        f = read_fields(work, t)
        uu.append(ip(f.u))
        vv.append(ip(f.v))
        pp.append(ip(f.p, f.wall_p))
        ws.append(np.interp(th, angp, np.tile(f.wall_p[o], 3)))
    shape = (len(snaps), len(gy), len(gx))

    def q(a):
        """float32 with the 11 lowest mantissa bits rounded off (relative precision 1.2e-4, far below the
        discretisation error) so that the file compresses to < 5 MB."""
        b = np.ascontiguousarray(np.asarray(a, dtype=np.float32)).view(np.uint32)
        fin = np.isfinite(b.view(np.float32))
        b = np.where(fin, (b + np.uint32(0x400)) & np.uint32(0xFFFFF800), b)
        return b.view(np.float32)

    # patchProbes (nearest wall face) agree with the wall-face values read from the fields at the same time
    tp, ppts, pv = read_probes(work)
    k_last = int(np.argmin(np.abs(tp - snaps[-1])))
    fl = read_fields(work, snaps[-1])
    nearest = [int(np.argmin(np.hypot(fl.wall_x - x, fl.wall_y - y))) for x, y in surf]
    probe_vs_field = float(np.nanmax(np.abs(pv[k_last] - fl.wall_p[nearest])))
    probe_vs_interpolated = float(np.nanmax(np.abs(pv[k_last] - ws[-1])))

    # POD and the DNS
    pod = {}
    dns_path = DNS if DNS.is_file() else DNS_ALT
    if dns_path.is_file():
        dx, dy, dw, dmodes, denergy = dns_pair(dns_path)
        fg, inb, modes, energy = our_pod(work, snaps, BOX)
        n_in = int(inb.sum())
        # interpolate our two leading modes (u and v parts) onto the DNS nodes
        ipd = PointInterpolator(fg, dx, dy)
        full = np.zeros((4, len(fg.x)))
        for j in range(2):
            full[2 * j, inb] = modes[:n_in, j]
            full[2 * j + 1, inb] = modes[n_in:, j]
        md = ipd(full)
        nan = int(np.isnan(md).any(axis=0).sum())
        md = np.nan_to_num(md)
        ours = np.column_stack([np.concatenate([md[0], md[1]]), np.concatenate([md[2], md[3]])])
        theirs = np.column_stack([np.concatenate([dmodes[j, 0], dmodes[j, 1]]) for j in range(2)])
        cos = principal_cosines(ours, theirs, np.concatenate([dw, dw]))
        # the same from the shipped (subsampled) grid data
        Xg = np.vstack([np.array(uu).reshape(len(snaps), -1).T, np.array(vv).reshape(len(snaps), -1).T])
        good = np.all(np.isfinite(Xg), axis=1)
        Xg = np.where(good[:, None], Xg - np.where(good[:, None], Xg, 0.0).mean(axis=1, keepdims=True), 0.0)
        ug, sg, _ = np.linalg.svd(Xg, full_matrices=False)
        from scipy.interpolate import RegularGridInterpolator

        def on_dns(vec):
            grid = vec.reshape(len(gy), len(gx))
            return RegularGridInterpolator((gy, gx), grid, bounds_error=False, fill_value=0.0)(np.column_stack([dy, dx]))

        n = GX.size
        og = np.column_stack([np.concatenate([on_dns(ug[:n, j]), on_dns(ug[n:, j])]) for j in range(2)])
        cos_grid = principal_cosines(og, theirs, np.concatenate([dw, dw]))
        pod = {"dns_file": str(dns_path), "principal_cosines_leading_pair": cos.tolist(),
               "principal_cosines_from_shipped_grid": cos_grid.tolist(),
               "energy_fractions_ours": energy[:6].tolist(), "energy_fractions_dns_limit_cycle": denergy[:6].tolist(),
               "dns_points_outside_our_mesh": nan, "our_cells_in_box": n_in, "snapshots": len(snaps)}
        print(f"POD leading pair vs DNS: principal-angle cosines {np.round(cos, 4)} (from the shipped grid {np.round(cos_grid, 4)}),"
              f" energy ours {np.round(energy[:2], 3)}, DNS {np.round(denergy[:2], 3)}")
    else:
        print(f"DNS data not found at {dns_path}: POD comparison skipped")

    if dns_path.is_file():  # the DNS's own shedding frequency, from its POD coefficients
        from lateralline.cfd.analysis import limit_cycle as _lc

        dd = np.load(dns_path, allow_pickle=False)
        pod["dns_strouhal_from_coefficients"] = _lc(dd["t"], dd["a"][:, 0], dd["a"][:, 0], 1.0, 1.0, t_min=200.0).strouhal
    results = {
        "case": ("circular cylinder, Re = 100, in the Nek5000 DNS's domain (channel x in [-5, 15], y in [-5, 5], slip side "
                 "walls: blockage 10 %)" if dns_domain else "circular cylinder, Re = 100, unconfined (far-field circle)")
                + ", laminar pimpleFoam (OpenFOAM v1912)",
        "units": "D = 1 m, U = 1 m/s, nu = 0.01 m^2/s, rho = 1 kg/m^3",
        "strouhal": lc.strouhal, "strouhal_fft": lc.strouhal_fft, "cd_mean": lc.cd_mean, "cl_amplitude": lc.cl_amplitude,
        "cl_rms": lc.cl_rms, "periods": lc.periods, "window": [lc.t_start, lc.t_end], "limit_cycle_settled": lc.settled,
        "cl_amplitude_drift": lc.amplitude_drift,
        "reference": {"strouhal": 0.165, "strouhal_tolerance": 0.03, "cd_mean": 1.33, "cd_tolerance": 0.05,
                      "source": "Williamson 1996 (St 0.1644 parallel shedding); 2-D simulations CD 1.33-1.35"},
        "error": {"strouhal": lc.strouhal / 0.165 - 1.0, "cd_mean": lc.cd_mean / 1.33 - 1.0},
        "mesh": {**mesh.__dict__, "failures": list(mesh.failures), "first_layer_D": res.first_layer, "growth": res.growth,
                 "wake_box_D": [0.0, 0.5 + res.wake_length, -res.wake_half_width, res.wake_half_width],
                 "wake_cell_D": res.wake_size, "far_cell_D": res.far_size,
                 **({"channel_D": list(BOX)} if dns_domain else {"far_radius_D": res.far_radius})},
        "time_stepping": {"scheme": "backward (2nd order), PISO 2 correctors, LUST convection", "max_courant_setting": args.max_co,
                          "max_courant_seen_sampling": r2["max_courant"], "dt_mean_sampling": float(np.mean(dts[tt[1:] > t1])),
                          "dt_min_sampling": float(np.min(dts[tt[1:] > t1])), "steps_spin_up": r1["steps"],
                          "steps_sampling": r2["steps"], "spin_up_end": t1, "sampling_end": t1 + t_span, "write_interval": dt_write},
        "cpu_time_s": {"spin_up": r1.get("cpu_time"), "sampling": r2.get("cpu_time")},
        "wall_time_s": {"mesh": t_mesh, "spin_up": r1["wall_time"], "sampling": r2["wall_time"],
                        "total": time.perf_counter() - t0, "n_procs": args.n_procs, "machine": "2 cores"},
        "surface_probe_vs_field_max_abs_pa": probe_vs_field,
        "surface_probe_vs_angle_interpolated_max_abs_pa": probe_vs_interpolated,
        "pod_vs_dns": pod,
        "data_file": str(npz_out.relative_to(ROOT)) if not quick else str(npz_out),
    }
    write_json(json_out, results)
    if dns_domain:
        print(f"wrote {json_out}; total {time.perf_counter() - t0:.0f} s")
        return
    write_npz(
        npz_out, t=np.asarray(snaps, dtype=np.float32), x=gx.astype(np.float32), y=gy.astype(np.float32),
        u=q(np.reshape(uu, shape)), v=q(np.reshape(vv, shape)), p=q(np.reshape(pp, shape)), surface_theta=th.astype(np.float32), surface_x=surf[:, 0].astype(np.float32),
        surface_y=surf[:, 1].astype(np.float32), surface_p=q(ws),
        force_t=tt[tt >= t1 - 30].astype(np.float32), cl=coeffs["Cl"][tt >= t1 - 30].astype(np.float32),
        cd=coeffs["Cd"][tt >= t1 - 30].astype(np.float32),
        meta=np.array(json.dumps({"D": 1.0, "U": 1.0, "nu": 0.01, "rho": 1.0, "Re": 100.0, "solver": "OpenFOAM v1912 pimpleFoam laminar",
                                  "strouhal": lc.strouhal, "cd_mean": lc.cd_mean, "cells": mesh.cells,
                                  "u_v_p_shape": "(time, y, x); NaN inside the cylinder",
                                  "surface_theta": "polar angle from the rear stagnation point, counter-clockwise [rad]",
                                  "script": "scripts/cfd_cylinder_re100.py"})),
    )
    print(f"wrote {json_out} and {npz_out} ({npz_out.stat().st_size / 1e6:.2f} MB); total {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
