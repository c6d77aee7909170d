"""Independent steady RANS hold-outs for the Joukowski robot: flow conditions in no shipped library.

Run:  nice -n 10 python scripts/cfd_steady_holdouts.py [--out DIR]     (resumable: finished cases are kept in DIR)

Same body, mesh (gmsh ``medium``), fluid and solver as the shipped library (scripts/cfd_joukowski_library.py):
simpleFoam, k-omega SST, stopped when CL and CD have settled, at most 1200 iterations. Cases: alpha = 2, 5, 6 deg at
Q = 0.3 m/s, and Q = 0.275, 0.325 m/s at alpha = 0 deg: between the library's angles (0, 4, 8, ...) and speeds
(0.2, 0.25, ..., 0.4), so a truth built from them is never an interpolation of the training data. Sampled at the
wall (every wall face) and at the library's 360 surface points (circle-plane angles 0..359 deg, which include the
default sensors at 160, 170, 190, 200 deg) directly, not interpolated between cases.

Writes src/lateralline/data/steady_holdouts_joukowski.npz (read with lateralline.io.urans.read_steady_holdouts)
and docs/data/cfd_steady_holdouts.json.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cfd_joukowski_library import NU, RHO, _joukowski, _q  # noqa: E402

from lateralline.cfd.case import SteadyRANS  # noqa: E402
from lateralline.cfd.mesh import resolution  # noqa: E402
from lateralline.cfd.sweep import library_cases, load_library, run_sweep  # noqa: E402
from lateralline.io.files import write_json, write_npz  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
CASES = ((0.3, 2.0), (0.3, 5.0), (0.3, 6.0), (0.275, 0.0), (0.325, 0.0))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="/tmp/lateralline_steady_holdouts")
    ap.add_argument("--data-out", default=str(ROOT / "src" / "lateralline" / "data" / "steady_holdouts_joukowski.npz"))
    args = ap.parse_args(argv)
    body, th, surf, body_meta, surface_meta = _joukowski()
    res, solver = resolution("medium", "rans"), SteadyRANS(iterations=1200)
    cases = []
    for q, a in CASES:
        cases += library_cases(body, [q], [a], res=res, solver=solver, surface_points=surf, nu=NU, rho=RHO)
    t0 = time.perf_counter()
    s = run_sweep(cases, args.out, scheduler="serial", progress=True)
    wall = time.perf_counter() - t0
    lib = load_library(args.out)
    keep = np.isin(lib["name"], [c.name for c in cases])
    lib = {k: v[keep] for k, v in lib.items()}
    mesh_info = json.loads(next((Path(args.out) / "meshes").glob("*/mesh.json")).read_text())
    version = os.popen("dpkg-query -W -f '${Version}' openfoam 2>/dev/null").read()
    meta = {"body": body_meta, "fluid": {"nu_m2_s": NU, "rho_kg_m3": RHO},
            "solver": f"OpenFOAM {version or 'v1912'} simpleFoam, k-omega SST (fully turbulent), Tu 0.5 %, nu_t/nu = 1",
            "openfoam_version": version, "mesh": mesh_info, "surface": surface_meta,
            "wall": "wall_x, wall_y: wall-face centres [m] of the mesh's body patch (map frame); wall_p [Pa] at each",
            "purpose": "independent hold-outs: no case is in a shipped library (speeds 0.2..0.4 step 0.05, angles step 4 deg)",
            "sweep_wall_time_s_this_run": wall, "cases_run_now": len(s["ran"]), "load_average": os.getloadavg(),
            "script": "scripts/cfd_steady_holdouts.py",
            "cases": [{"name": str(n), "speed": float(q), "alpha_deg": float(a), "converged": bool(c), "reason": str(r),
                       "cl": float(cl), "cd": float(cd), "cm": float(cm), "iterations": int(it), "wall_time_s": float(w)}
                      for n, q, a, c, r, cl, cd, cm, it, w in zip(lib["name"], lib["speed"], lib["alpha_deg"], lib["converged"],
                                                                lib["reason"], lib["cl"], lib["cd"], lib["cm"], lib["iterations"],
                                                                lib["wall_time"])]}
    out = Path(args.data_out)
    write_npz(out, speed=lib["speed"].astype(np.float32), alpha_deg=lib["alpha_deg"].astype(np.float32),
              converged=lib["converged"], cl=lib["cl"].astype(np.float32), cd=lib["cd"].astype(np.float32),
              cm=lib["cm"].astype(np.float32), iterations=lib["iterations"].astype(np.int32),
              wall_x=lib["wall_x"][0].astype(np.float32), wall_y=lib["wall_y"][0].astype(np.float32), wall_p=_q(lib["wall_p"]),
              wall_nodes=lib["wall_nodes"][0].astype(np.float64),
              surface_theta=th.astype(np.float32), surface_x=surf[:, 0].astype(np.float32),
              surface_y=surf[:, 1].astype(np.float32), surface_p=_q(lib["surface_p"]), meta=np.array(json.dumps(meta)))
    write_json(ROOT / "docs" / "data" / "cfd_steady_holdouts.json", meta)
    print(f"wrote {out} ({out.stat().st_size / 1e3:.0f} kB): {len(lib['name'])} cases, {int(lib['converged'].sum())} converged; "
          f"{wall:.0f} s", flush=True)


if __name__ == "__main__":
    main()
