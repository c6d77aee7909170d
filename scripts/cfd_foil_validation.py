"""The default Joukowski robot at Q = 0.3 m/s: OpenFOAM k-omega SST beside XFOIL (viscous) and the exact inviscid flow.

Run:  python scripts/cfd_foil_validation.py [--workers 2]     (needs OpenFOAM, gmsh, foamlib, dask and xfoil)

Foil: symmetric Joukowski, chord 0.192 m, thickness 0.038 m; water nu = 1.0e-6 m^2/s, Q = 0.3 m/s, so
Re = Q c / nu = 57 600; alpha = 0, 2, 4, 6 deg.

- OpenFOAM: simpleFoam k-omega SST (fully turbulent; free-stream Tu 0.5 %, nu_t/nu = 1), on two gmsh meshes
  (``medium``: 160 wall faces, first cell 3e-4 c; ``fine``: 320 wall faces, first cell 1.5e-4 c), far field 25-30 c.
- XFOIL 6.99 on the same coordinates (LOADed, normalised to unit chord), ``VISC 57600``, ``ITER 300``, the angle
  approached in 0.5 deg steps: free transition with e^N, Ncrit = 9 (quiet tunnel) and Ncrit = 4 (Mack's
  correlation for the RANS inlet's Tu = 0.5 %), and forced transition at 5 % chord on both sides.
- Inviscid: the exact Joukowski solution with the Kutta condition, CL = 8 pi R sin(alpha) / c, R = a (1 + eps),
  and its surface Cp from the conformal map.

Writes docs/data/cfd_foil_validation.json, docs/data/cfd_foil_validation.csv and docs/img/cfd_foil_cp.png.
"""

from __future__ import annotations

import argparse
import csv
import io
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from lateralline.cfd.case import SteadyRANS
from lateralline.cfd.geometry import joukowski_outline
from lateralline.cfd.mesh import resolution
from lateralline.cfd.sweep import BodyOutline, library_cases, load_library, run_sweep
from lateralline.io.files import write_bytes, write_json, write_text

ROOT = Path(__file__).resolve().parent.parent
CHORD, THICK, Q, NU, RHO = 0.192, 0.038, 0.3, 1.0e-6, 1000.0
ALPHAS = (0.0, 2.0, 4.0, 6.0)
RE = Q * CHORD / NU
# XFOIL transition settings: e^N with Ncrit 9 (a quiet tunnel, Tu ~ 0.07 %), Ncrit 4 (Mack's correlation for the
# RANS inlet's Tu = 0.5 %), and transition forced at 5 % chord on both sides (a fully turbulent boundary layer)
XFOIL_VARIANTS = {"xfoil_ncrit9": ["VPAR", "N 9", ""], "xfoil_ncrit4": ["VPAR", "N 4", ""],
                  "xfoil_forced5pct": ["VPAR", "N 9", "XTR 0.05 0.05", ""]}


def inviscid(a, eps, alpha_deg, theta):
    """Exact Joukowski flow with the Kutta condition: CL and surface Cp at circle-plane angles theta."""
    al = np.deg2rad(alpha_deg)
    R, zc = a * (1 + eps), -eps * a
    zeta = zc + R * np.exp(1j * theta)
    gam = 4 * np.pi * Q * R * np.sin(al)  # clockwise positive
    w_zeta = Q * (np.exp(-1j * al) - R**2 * np.exp(1j * al) / (zeta - zc) ** 2) + 1j * gam / (2 * np.pi * (zeta - zc))
    w = w_zeta / (1 - a**2 / zeta**2)
    z = zeta + a**2 / zeta
    return 8 * np.pi * R * np.sin(al) / CHORD, z, 1 - np.abs(w) ** 2 / Q**2


def _xfoil(coords, cmds_extra, tmp):
    """Run XFOIL on unit-chord coordinates; returns {alpha: (CL, CD, xtr_top, xtr_bot, CM)} and {alpha: (x, cp)}."""
    write_text(tmp / "foil.dat", "joukowski\n" + "".join(f"{x:.8f} {y:.8f}\n" for x, y in coords))
    steps = np.arange(0.0, max(ALPHAS) + 1e-9, 0.5)
    cmds = ["PLOP", "G", "", "LOAD foil.dat", "PPAR", "N 300", "", "", "OPER", f"VISC {RE:.0f}", "ITER 300", *cmds_extra,
            "PACC", "polar.txt", ""]
    for a in steps:
        cmds.append(f"ALFA {a:g}")
        if any(abs(a - t) < 1e-9 for t in ALPHAS):
            cmds.append(f"CPWR cp{a:g}.txt")
    cmds += ["", "QUIT"]
    for f in tmp.glob("cp*.txt"):
        f.unlink()
    (tmp / "polar.txt").unlink(missing_ok=True)
    stub = tmp / "libnofpe.so"
    if not stub.is_file():  # XFOIL traps floating-point exceptions (also in harmless places): disable that
        write_text(tmp / "nofpe.c", "void _gfortran_set_fpe(int val) { (void)val; }\n")
        subprocess.run(["cc", "-shared", "-fPIC", "-o", str(stub), str(tmp / "nofpe.c")], check=True)
    r = subprocess.run(["xfoil"], input="\n".join(cmds) + "\n", text=True, cwd=tmp, capture_output=True, timeout=300,
                       env={**os.environ, "LD_PRELOAD": str(stub)})
    polar = {}
    for line in (tmp / "polar.txt").read_text().splitlines() if (tmp / "polar.txt").is_file() else []:
        p = line.split()
        try:
            al = float(p[0])
            polar[round(al, 3)] = (float(p[1]), float(p[2]), float(p[5]), float(p[6]), float(p[4]))
        except (ValueError, IndexError):
            continue
    cps = {}
    for a in ALPHAS:
        f = tmp / f"cp{a:g}.txt"
        if f.is_file() and round(a, 3) in polar:
            d = np.loadtxt(f, comments="#")
            cps[a] = (d[:, 0], d[:, -1])
    return polar, cps, r.stdout


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="/tmp/lateralline_foil_validation", help="sweep directory (resumable)")
    ap.add_argument("--meshes", default="medium,fine")
    args = ap.parse_args(argv)
    if shutil.which("xfoil") is None:
        sys.exit("xfoil not found: apt-get install -y xfoil")
    xy, a, eps = joukowski_outline(CHORD, THICK, n=800)
    body = BodyOutline(xy, CHORD, True, "joukowski")
    x_le = xy[:, 0].min()

    # OpenFOAM
    t0 = time.perf_counter()
    cfd = {}
    surf_th = np.linspace(0, 2 * np.pi, 721)[:-1]
    _, surf_z, _ = inviscid(a, eps, 0.0, surf_th)
    surf = np.column_stack([surf_z.real, surf_z.imag])
    for mesh_name in args.meshes.split(","):
        res = resolution(mesh_name, "rans")
        cases = library_cases(body, [Q], ALPHAS, res=res, solver=SteadyRANS(iterations=4000), surface_points=surf)
        out = Path(args.out) / mesh_name
        s = run_sweep(cases, out, n_workers=args.workers)
        lib = load_library(out)
        mesh_info = __import__("json").loads(next((out / "meshes").glob("*/mesh.json")).read_text())
        cfd[mesh_name] = {"lib": lib, "sweep": s, "mesh": mesh_info}
        print(f"{mesh_name}: {mesh_info['cells']} cells; CL {np.round(lib['cl'], 4)}; converged {lib['converged']}; "
              f"sweep {s['wall_time']:.0f} s")
    t_cfd = time.perf_counter() - t0

    # XFOIL on the same coordinates, unit chord, leading edge at 0
    unit = (xy - [x_le, 0.0]) / CHORD
    unit = np.vstack([unit, unit[:1]])
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        pts = unit[::2] if len(unit) > 360 else unit
        xf = {tag: _xfoil(pts, cmds, tmp) for tag, cmds in XFOIL_VARIANTS.items()}

    rows = []
    for al in ALPHAS:
        cl_inv, _, _ = inviscid(a, eps, al, np.array([1.0]))
        row = {"alpha_deg": al, "cl_inviscid_exact": float(cl_inv)}
        for m, v in cfd.items():
            k = int(np.argmin(np.abs(v["lib"]["alpha_deg"] - al)))
            row[f"cl_sst_{m}"] = float(v["lib"]["cl"][k])
            row[f"cd_sst_{m}"] = float(v["lib"]["cd"][k])
            row[f"cm_sst_{m}"] = float(v["lib"]["cm"][k])
            row[f"converged_sst_{m}"] = bool(v["lib"]["converged"][k])
        for tag, (pol, _, _) in xf.items():
            p = pol.get(round(al, 3))
            row[f"cl_{tag}"] = p[0] if p else None
            row[f"cd_{tag}"] = p[1] if p else None
            row[f"cm_{tag}"] = p[4] if p else None
            row[f"xtr_top_{tag}"] = p[2] if p else None
            row[f"xtr_bot_{tag}"] = p[3] if p else None
        best = f"cl_sst_{list(cfd)[-1]}"
        for tag in xf:
            ref = row[f"cl_{tag}"]
            row[f"sst_vs_{tag}_pct"] = (100 * (row[best] / ref - 1) if ref and abs(ref) > 1e-3 else None)
        row["sst_vs_inviscid_pct"] = 100 * (row[best] / row["cl_inviscid_exact"] - 1) if al else None
        rows.append(row)
    keys = list(rows[0])
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=keys)
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if v is None else (f"{v:.5g}" if isinstance(v, float) else v)) for k, v in r.items()})
    (ROOT / "docs" / "data").mkdir(parents=True, exist_ok=True)
    write_text(ROOT / "docs" / "data" / "cfd_foil_validation.csv", buf.getvalue())
    summary = {
        "foil": {"chord_m": CHORD, "thickness_m": THICK, "a_m": a, "eps": eps, "R_m": a * (1 + eps)},
        "flow": {"speed_m_s": Q, "nu_m2_s": NU, "reynolds": RE, "sst_turbulence_intensity": 0.005, "sst_viscosity_ratio": 1.0},
        "meshes": {m: v["mesh"] for m, v in cfd.items()},
        "sst_reasons": {m: dict(zip(v["lib"]["name"].tolist(), v["lib"]["reason"].tolist())) for m, v in cfd.items()},
        "sst_wall_time_s": {m: dict(zip(v["lib"]["name"].tolist(), v["lib"]["wall_time"].tolist())) for m, v in cfd.items()},
        "cfd_total_wall_time_s": t_cfd, "workers": args.workers,
        "xfoil": {"settings": f"XFOIL 6.99, LOADed coordinates (unit chord), PPAR N 300, VISC {RE:.0f}, ITER 300, 0.5 deg steps",
                  "variants": {tag: " ".join(c for c in cmds if c) for tag, cmds in XFOIL_VARIANTS.items()},
                  "converged_alphas": {tag: sorted(v[0]) for tag, v in xf.items()},
                  "mack_ncrit": "Ncrit = -8.43 - 2.4 ln(Tu): Tu = 0.5 % (the RANS inlet) gives 4.3; 0.07 % gives 9"},
        "table": rows,
    }
    write_json(ROOT / "docs" / "data" / "cfd_foil_validation.json", summary)
    print(buf.getvalue())

    # figure: surface Cp at every alpha
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(1, len(ALPHAS), figsize=(4.2 * len(ALPHAS), 4.2), sharey=True)
    best = list(cfd)[-1]
    lib = cfd[best]["lib"]
    xs = (surf[:, 0] - x_le) / CHORD
    for ax, al in zip(axs, ALPHAS):
        _, z, cp_inv = inviscid(a, eps, al, surf_th)
        ok = np.abs(surf_th) > 0.02
        ax.plot(((z.real - x_le) / CHORD)[ok], cp_inv[ok], "k-", lw=1, label="inviscid (exact)")
        k = int(np.argmin(np.abs(lib["alpha_deg"] - al)))
        ax.plot(xs, lib["surface_p"][k] / (0.5 * RHO * Q**2), "C0-", lw=1.5, label=f"OpenFOAM k-$\\omega$ SST ({best})")
        for tag, lab, c in (("xfoil_ncrit9", "XFOIL Ncrit 9", "C1--"), ("xfoil_ncrit4", "XFOIL Ncrit 4 (Tu 0.5 %)", "C3-."),
                            ("xfoil_forced5pct", "XFOIL forced tr. 5 %", "C2:")):
            pol, cps, _ = xf[tag]
            if al in cps:
                ax.plot(cps[al][0], cps[al][1], c, lw=1.2, label=lab)
        ax.set_title(f"alpha = {al:g} deg, Re = {RE:.0f}")
        ax.set_xlabel("x / c")
        ax.grid(alpha=0.3)
    axs[0].invert_yaxis()
    axs[0].set_ylabel("Cp")
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    (ROOT / "docs" / "img").mkdir(parents=True, exist_ok=True)
    buf = io.BytesIO()
    fig.savefig(buf, dpi=110, format="png")
    write_bytes(ROOT / "docs" / "img" / "cfd_foil_cp.png", buf.getvalue())
    print(f"wrote docs/data/cfd_foil_validation.{{json,csv}} and docs/img/cfd_foil_cp.png; CFD {t_cfd:.0f} s")


if __name__ == "__main__":
    main()
