"""Regenerate docs/results/viscous_wake.md: study C (the OpenFOAM cylinder wake from surface pressure taps) and placement in viscous flow.

Run: python scripts/viscous_wake_tables.py            (about five minutes on one core)
     python scripts/viscous_wake_tables.py wake       (study C only, under a minute)
     python scripts/viscous_wake_tables.py placement  (placement only)
Prints Markdown, writes it between the page's ``generated`` markers (scripts/pages.py)
and writes docs/img/wake_taps.png, wake_taps_series.png, viscous_placement.png.
Uses only the shipped CFD files (src/lateralline/data/), no OpenFOAM.
"""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path

import numpy as np
from pages import page, start

from lateralline import load_scenario
from lateralline.io.files import atomic_write
from lateralline.studies.placement_viscous import run_viscous_placement_study
from lateralline.studies.wake_taps import run_wake_taps_study
from lateralline.viz.wake_taps import plot_viscous_placement, plot_wake_taps, plot_wake_taps_series

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"


def _save(fig, name):
    import matplotlib.pyplot as plt

    atomic_write(IMG / name, lambda p: fig.savefig(p, dpi=110, format="png", bbox_inches="tight"))
    plt.close(fig)


def _angles(a):
    return ", ".join(f"{x:.1f}" for x in a)


def wake():
    t0 = time.perf_counter()
    st = run_wake_taps_study(progress=lambda k, n: print(f"\r wake run {k}/{n}", end="", file=sys.stderr))
    wall = time.perf_counter() - t0
    print(file=sys.stderr)
    _save(plot_wake_taps(st), "wake_taps.png")
    _save(plot_wake_taps_series(st), "wake_taps_series.png")
    s = st.settings
    start("wake-setup")
    ef = ", ".join(f"{e:.4f}" for e in st.energy_fraction[: s["n_modes"]])
    print(f"Training: {s['train_samples']} samples, t = {s['t_train'][0]:.2f} … {s['t_train'][1]:.2f} s; test (never trained on): "
          f"{s['test_samples']} samples, t = {s['t_test'][0]:.2f} … {s['t_test'][1]:.2f} s, dt = {s['dt']:.3f} s; the first "
          f"{s['settle_samples']} test samples (filter start-up) are left out of the scores. Joint POD (mean subtracted), "
          f"{s['n_modes']} modes, energy fractions {ef}. Field grid x ∈ [{s['grid'][0]:g}, {s['grid'][1]:g}] D, "
          f"y ∈ [{s['grid'][2]:g}, {s['grid'][3]:g}] D ({s['grid'][4]} × {s['grid'][5]}, {s['fluid_points']} fluid points, 0.25 D "
          f"spacing); Ē is the plain mean over them. Noise: σ = level × ½ρU² = level × {s['q_inf_pa']:g} Pa per tap; seeds "
          f"{', '.join(map(str, s['seeds']))}, the same noise for both layouts. Placement: `{s['criterion']}` (log tr W⁻¹) of the "
          f"empirical observability Gramian of the fitted dynamics over {s['horizon_steps']} samples (one shedding period), "
          f"candidates the {s['wall_points']} wall points, taps at least {s['min_separation_deg']:g}° apart.")
    print()
    print(f"Projection floor (median Ē of the test fields projected on the {s['n_modes']} modes): {st.floor_ebar:.3f} %.")
    start("wake-strouhal")
    sh = st.strouhal
    print("| Strouhal number St = fD/U | value | against the CFD's 0.1621 (lift, 9 periods) | against Williamson's 0.165 |")
    print("|---|---|---|---|")
    for label, key in (("CFD record (lift force spectrum, t = 70–126 s)", "cfd"), ("wall pressure spectrum (this file, 200 samples)", "wall_pressure"),
                       ("fitted dynamics, leading eigenvalue pair (training part)", "dynamics")):
        print(f"| {label} | {sh[key]:.4f} | {100 * (sh[key] / sh['cfd'] - 1):+.2f} % | {100 * (sh[key] / 0.165 - 1):+.2f} % |")
    start("wake-layouts")
    print("| N | layout | tap angles [deg] | log tr W⁻¹ | found by |")
    print("|---|---|---|---|---|")
    for (kind, n), lay in sorted(st.layouts.items(), key=lambda kv: (kv[0][1], ("observability", "leading pair", "even").index(kv[0][0]))):
        print(f"| {n} | {kind} | {_angles(lay.angles_deg)} | {lay.cost:.2f} | {lay.method} |")
    start("wake-table")
    print(f"Mean ± standard deviation over {len(s['seeds'])} seeds; wall time {wall:.0f} s on {platform.machine()}.")
    print()
    print("| noise [% of ½ρU²] | N | layout | coefficient error [%] | phase error, leading pair [deg] | median Ē [%] |")
    print("|---|---|---|---|---|---|")
    for kind, n, lv, cm, cs, pm, ps, em, es in st.table():
        print(f"| {100 * lv:g} | {n} | {kind} | {cm:.1f} ± {cs:.1f} | {pm:.2f} ± {ps:.2f} | {em:.3f} ± {es:.3f} |")
    rows = st.table()
    print()
    for kind in ("observability", "leading pair"):
        mine = [r for r in rows if r[0] == kind]
        even = {r[1:3]: r for r in rows if r[0] == "even"}
        wins = sum(r[3] < even[r[1:3]][3] for r in mine)
        pw = sum(r[5] < even[r[1:3]][5] for r in mine)
        ew = sum(r[7] < even[r[1:3]][7] for r in mine)
        print(f"- The {kind} layout against the even one: lower mean coefficient error in {wins} of {len(mine)} (N, noise) cells, "
              f"lower phase error in {pw}, lower Ē in {ew}.")


def placement():
    sc = load_scenario("joukowski")
    for tag, mean in (("", False), ("-centred", True)):
        t0 = time.perf_counter()
        st = run_viscous_placement_study(sc, subtract_mean=mean, progress=lambda k, n: print(f"\r potential run {k}/{n}", end="", file=sys.stderr))
        wall = time.perf_counter() - t0
        print(file=sys.stderr)
        if not mean:
            _save(plot_viscous_placement(st), "viscous_placement.png")
        s = st.settings
        start(f"viscous-setup{tag}")
        print(f"Joint (u, v, p) POD of the {s['cases']} converged cases (Q = {', '.join(f'{q:g}' for q in s['speeds_m_s'])} m/s, "
              f"α = {s['alpha_deg'][0]:g}° … {s['alpha_deg'][1]:g}°; {len(st.dropped)} cases not converged, left out), "
              f"{'mean subtracted' if mean else 'no mean subtracted (as the potential `components` POD)'}, {s['n_modes']} modes, "
              f"energy fractions {', '.join(f'{e:.4f}' for e in st.energy_fraction[:4])}; noise {s['sigma_pa']:g} Pa per tap "
              f"(10 % of ½ρQ² at 0.3 m/s), seeds {', '.join(map(str, s['seeds']))}; wall time {wall:.0f} s.")
        start(f"viscous-comparison{tag}")
        print("| scoring | index | potential optimum γ₁/γ₂ | viscous optimum γ₁/γ₂ | potential optimum's percentile in viscous | "
              "viscous optimum's percentile in potential |")
        print("|---|---|---|---|---|---|")
        for r in st.comparison():
            pb = "+∞ everywhere" if r["potential_best"] is None else f"{r['potential_best'][0]:g}° / {r['potential_best'][1]:g}°"
            vb = "+∞ everywhere" if r["viscous_best"] is None else f"{r['viscous_best'][0]:g}° / {r['viscous_best'][1]:g}°"
            pv = "–" if r["potential_best_in_viscous"] is None else f"{r['potential_best_in_viscous']:.1f} %"
            vp = "–" if r["viscous_best_in_potential"] is None else f"{r['viscous_best_in_potential']:.1f} %"
            print(f"| {r['scoring']} | {r['index']} | {pb} | {vb} | {pv} | {vp} |")
        summ = st.summary()
        print()
        print(f"Free optimiser ({s['criterion']}, N = 4, arc 90°–270°): viscous {_angles(summ['optimiser']['nominal'])} (nominal), "
              f"{_angles(summ['optimiser']['envelope_mean'])} (envelope_mean); potential {_angles(summ['potential_optimiser']['nominal'])}, "
              f"{_angles(summ['potential_optimiser']['envelope_mean'])}.")
        start(f"viscous-monte-carlo{tag}")
        print(f"Leave-one-out projection floor: {st.floor:.2f} %.")
        print()
        print("| sensors [deg] | why | viscous, held-out CFD taps: Ē [%] | viscous, noise only: Ē [%] | potential, chapter-4 run: Ē [%] |")
        print("|---|---|---|---|---|")
        for r in sorted(summ["monte_carlo"], key=lambda r: r["noise_only_ebar_mean"]):
            pot = f"{r['potential_ebar_mean']:.2f} ± {r['potential_ebar_sd']:.2f}" if "potential_ebar_mean" in r else "–"
            print(f"| {', '.join(f'{a:g}' for a in r['angles_deg'])} | {r['label']} | {r['viscous_ebar_mean']:.2f} ± {r['viscous_ebar_sd']:.2f} | "
                  f"{r['noise_only_ebar_mean']:.2f} ± {r['noise_only_ebar_sd']:.2f} | {pot} |")
        rho = _spearman([r["noise_only_ebar_mean"] for r in summ["monte_carlo"]], [r["viscous_ebar_mean"] for r in summ["monte_carlo"]])
        vt = [c.indices["nominal:log_trace_inv"] for c in st.candidates]
        print()
        print(f"Spearman rank correlation over these layouts: viscous log tr W⁻¹ against noise-only Ē "
              f"{_spearman(vt, [r['noise_only_ebar_mean'] for r in summ['monte_carlo']]):.2f}, against held-out-CFD Ē "
              f"{_spearman(vt, [r['viscous_ebar_mean'] for r in summ['monte_carlo']]):.2f}; noise-only against held-out-CFD Ē {rho:.2f}.")


def _spearman(a, b):
    from scipy.stats import spearmanr

    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    return float(spearmanr(a[ok], b[ok]).statistic)


def main(argv):
    parts = argv[1:] or ["wake", "placement"]
    with page("results/viscous_wake.md"):
        if "wake" in parts:
            wake()
        if "placement" in parts:
            placement()


if __name__ == "__main__":
    main(sys.argv)
