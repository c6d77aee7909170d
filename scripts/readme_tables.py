"""Regenerate the tables of docs/results/thesis.md and docs/results/placement.md (and the README summary).

Run:  python scripts/readme_tables.py > /tmp/tables.md
      python scripts/readme_tables.py placement   (only the sensor-placement section)
Prints Markdown tables, writes them between the pages' ``generated`` markers
(scripts/pages.py), and writes the figures to docs/img/.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pages import page, record, start

from lateralline import load_scenario
from lateralline import viz as plotting
from lateralline.bodies import make_body
from lateralline.flow import TrueFlow
from lateralline.offline import build_layout, build_library, build_noise, build_pod
from lateralline.sensors import PressureDifferences
from lateralline.studies import run_estimation_study, run_pod_study
from lateralline.studies.thesis import FIG_3_4_OPTIMA_DEG as THESIS_OPTIMA_DEG
from lateralline.studies.thesis import TABLE_3_1, TABLE_4_1, TABLE_4_2

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"


def table_3_1():
    print("### Table 3.1: mean Ē over the 231 library snapshots (Joukowski, default grid)\n")
    sc = load_scenario("joukowski")
    comp, speed = run_pod_study(sc, "components"), run_pod_study(sc, "speed")
    print("| modes | thesis | `speed` (ours) | `components` (ours) | `speed` energy fraction |")
    print("|---|---|---|---|---|")
    thesis = list(TABLE_3_1.values())
    for k in range(4):
        print(f"| {k + 1} | {thesis[k]:.2f} % | {speed.ebar_mean[k]:.3f} % | {comp.ebar_mean[min(k, comp.ebar_mean.size - 1)]:.2g} % | {speed.energy_fraction[k]:.3g} |")
    record(pod_speed_2=f"{speed.ebar_mean[1]:.3f} %", pod_components_2=f"{comp.ebar_mean[min(1, comp.ebar_mean.size - 1)]:.2g} %")
    IMG.mkdir(parents=True, exist_ok=True)
    plotting.plot_pod_error_maps(speed).savefig(IMG / "fig3_1_speed.png", dpi=110)
    plotting.plot_pod_convergence([speed, comp]).savefig(IMG / "table3_1.png", dpi=110)
    print("\nĒ against the extent of the field grid (`speed`, 1-4 modes; L = chord):\n")
    print("| grid (x × y) | 1 | 2 | 3 | 4 |")
    print("|---|---|---|---|---|")
    for fx, fy in ((1.0, 0.5), (1.5, 1.0), (3.0, 3.0), (5.0, 5.0)):
        L = sc.body.chord_m
        s = load_scenario("joukowski", [f"field.x_min_m={-fx * L}", f"field.x_max_m={fx * L}",
                                         f"field.y_min_m={-fy * L}", f"field.y_max_m={fy * L}"])
        st = run_pod_study(s, "speed")
        print(f"| ±{fx:g}L × ±{fy:g}L | " + " | ".join(f"{e:.3f} %" for e in st.ebar_mean[:4]) + " |")


def estimation_tables():
    thesis = {"circle": TABLE_4_1, "joukowski": TABLE_4_2}
    for kind, label in (("circle", "4.1"), ("joukowski", "4.2")):
        st = run_estimation_study(load_scenario(kind))
        run = st.run
        print(f"\n### Table {label}: Ē(t), {kind}, `components`, 2 modes, seed 0\n")
        print("| t [s] | thesis Ē | our Ē |")
        print("|---|---|---|")
        for t, v in thesis[kind].items():
            k = int(np.argmin(np.abs(run.times - t)))
            print(f"| {t:g} | {v:g} % | {run.ebar[k]:.2f} % |")
        print(f"\nMedian Ē over t ≥ 1 s: **{run.median_ebar():.2f} %** (seed 0).")
        meds = [run_estimation_study(load_scenario(kind, [f"run.seed={s}"])).run.median_ebar() for s in range(10)]
        print(f"Over seeds 0-9: median {np.median(meds):.2f} %, range {min(meds):.2f}-{max(meds):.2f} %.")
        record(**{f"est_{kind}_seed0": f"{run.median_ebar():.2f} %",
                  f"est_{kind}_seeds": f"{np.median(meds):.2f} % ({min(meds):.2f}–{max(meds):.2f} %)"})
        plotting.plot_estimated_fields(st).savefig(IMG / f"fields_{kind}.png", dpi=90)
        plotting.plot_estimation_timeseries(st).savefig(IMG / f"timeseries_{kind}.png", dpi=90)


def information_bound():
    print("\n### Cramér-Rao bound on the first coefficient (≈ flow speed), α = 0, 10 % noise\n")
    print("| body | per sample | after 20 samples (1 s) | after 110 samples (5.5 s) |")
    print("|---|---|---|---|")
    for kind in ("circle", "joukowski"):
        sc = load_scenario(kind)
        body = make_body(sc.body)
        layout = build_layout(sc, body)
        snaps = build_library(sc, body, layout)
        pod = build_pod(sc, snaps)
        model = PressureDifferences(pod, layout, 2, build_noise(sc, layout.n_sensors))
        w = model.whitener()
        u, v = TrueFlow(body, snaps.points(), layout.theta).field(0.3, 0.0)
        c = pod.transform(pod.field_vectors(u, v), 2)
        jac = w @ model.jacobian(c)
        rel = np.sqrt(np.linalg.inv(jac.T @ jac)[0, 0]) / c[0] * 100
        print(f"| {kind} | {rel:.1f} % | {rel / np.sqrt(20):.2f} % | {rel / np.sqrt(110):.2f} % |")


def sweeps():
    print("\n### Median Ē over t ≥ 1 s for other settings (seed 0)\n")
    print("| scenario | setting | median Ē |")
    print("|---|---|---|")
    rows = [
        ("circle", ["sensors.noise_fraction=0.05"], "noise 5 %"),
        ("circle", ["sensors.noise_fraction=0.02"], "noise 2 %"),
        ("joukowski", ["sensors.noise_fraction=0.05"], "noise 5 %"),
        ("joukowski", ["filter.likelihood=independent"], "thesis likelihood (pairs independent)"),
        ("joukowski", ["pod.formulation=speed", "pod.n_modes=1"], "`speed`, 1 mode"),
        ("joukowski", ["pod.formulation=speed", "pod.n_modes=2"], "`speed`, 2 modes"),
        ("joukowski", ["pod.formulation=speed", "pod.n_modes=3", "filter.kind=grid", "filter.grid_points=61"], "`speed`, 3 modes (61³ grid)"),
        ("joukowski", ["pod.formulation=speed", "pod.n_modes=4", "filter.kind=grid", "filter.grid_points=31"], "`speed`, 4 modes (31⁴ grid)"),
    ]
    for kind, ov, label in rows:
        run = run_estimation_study(load_scenario(kind, ov)).run
        print(f"| {kind} | {label} | {run.median_ebar():.2f} % |")


def placement_tables():
    """Sensor placement (thesis sec. 3.3): optimal angles, epsilon, formulation, Monte Carlo, rank correlations."""
    from lateralline.placement import sweep_symmetric
    from lateralline.studies.placement import candidate_indices, placement_sensitivities, run_placement_study

    sc = load_scenario("joukowski")
    st = run_placement_study(sc)
    sweeps = st.sweeps
    p = sc.placement
    start("placement-best")
    print(f"\n### Sensor placement: best symmetric placements (gamma_1 / gamma_2, mirrored), {p.angle_step_deg:g}° grid, "
          f"γ ∈ [{p.gamma_min_deg:g}°, {p.gamma_max_deg:g}°], separation ≥ {p.min_separation_deg:g}°\n")
    print("| index | " + " | ".join(sweeps) + " | thesis |")
    print("|---|" + "---|" * (len(sweeps) + 1))
    for key in sweeps["nominal"].maps:
        cells = [f"{b[0]:g}° / {b[1]:g}°" if (b := sw.best[key]) else "+∞ everywhere" for sw in sweeps.values()]
        th = THESIS_OPTIMA_DEG.get(key)
        print(f"| {key} | " + " | ".join(cells) + f" | {f'{th[0]:g}° / {th[1]:g}°' if th else ''} |")
    print("\nSweep times: " + ", ".join(f"{k} {v.seconds * 1e3:.0f} ms" for k, v in sweeps.items())
          + f" ({int(sweeps['nominal'].feasible.sum())} feasible placements, all seven indices).")
    for name, opt in st.optima.items():
        print(f"Free optimiser ({name}, {p.criterion}, N = {p.n_sensors}, arc [{p.arc_min_deg:g}°, {p.arc_max_deg:g}°]): "
              f"{', '.join(f'{a:g}°' for a in opt.angles_deg)} ({opt.method}, {opt.evaluations} placements evaluated)")
    body = st.body
    b = sweeps["nominal"].best["I1"]
    z = body.surface_point(np.radians([b[0], b[1]]))
    print(f"Nominal I1 optimum on the foil: ({z[0].real * 100:.3f}, ±{z[0].imag * 100:.3f}) cm and "
          f"({z[1].real * 100:.3f}, ±{z[1].imag * 100:.3f}) cm; surface arc per degree at 160°: "
          f"{abs(body.surface_tangent(np.radians(160.0))) * np.pi / 180 * 1000:.2f} mm")
    record(**{f"placement_{k}_I1": f"{b[0]:g}° / {b[1]:g}°" for k, sw in sweeps.items() if (b := sw.best["I1"])})
    start("placement-thesis-optima")
    print("\nThe thesis' optima scored by our indices (percentile: share of feasible placements scoring better):\n")
    print("| thesis optimum | scoring | I1 | I2 | I3 | log tr W⁻¹ |")
    print("|---|---|---|---|---|---|")
    thesis_sets = [(k, [g[0], g[1], 360 - g[1], 360 - g[0]]) for k, g in THESIS_OPTIMA_DEG.items()]
    values = candidate_indices(sc, st.pod, st.coefficients, [a for _, a in thesis_sets])
    for (k, a), v in zip(thesis_sets, values):
        for name, sw in sweeps.items():
            cells = []
            for key in ("I1", "I2", "I3", "log_trace_inv"):
                x, m = v[f"{name}:{key}"], sw.maps[key][sw.feasible]
                cells.append(f"{x:.2f} ({100 * np.mean(m < x):.0f} %)" if np.isfinite(x) else "+∞")
            print(f"| {k}: {a[0]:g}° / {a[1]:g}° | {name} | " + " | ".join(cells) + " |")

    start("placement-epsilon")
    print("\nPerturbation ε (fraction of each coefficient's library range) against the optimum:\n")
    print("| ε fraction | nominal I1 | nominal log tr W⁻¹ | envelope_W I2 |")
    print("|---|---|---|---|")
    gamma = sweeps["nominal"].gamma_deg
    grid = np.unique(np.mod(np.concatenate([gamma, 360 - gamma]), 360))
    for frac in (1e-4, 1e-3, 1e-2, 1e-1):
        s2 = load_scenario("joukowski", [f"placement.epsilon_fraction={frac}"])
        sens = placement_sensitivities(s2, st.pod, st.coefficients, grid)
        nom = sweep_symmetric(sens["nominal"], gamma, p.min_separation_deg)
        env = sweep_symmetric(sens["envelope"], gamma, p.min_separation_deg)
        cell = lambda e: f"{e[0]:g}° / {e[1]:g}° ({e[2]:.6f})"  # noqa: E731
        print(f"| {frac:g} | {cell(nom.best['I1'])} | {cell(nom.best['log_trace_inv'])} | {cell(env.best['I2'])} |")

    sp = run_placement_study(load_scenario("joukowski", ["pod.formulation=speed", "pod.n_modes=4", "filter.kind=grid", "placement.mc_seeds=0"]))
    start("placement-speed")
    print("\n`speed` formulation, 4 modes (the thesis' reading), best placements:\n")
    print("| index | " + " | ".join(sp.sweeps) + " |")
    print("|---|" + "---|" * len(sp.sweeps))
    for key in sp.sweeps["nominal"].maps:
        print(f"| {key} | " + " | ".join(f"{b[0]:g}° / {b[1]:g}°" if (b := sw.best[key]) else "+∞ everywhere" for sw in sp.sweeps.values()) + " |")

    mc = st.monte_carlo
    start("placement-monte-carlo")
    print(f"\n### Monte Carlo: chapter-4 rotation (±5° at 0.2 Hz, 0.3 m/s, 10 % noise, 10 s), seeds {mc.seeds[0]}-{mc.seeds[-1]}\n")
    print("| sensors [deg] | why | median Ē [%]: mean ± sd (min-max) | RMS α error [deg]: mean ± sd |")
    print("|---|---|---|---|")
    order = np.argsort(mc.ebar.mean(axis=1))
    for i in order:
        e, a = mc.ebar[i], mc.alpha_rmse_deg[i]
        print(f"| {', '.join(f'{x:g}' for x in st.candidates[i].angles_deg)} | {mc.labels[i]} | {e.mean():.2f} ± {e.std(ddof=1):.2f} "
              f"({e.min():.2f}-{e.max():.2f}) | {a.mean():.2f} ± {a.std(ddof=1):.2f} |")
    start("placement-correlation")
    print(f"\nSpearman rank correlation between index and mean error over the {len(st.candidates)} candidates "
          "(positive: better-scored placements estimate better):\n")
    print("| index | candidates with a finite index | ρ (Ē) | p | ρ (α error) | p |")
    print("|---|---|---|---|---|---|")
    for key, row in st.correlations.items():
        print(f"| {key} | {row['n']} | {row['ebar_rho']:+.2f} | {row['ebar_p']:.2g} | {row['alpha_rho']:+.2f} | {row['alpha_p']:.2g} |")

    marks = dict(THESIS_OPTIMA_DEG)
    plotting.plot_placement_maps({"nominal": sweeps["nominal"]}, ["I1", "I2", "I3"], marks,
                                 "Fig. 3.4: thesis indices at Q = 0.3 m/s, α = 0").savefig(IMG / "placement_fig3_4.png", dpi=90)
    plotting.plot_placement_maps({k: v for k, v in sweeps.items() if k != "nominal"}, ["I1", "I2", "I3", "Ic"], marks,
                                 "thesis indices over the library's flow conditions").savefig(IMG / "placement_thesis_envelope.png", dpi=80)
    plotting.plot_placement_maps(sweeps, ["neg_log_min_eig", "log_cond", "log_trace_inv"]).savefig(IMG / "placement_output.png", dpi=80)
    plotting.plot_placement_errors(st, ["nominal:I1", "envelope_W:Ic", "nominal:log_trace_inv", "envelope_mean:log_trace_inv"]).savefig(
        IMG / "placement_monte_carlo.png", dpi=90)


if __name__ == "__main__":
    import sys

    if sys.argv[1:] != ["placement"]:  # "placement": only the sensor-placement section (a few minutes)
        with page("results/thesis.md"):
            start("table-3-1")
            table_3_1()
            start("tables-4-1-4-2")
            estimation_tables()
            start("cramer-rao")
            information_bound()
            start("settings")
            sweeps()
    with page("results/placement.md"):
        placement_tables()
