"""Regenerate the "wake of unknown frequency" section of docs/results/viscous_wake.md.

Run: python scripts/wake_frequency_tables.py   (about three minutes on one core)
Trains on the shipped OpenFOAM Re = 100 run, tests on the Nek5000 DNS
(shared/data/ or $LATERALLINE_NEK5000). Prints Markdown, writes it between the
page's ``generated`` markers (scripts/pages.py) and writes docs/img/wake_frequency.png. No OpenFOAM.
"""

from __future__ import annotations

import platform
import sys
import time
from pathlib import Path

import numpy as np
from pages import page, start

from lateralline.io.files import atomic_write
from lateralline.studies.wake import load_nek5000
from lateralline.studies.wake_frequency import run_wake_frequency_study, zero_crossing_strouhal
from lateralline.viz.wake_frequency import plot_wake_frequency

IMG = Path(__file__).resolve().parent.parent / "docs" / "img"


def _progress(k, n):
    print(f"\r run {k}/{n}", end="", file=sys.stderr)


def main():
    t0 = time.perf_counter()
    st = run_wake_frequency_study(n_probes=(1, 2, 4), sigmas=(0.05, 0.1), progress=_progress)
    wall = time.perf_counter() - t0
    print(file=sys.stderr)
    import matplotlib.pyplot as plt

    fig = plot_wake_frequency(st)
    atomic_write(IMG / "wake_frequency.png", lambda p: fig.savefig(p, dpi=110, format="png", bbox_inches="tight"))
    plt.close(fig)
    s = st.settings
    data = load_nek5000()
    t, a1 = data["t"], data["a"][:, 0]
    amp = np.hypot(data["a"][:, 0], data["a"][:, 1])
    t_half = t[np.argmax(amp >= 0.5 * np.median(amp[-200:]))]
    start("wake-frequency-setup")
    print(f"Training: the shipped OpenFOAM run ({s['openfoam_samples']} samples, unconfined), velocity POD (mean subtracted), "
          f"{s['n_modes']} modes; its fitted dynamics shed at St = {st.training_strouhal:.4f}. Test: the Nek5000 DNS (confined, "
          f"|y| ≤ 5 D), St = {st.reference_strouhal:.4f} from the zero crossings of its own a₁ over t ≥ 150 "
          f"({100 * (st.reference_strouhal / st.training_strouhal - 1):+.1f} % against the training wake), sampled every "
          f"{s['dt']:g} D/U. Probes read u and v (N probes = 2N readings) at x = 1.5, 1.5, 2.5, 2.5 D, y = ±0.6 D; noise σ per "
          f"reading in units of U. Filter state: the {s['n_modes']} OpenFOAM coefficients, the frequency ratio s (random walk "
          f"{s['rate_std']:g}/√(D/U), prior 1 ± 0.15) and one bias per reading (random walk {s['bias_std']:g} U/√(D/U), "
          f"prior ± 0.2 U); the fixed-frequency filter is the same filter with s held at 1. Shedding phase: the estimated field "
          f"projected by least squares onto the DNS's nine modes over the wake box x ∈ [{s['box'][0]:g}, {s['box'][1]:g}] D, "
          f"|y| ≤ {s['box'][2]:g} D, against the DNS's own atan2(a₂, a₁). Scores from two periods after the window starts "
          f"(transient: after the amplitude first reaches half its limit-cycle value, t = {t_half:.1f}). Median over seeds "
          f"{', '.join(map(str, s['seeds']))}; wall time {wall:.0f} s on {platform.machine()}.")
    start("wake-frequency-table")
    print("| DNS window | process noise (× RMS /√(D/U)) | N probes | σ [U] | filter | median \\|phase error\\| [deg] | "
          "95th percentile [deg] | St (last period) | St error [%] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for w, q, n, sg, kind, med, p95, sh, err in st.table():
        print(f"| {w} | {q:g} | {n} | {sg:g} | {kind} | {med:.1f} | {p95:.1f} | {sh:.4f} | {err:+.2f} |")
    start("wake-frequency-transient")
    runs = [r for r in st.runs if r.window == "transient" and r.filter == "frequency" and r.n_probes == 4 and r.sigma == 0.05
            and r.coefficient_std == min(s["coefficient_stds"])]
    print("| t [D/U] | DNS amplitude \\|(a₁, a₂)\\| | DNS St (zero crossings of a₁) | filter St (N = 4, mean over the interval and seeds) |")
    print("|---|---|---|---|")
    for lo, hi in ((55, 70), (70, 85), (85, 100), (100, 150), (150, 300)):
        sel = (t >= lo) & (t < hi)
        fs = np.median([np.mean(r.strouhal[(r.times >= lo) & (r.times < hi)]) for r in runs])
        amp = np.median(np.hypot(data["a"][sel, 0], data["a"][sel, 1]))
        print(f"| {lo}–{hi} | {amp:.2f} | {zero_crossing_strouhal(t[sel], a1[sel]):.4f} | {fs:.4f} |")
    start("wake-frequency-box")
    print("| wake box x range [D] | \\|y\\| ≤ [D] | frequency filter: median \\|phase error\\| [deg] | fixed: [deg] |")
    print("|---|---|---|---|")
    for box in ((-1.0, 4.0, 1.5), (-1.0, 6.0, 2.0), (-1.0, 10.0, 3.0), (-5.0, 15.0, 5.0)):
        b = run_wake_frequency_study(n_probes=(4,), coefficient_stds=(min(s["coefficient_stds"]),), box=box, windows=(("limit cycle", 150.0, 299.9),),
                                     progress=_progress)
        rows = {r[4]: r for r in b.table()}
        print(f"| {box[0]:g} … {box[1]:g} | {box[2]:g} | {rows['frequency'][5]:.1f} | {rows['fixed'][5]:.1f} |")
    print(file=sys.stderr)


if __name__ == "__main__":
    with page("results/viscous_wake.md"):
        main()
