"""Regenerate the stored XFOIL inviscid solutions in tests/data/xfoil/.

Run:  python scripts/xfoil_reference.py        (needs the `xfoil` binary: apt-get install xfoil)

Two NACA 0012 geometries, each at alpha = 0, 5 and 10 deg, inviscid (XFOIL's default
in OPER), 360 panel nodes (PPAR N 360, close to this build's limit of 365; XFOIL's lift
changes by < 0.0002 from 240 to 360 nodes, its suction peak at 10 deg by 0.0024 from 300
to 360):

* ``closed``: the closed-trailing-edge NACA 0012 of ``lateralline.contour.naca4``
  (x^4 coefficient -0.1036), written to a file and LOADed, so XFOIL and lateralline
  solve the same shape;
* ``xfoil``: XFOIL's own ``NACA 0012`` command, which uses the standard coefficient
  -0.1015 and so has a blunt trailing edge 0.00252 chords thick.

Each output file has a header with the case, alpha and XFOIL's CL (4 decimals, from its
polar file), then columns ``x y cp`` at XFOIL's panel nodes (x, y from DUMP, cp from CPWR).

XFOIL's binary traps floating-point exceptions (also in its plotting code): we run it
with graphics off (``PLOP`` / ``G``) and, if it still aborts, again with a preloaded stub
of ``_gfortran_set_fpe`` compiled here with ``cc``.
"""

from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from lateralline.bodies import naca4

OUT = Path(__file__).resolve().parent.parent / "tests" / "data" / "xfoil"
ALPHAS = (0, 5, 10)
NODES = 360


def _stub(tmp: Path):
    src = tmp / "nofpe.c"
    src.write_text("void _gfortran_set_fpe(int val) { (void)val; }\n")
    lib = tmp / "libnofpe.so"
    subprocess.run(["cc", "-shared", "-fPIC", "-o", str(lib), str(src)], check=True)
    return lib


def _run(commands, tmp: Path, preload=None):
    env = None
    if preload is not None:
        import os

        env = {**os.environ, "LD_PRELOAD": str(preload)}
    return subprocess.run(["xfoil"], input="\n".join(commands) + "\n", text=True, cwd=tmp,
                          capture_output=True, env=env, timeout=120)


def _case(load_commands, tag, tmp: Path, preload):
    cmds = ["PLOP", "G", "", *load_commands, "PPAR", f"N {NODES}", "", "", "OPER", "PACC", f"{tag}_polar.txt", ""]
    for a in ALPHAS:
        cmds += [f"ALFA {a}", f"CPWR {tag}_cp{a}.txt", f"DUMP {tag}_dump{a}.txt"]
    cmds += ["", "QUIT"]
    res = _run(cmds, tmp, preload)
    ok = res.returncode == 0 and all((tmp / f"{tag}_cp{a}.txt").is_file() for a in ALPHAS)
    return ok, res


def main():
    if shutil.which("xfoil") is None:
        sys.exit("xfoil not found: apt-get install xfoil")
    OUT.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        c = naca4("NACA0012", closed_te=True).normalized()
        with open(tmp / "naca0012_closed.dat", "w") as f:
            f.write("NACA 0012 closed TE\n")
            for p in c.points:
                f.write(f"{p.real:.9f} {p.imag:.9f}\n")
        cases = {"closed": ["LOAD naca0012_closed.dat"], "xfoil": ["NACA 0012"]}
        preload = None
        for tag, load in cases.items():
            ok, res = _case(load, tag, tmp, preload)
            if not ok and preload is None:
                preload = _stub(tmp)
                ok, res = _case(load, tag, tmp, preload)
            if not ok:
                sys.exit(f"xfoil failed for {tag} (exit {res.returncode}):\n{res.stdout[-2000:]}\n{res.stderr[-2000:]}")
            polar = {}
            for line in (tmp / f"{tag}_polar.txt").read_text().splitlines():
                parts = line.split()
                try:
                    polar[round(float(parts[0]))] = float(parts[1])
                except (ValueError, IndexError):
                    continue
            for a in ALPHAS:
                cp = np.loadtxt(tmp / f"{tag}_cp{a}.txt", comments="#")
                dump = np.loadtxt(tmp / f"{tag}_dump{a}.txt", comments="#")
                assert np.allclose(cp[:, 0], dump[:, 1], atol=1e-4), "CPWR and DUMP disagree on x"
                head = (
                    f"# XFOIL 6.99 inviscid, NACA 0012 ({tag}: "
                    + ("lateralline naca4 closed TE, LOADed" if tag == "closed" else "XFOIL's NACA command, TE gap 0.00252")
                    + f"), PPAR N {NODES}\n# alpha_deg = {a}\n# CL = {polar[a]:.4f}\n# x y cp\n"
                )
                body = "".join(f"{x:.6f} {y:.6f} {p:.5f}\n" for x, y, p in zip(dump[:, 1], dump[:, 2], cp[:, 1]))
                (OUT / f"naca0012_{tag}_a{a}.txt").write_text(head + body)
                print(f"{tag} alpha={a}: CL = {polar[a]:.4f}, {cp.shape[0]} points"
                      + (" (with the _gfortran_set_fpe stub)" if preload else ""))


if __name__ == "__main__":
    main()
