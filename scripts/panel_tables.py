"""Regenerate the tables of docs/results/panel.md, "Any body shape: panel method" (Markdown on stdout too).

Run:  python scripts/panel_tables.py > /tmp/panel.md
Writes the tables between the page's ``generated`` markers (scripts/pages.py),
and docs/img/cp_naca0012.png and docs/img/fields_naca0012.png.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pages import page, record, start

from lateralline import load_scenario
from lateralline import viz as plotting
from lateralline.bodies import from_conformal, joukowski_foil, load_contour, naca4, panel_body
from lateralline.flow import basis_fields, combine_basis, default_field_grid, surface_complex_velocity
from lateralline.studies import run_estimation_study

ROOT = Path(__file__).resolve().parent.parent
IMG = ROOT / "docs" / "img"
XFOIL = ROOT / "tests" / "data" / "xfoil"


def joukowski_table(alpha_deg=10.0):
    foil = joukowski_foil()
    contour = from_conformal(foil)
    a = np.radians(alpha_deg)
    pts = default_field_grid(foil).points().ravel()
    cl_exact = 8 * np.pi * foil.radius * np.sin(a) / foil.length
    x_le = foil.surface_point(np.pi).real
    print(f"### Joukowski foil (19.2 cm x 3.8 cm), alpha = {alpha_deg:g} deg, against the closed form\n")
    print("| panels | max abs dCp, x < 0.95c | max abs dCp, all nodes | cl error (Kutta-Joukowski) | cl error (pressure) "
          "| max abs dw/Q, field grid | same, > 2 % R off the wall |")
    print("|---|---|---|---|---|---|---|")
    for n in (50, 100, 200, 400, 800):
        body = panel_body(contour, n)
        sol = body.solve(a)
        exact = surface_complex_velocity(foil, foil.polar_angle(sol.z), 1.0, a)
        dcp = np.abs(sol.cp - (1 - np.abs(exact) ** 2))
        away = (sol.z.real - x_le) < 0.95 * foil.length
        p = pts[~foil.contains(pts) & ~body.contains(pts)]
        dw = np.abs(combine_basis(body.field_basis(p), 1.0, a) - combine_basis(basis_fields(foil, p), 1.0, a))
        off = foil.radial_ratio(p) > 1.02
        print(f"| {n} | {dcp[away].max():.2e} | {dcp.max():.2e} | {abs(sol.cl / cl_exact - 1):.1e} | "
              f"{abs(sol.cl_pressure / cl_exact - 1):.1e} | {dw.max():.1e} | {dw[off].max():.1e} |")
    print(f"\n(exact cl = {cl_exact:.5f}; {p.size} fluid points on the default 141 x 71 grid)\n")


def read_xfoil(tag, alpha):
    path = XFOIL / f"naca0012_{tag}_a{alpha}.txt"
    cl = float(next(ln for ln in path.read_text().splitlines() if ln.startswith("# CL")).split("=")[1])
    return cl, np.loadtxt(path)


def xfoil_table():
    print("### NACA 0012 against XFOIL 6.99 (inviscid, 360 nodes)\n")
    print("| geometry | panels | alpha | cl ours (K-J / pressure) | cl XFOIL | difference | max abs dCp, x < 0.99c | dCp at the TE |")
    print("|---|---|---|---|---|---|---|---|")
    worst = 0.0
    for tag, closed, label in (("closed", True, "closed TE (-0.1036), same file"), ("xfoil", False, "XFOIL's NACA (-0.1015, TE gap)")):
        for n in (400, 800):
            body = panel_body(naca4("NACA0012", closed_te=closed), n)
            for a in (0, 5, 10):
                cl_x, d = read_xfoil(tag, a)
                sol = body.solve(np.radians(a))
                th = body.angles_from_coordinates(d[:, 0] + 1j * d[:, 1])
                cp = 1 - np.abs(combine_basis(body.surface_basis(th), 1.0, np.radians(a))) ** 2
                err = np.abs(cp - d[:, 2])
                diff = f"{100 * (sol.cl / cl_x - 1):+.2f} %" if a else "-"
                worst = max(worst, abs(100 * (sol.cl / cl_x - 1))) if a else worst
                print(f"| {label} | {n} | {a}° | {sol.cl:.4f} / {sol.cl_pressure:.4f} | {cl_x:.4f} | {diff} | "
                      f"{err[d[:, 0] < 0.99].max():.4f} | {err[np.argmax(d[:, 0])]:.3f} |")
    record(panel_xfoil_cl=f"{worst:.2f} %")
    print()


def estimation_table():
    print("### Chapter-4 study on contour bodies (components, 2 modes, 10 % noise)\n")
    print("| scenario | sensors | median Ē, seed 0 | median over seeds 0-9 (range) |")
    print("|---|---|---|---|")
    for name in ("naca0012", "fish"):
        for label, extra in (("arc fractions 0.485, 0.4925, 0.5075, 0.515 (default)", []),
                             ("angles_deg 160-200 (arc fractions 0.444-0.556)", ["sensors.arc_fractions=[]"])):
            meds = [run_estimation_study(load_scenario(name, extra + [f"run.seed={s}"])).run.median_ebar() for s in range(10)]
            if not extra:
                record(**{f"panel_{name}": f"{meds[0]:.2f} %"})
            print(f"| {name} | {label} | {meds[0]:.2f} % | {np.median(meds):.2f} % ({min(meds):.2f}-{max(meds):.2f} %) |")
    st = run_estimation_study(load_scenario("naca0012"))
    IMG.mkdir(parents=True, exist_ok=True)
    plotting.plot_estimated_fields(st).savefig(IMG / "fields_naca0012.png", dpi=90)
    print()


def cp_figure():
    shape = load_contour("NACA0012").normalized()
    sol = panel_body(shape, 200).solve(np.radians(5.0))
    plotting.plot_cp(sol, shape.name).savefig(IMG / "cp_naca0012.png", dpi=90)


if __name__ == "__main__":
    with page("results/panel.md"):
        start("joukowski")
        joukowski_table()
        start("xfoil")
        xfoil_table()
        start("contour-bodies")
        estimation_table()
    cp_figure()
