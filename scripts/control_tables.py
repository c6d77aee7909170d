"""Regenerate the tables of docs/results/control.md: section 3.2 (mapping) and chapter 5 (tracking, closed loop).

Run: python scripts/control_tables.py   (about five minutes on 2 cores)
Prints Markdown, writes it between the page's ``generated`` markers (scripts/pages.py)
and writes docs/img/alpha_tracking_joukowski.png, closed_loop_*.png, mapping_*.png.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
from pages import page, record, start

from lateralline import load_scenario
from lateralline import viz as plotting
from lateralline.studies import run_control_study, run_estimation_study, run_mapping_study

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"
SPEED4 = ["pod.formulation='speed'", "pod.n_modes=4", "filter.kind='grid'", "filter.grid_points=31", "filter.diffusion=[0.002,0.04,0.04,0.04]"]


def mapping_tables():
    for label, extra in (("components, 2 modes", []), ("speed, 4 modes", SPEED4[:2])):
        t = time.perf_counter()
        comp = run_mapping_study(load_scenario("joukowski", extra))
        print(f"\n### mapping: {label} ({time.perf_counter() - t:.1f} s)")
        print("| mapping | epochs | train α [deg] | validation α [deg] | test α [deg] | off-library α [deg] | validation Q [m/s] | off-library Q [m/s] |")
        print("|---|---|---|---|---|---|---|---|")
        for name, e in comp.errors.items():
            ep = comp.epochs.get(name, "–")
            print(f"| {name} | {ep} | {e['train']['alpha_deg']:.3g} | {e['validation']['alpha_deg']:.3g} | {e['test']['alpha_deg']:.3g} | "
                  f"{e['off_library']['alpha_deg']:.3g} | {e['validation']['speed_m_s']:.3g} | {e['off_library']['speed_m_s']:.3g} |")
        tag = "components" if not extra else "speed4"
        if not extra:
            record(mapping_mlp10_alpha=f"{comp.errors['mlp-10']['off_library']['alpha_deg']:.3g}°")
        plotting.plot_mapping_comparison(comp).savefig(IMG / f"mapping_{tag}.png", dpi=100)


def tracking():
    rows = []
    for seed in range(10):
        st = run_estimation_study(load_scenario("joukowski", [f"run.seed={seed}"]))
        r = st.run
        sel = r.times >= 1.0
        cover = ((r.alpha_true >= r.alpha_interval[:, 0]) & (r.alpha_true <= r.alpha_interval[:, 1]))[sel].mean()
        rows.append((np.degrees(r.alpha_rmse(1.0)), cover, np.degrees(np.diff(r.alpha_interval, axis=1))[sel].mean(),
                     np.sqrt(np.mean((r.speed_est - r.speed_true)[sel] ** 2))))
        if seed == 0:
            plotting.plot_alpha_tracking(st).savefig(IMG / "alpha_tracking_joukowski.png", dpi=100)
    rows = np.array(rows)
    print("\n### tracking (joukowski, t >= 1 s)")
    record(tracking_alpha_rmse=f"{rows[0, 0]:.3f}°", tracking_coverage=f"{100 * rows[0, 1]:.0f} %")
    print(f"- seed 0: alpha RMSE {rows[0, 0]:.3f} deg, 95 % interval coverage {rows[0, 1]:.2f}, mean width {rows[0, 2]:.2f} deg, "
          f"speed RMSE {rows[0, 3] * 1e3:.2f} mm/s")
    print(f"- seeds 0-9: alpha RMSE median {np.median(rows[:, 0]):.3f} (range {rows[:, 0].min():.3f}-{rows[:, 0].max():.3f}) deg, "
          f"coverage median {np.median(rows[:, 1]):.2f}, speed RMSE median {np.median(rows[:, 3]) * 1e3:.2f} mm/s")


def closed_loop():
    print("\n### closed loop")
    for label, extra, seeds in (("components, 2 modes", [], range(10)), ("speed, 4 modes (thesis)", SPEED4, range(3))):
        worst, settle, est_rms, step = [], [], [], []
        for seed in seeds:
            st = run_control_study(load_scenario("joukowski", extra + [f"run.seed={seed}"]))
            r = st.run
            worst.append(np.degrees(r.max_abs_error_after(7.0)))
            s = r.settling_time(np.radians(0.5))
            settle.append(np.nan if s is None else s)
            est_rms.append(np.degrees(np.sqrt(np.mean((r.alpha_est - r.alpha_true) ** 2))))
            step.append(np.median(r.update_seconds) * 1e3)
            if seed == 0:
                tag = "components" if not extra else "speed4"
                plotting.plot_closed_loop(st).savefig(IMG / f"closed_loop_{tag}.png", dpi=100)
                print(f"- {label}: J = {st.dynamics.inertia:.4g} kg m^2, pole radius {st.pole_radius:.4f}")
        worst, settle = np.array(worst), np.array(settle)
        record(**{f"closed_loop_{'components' if not extra else 'speed4'}": f"{worst[0]:.3f}°"})
        print(f"- {label}: seed 0 max|alpha| t>=7 s {worst[0]:.3f} deg, settling (0.5 deg) {settle[0]:.2f} s; "
              f"seeds {seeds.start}-{seeds.stop - 1}: max|alpha| median {np.median(worst):.3f} (max {worst.max():.3f}) deg, "
              f"settling median {np.nanmedian(settle) if np.isfinite(settle).any() else np.nan:.2f} s "
              f"({np.isfinite(settle).sum()}/{len(settle)} settle), alpha_est RMS {np.median(est_rms):.3f} deg, step {np.median(step):.1f} ms")


if __name__ == "__main__":
    with page("results/control.md"):
        start("mapping")
        mapping_tables()
        start("tracking")
        tracking()
        start("closed-loop")
        closed_loop()
