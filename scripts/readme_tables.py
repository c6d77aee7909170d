"""Regenerate the numbers quoted in the README (prints Markdown tables).

Run:  python scripts/readme_tables.py > /tmp/tables.md
Also writes the README figures to docs/img/.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from lateralline import plotting
from lateralline.pipeline import (
    build_body, build_layout, build_library, build_noise, build_pod, run_estimation_study, run_pod_study,
)
from lateralline.scenario import load_scenario
from lateralline.sensors import MeasurementModel
from lateralline.study import TrueFlow

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"


def table_3_1():
    print("### Table 3.1: mean Ē over the 231 library snapshots (Joukowski, default grid)\n")
    sc = load_scenario("joukowski")
    comp, speed = run_pod_study(sc, "components"), run_pod_study(sc, "speed")
    print("| modes | thesis | `speed` (ours) | `components` (ours) | `speed` energy fraction |")
    print("|---|---|---|---|---|")
    thesis = [2.57, 0.18, 0.16, 0.07]
    for k in range(4):
        print(f"| {k + 1} | {thesis[k]:.2f} % | {speed.ebar_mean[k]:.3f} % | {comp.ebar_mean[k]:.2g} % | {speed.energy_fraction[k]:.3g} |")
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
    thesis = {
        "circle": {0: 3.53, 1.25: 0.90, 2.5: 1.02, 3.75: 1.03, 5: 1.02},
        "joukowski": {0: 26.9, 0.5: 1, 1: 0.94, 1.5: 0.94, 2: 1.15, 2.5: 1.15, 3: 3.44, 3.5: 2.86, 4: 0.87, 4.5: 0.98, 5: 1.02},
    }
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
        plotting.plot_estimated_fields(st).savefig(IMG / f"fields_{kind}.png", dpi=90)
        plotting.plot_estimation_timeseries(st).savefig(IMG / f"timeseries_{kind}.png", dpi=90)


def information_bound():
    print("\n### Cramér-Rao bound on the first coefficient (≈ flow speed), α = 0, 10 % noise\n")
    print("| body | per sample | after 20 samples (1 s) | after 110 samples (5.5 s) |")
    print("|---|---|---|---|")
    for kind in ("circle", "joukowski"):
        sc = load_scenario(kind)
        body = build_body(sc)
        layout = build_layout(sc, body)
        snaps = build_library(sc, body, layout)
        pod = build_pod(sc, snaps)
        model = MeasurementModel(pod, layout, 2)
        w = build_noise(sc, layout.n_sensors).whitener()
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
        ("joukowski", ["pod.formulation=speed", "pod.n_modes=3", "filter.grid_points=61"], "`speed`, 3 modes (61³ grid)"),
        ("joukowski", ["pod.formulation=speed", "pod.n_modes=4", "filter.grid_points=31"], "`speed`, 4 modes (31⁴ grid)"),
    ]
    for kind, ov, label in rows:
        run = run_estimation_study(load_scenario(kind, ov)).run
        print(f"| {kind} | {label} | {run.median_ebar():.2f} % |")


if __name__ == "__main__":
    table_3_1()
    estimation_tables()
    information_bound()
    sweeps()
