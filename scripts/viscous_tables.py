"""Regenerate docs/results/viscous.md: the estimator against viscous truth (the gap table, study A and B, the truth's leave-out errors).

Run: python scripts/viscous_tables.py [--seeds N]   (about ten minutes on 2 cores for 10 seeds)
     python scripts/viscous_tables.py --variants 3   (the CFD-trained estimator's variants, their own block)
Prints Markdown, writes it between the page's ``generated`` markers (scripts/pages.py),
writes docs/img/viscous_gap_<body>.png and docs/results/viscous.json (every run).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
from pages import page, record, start

from lateralline import load_scenario
from lateralline import viz as plotting
from lateralline.io import write_text
from lateralline.studies import GAP_ROWS, VISCOUS_BODIES, run_viscous_study, shipped_viscous_bodies

ROOT = Path(__file__).resolve().parent.parent
IMG = ROOT / "docs" / "img"
def _cell(t, fmt="{:.3g}", scale=1.0):
    if t is None:
        return "–"
    med, lo, hi = (scale * v for v in t)
    return f"{fmt.format(med)} ({fmt.format(lo)}–{fmt.format(hi)})"


def gap_table(studies):
    """``studies``: body -> ViscousStudy.summary()."""
    print("| body | estimator, truth | median Ē [%] | α RMSE [deg] | Q RMSE [mm/s] | closed loop max \\|α\\| after 7 s [deg] | settles (of seeds) | "
          "set point 4°: mean α − 4° after 7 s [deg] | modes | Ē floor [%] |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for body, st in studies.items():
        for row in st["table"]:
            if row["row"] not in GAP_ROWS:
                continue
            print(f"| {body} | {row['row']} | {_cell(row['median_ebar'])} | {_cell(row['alpha_rmse_deg'])} | "
                  f"{_cell(row['speed_rmse'], scale=1e3)} | {_cell(row['closed_max_deg'])} | {row['settled']}/{len(row['seeds'])} | "
                  f"{_cell(row.get('setpoint_bias_deg'))} | {row['n_modes']} | {_cell(row['ebar_floor'])} |")


def crossval_table(studies):
    print("| body | estimator (fold), test speed | median Ē [%] | α RMSE [deg] | Q RMSE [mm/s] | closed loop max \\|α\\| after 7 s [deg] | settles | "
          "set point 4°: mean α − 4° [deg] |")
    print("|---|---|---|---|---|---|---|---|")
    for body, st in studies.items():
        for row in st["table"]:
            print(f"| {body} | {row['row']} | {_cell(row['median_ebar'])} | {_cell(row['alpha_rmse_deg'])} | "
                  f"{_cell(row['speed_rmse'], scale=1e3)} | {_cell(row['closed_max_deg'])} | {row['settled']}/{len(row['seeds'])} | "
                  f"{_cell(row.get('setpoint_bias_deg'))} |")
    for body, st in studies.items():
        for name, m in st["settings"]["cfd_models"].items():
            print(f"\n- {body}, CFD-trained, {name}: {m['n_modes']} modes (energy {100 * sum(m['energy'][:m['n_modes']]):.3f} %), "
                  f"{m['training_snapshots']} interpolated training snapshots over Q {m['speed_range'][0]:.3g}–{m['speed_range'][1]:.3g} m/s, "
                  f"α {m['alpha_range_deg'][0]:g}–{m['alpha_range_deg'][1]:g}°")


def leave_out(studies):
    print("| body | held out | reference | cases | wall C_p RMS error | wall C_p max error | field C_p RMS error | Ē of the speed field [%] |")
    print("|---|---|---|---|---|---|---|---|")
    for body, st in studies.items():
        for kind in ("alpha pair", "speed"):
            for ref in ("none", "potential"):
                rs = [r for r in st["leave_out"] if r["held_out"] == kind and r["reference"] == ref]
                if not rs:
                    continue
                col = lambda k, f=np.median, rs=rs: f([r[k] for r in rs])  # noqa: E731
                print(f"| {body} | {kind} | {ref} | {len(rs)} | {col('wall_cp_rms'):.3f} (max {col('wall_cp_rms', np.max):.3f}) | "
                      f"{col('wall_cp_max', np.max):.3f} | {col('field_cp_rms'):.4f} | {col('ebar'):.2f} (max {col('ebar', np.max):.2f}) |")
    for body, st in studies.items():
        s = st["settings"]
        print(f"\n- {body}: {len(s['cases'])} converged cases used, {len(s['dropped_cases'])} left out as not converged "
              f"({', '.join(s['dropped_cases'][:4])}{', …' if len(s['dropped_cases']) > 4 else ''})")


def variants(seeds):
    """The CFD-trained estimator's variants (tap model, filter, mode count), alpha = +-4 deg held out."""
    studies = {}
    for body, lib in shipped_viscous_bodies().items():
        t = time.perf_counter()
        st = run_viscous_study(load_scenario(body, [f"truth.file={lib!r}"]), seeds=range(seeds), folds=False, variants=True)
        studies[body] = st.summary()
        write_text(ROOT / "docs" / "results" / f"viscous_variants_{body}.json", json.dumps(st.summary(), indent=1, default=float) + "\n")
        print(f"({body}: {time.perf_counter() - t:.0f} s)")
    with page("results/viscous.md"):
        start("viscous-variants")
        crossval_table(studies)
        print(f"\nSeeds 0–{seeds - 1}.")


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seeds", type=int, default=10)
    ap.add_argument("--variants", type=int, default=0, metavar="SEEDS",
                    help="only the variants of the CFD-trained estimator, with this many seeds (their own block)")
    ap.add_argument("--bodies", nargs="*", default=None, help="run only these bodies; the others' results are kept from viscous.json")
    ap.add_argument("--from-json", action="store_true", help="rewrite the page's tables from docs/results/viscous*.json (no runs)")
    args = ap.parse_args()
    if args.variants:
        variants(args.variants)
        return
    if args.from_json:
        data = json.loads((ROOT / "docs" / "results" / "viscous.json").read_text())
        write_page(data, data.pop("_timing", {}), args.seeds)
        for body in data:
            path = ROOT / "docs" / "results" / f"viscous_variants_{body}.json"
            if path.is_file():
                with page("results/viscous.md"):
                    start("viscous-variants")
                    crossval_table({body: json.loads(path.read_text())})
                    print("\nSeeds " + ", ".join(str(s) for s in json.loads(path.read_text())["settings"]["seeds"]) + ".")
        return
    studies, timing, kept = {}, {}, {}
    if args.bodies is not None and (ROOT / "docs" / "results" / "viscous.json").is_file():
        kept = json.loads((ROOT / "docs" / "results" / "viscous.json").read_text())
        old_timing = kept.pop("_timing", {})
        kept = {b: v for b, v in kept.items() if b not in args.bodies}
        timing.update({b: t for b, t in old_timing.items() if b in kept})
    for body, lib in shipped_viscous_bodies().items():
        if args.bodies is not None and body not in args.bodies:
            continue
        t = time.perf_counter()
        studies[body] = run_viscous_study(load_scenario(body, [f"truth.file={lib!r}"]), seeds=range(args.seeds))
        timing[body] = time.perf_counter() - t
        plotting.plot_viscous_gap(studies[body]).savefig(IMG / f"viscous_gap_{body}.png", dpi=100)
    data = {**kept, **{b: s.summary() for b, s in studies.items()}}
    write_text(ROOT / "docs" / "results" / "viscous.json", json.dumps({**data, "_timing": timing}, indent=1, default=float) + "\n")
    write_page(data, timing, args.seeds)


def write_page(studies, timing, seeds):
    """The page's tables and the README's summary row from the studies' summaries."""
    if "joukowski" in studies:
        rows = {r["row"]: r for r in studies["joukowski"]["table"]}
        pot, cfd = rows[GAP_ROWS[1]], rows[GAP_ROWS[2]]
        record(viscous_alpha_potential=f"{pot['alpha_rmse_deg'][0]:.2f}°", viscous_alpha_cfd=f"{cfd['alpha_rmse_deg'][0]:.2f}°",
               viscous_ebar_potential=f"{pot['median_ebar'][0]:.1f} %", viscous_ebar_cfd=f"{cfd['median_ebar'][0]:.1f} %")
    with page("results/viscous.md"):
        start("viscous-gap")
        gap_table(studies)
        missing = [b for b in VISCOUS_BODIES if b not in studies]
        print(f"\nSeeds 0–{seeds - 1}; median (min–max) over seeds. Wall time: "
              + ", ".join(f"{b} {t:.0f} s" for b, t in timing.items()) + "."
              + (f" Not yet run: {', '.join(missing)} (its library is not shipped yet)." if missing else ""))
        start("viscous-crossval")
        crossval_table(studies)
        start("viscous-leave-out")
        leave_out(studies)


if __name__ == "__main__":
    main()
