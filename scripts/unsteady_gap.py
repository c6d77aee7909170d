"""The gap of today's quasi-steady estimator against the unsteady panel truth (docs/unsteady.md, "The gap").

Run:  nice python scripts/unsteady_gap.py > /tmp/gap.md
(a few minutes on 2 shared cores).  The thesis' manoeuvre (Joukowski robot, alpha = 5 deg sin(2 pi 0.2 t),
0.3 m/s, k = pi f c / U = 0.40): the potential-trained estimator of the `joukowski` scenario against the
closed-form quasi-steady truth (what every table so far used) and against the unsteady panel method
(`truth.kind = "unsteady_panel"`, pitch about mid-chord), sensor noise seeds 0-9 on the same truth.
Writes the table between the page's ``generated`` markers (scripts/pages.py).
"""

from __future__ import annotations

import os
import time

import numpy as np
from pages import page, start

from lateralline import load_scenario
from lateralline.offline import build_model
from lateralline.studies.estimation import rotation_of, simulate_estimation
from lateralline.studies.truth import make_truth

SEEDS = range(10)


def sinusoid_fit(t, y, f):
    """Complex amplitude of the sin(2 pi f t) component of y (least squares with a mean and a cosine)."""
    om = 2.0 * np.pi * f
    _, c, s = np.linalg.lstsq(np.stack([np.ones_like(t), np.cos(om * t), np.sin(om * t)], 1), y, rcond=None)[0]
    return s + 1j * c


def metrics(run, f, speed, t_fit):
    after = run.times >= 1.0
    rmse = np.degrees(np.sqrt(np.mean((run.alpha_est[after] - run.alpha_true[after]) ** 2)))
    q = np.sqrt(np.mean((run.speed_est[after] - speed) ** 2))
    fit = run.times >= t_fit
    h = sinusoid_fit(run.times[fit], run.alpha_est[fit], f) / sinusoid_fit(run.times[fit], run.alpha_true[fit], f)
    return rmse, abs(h), -np.degrees(np.angle(h)), q


def gap_table():
    rows = []
    for kind in ("steady", "unsteady_panel"):
        sc = load_scenario("joukowski", [f"truth.kind={kind}"])
        model = build_model(sc)
        m = model.scenario.motion
        t0 = time.time()
        truth = make_truth(model)
        t_truth = time.time() - t0
        res = []
        for seed in SEEDS:
            run = simulate_estimation(model, rotation_of(model.scenario), speed=m.speed_m_s, duration=m.duration_s,
                                      sample_rate=m.sample_rate_hz, rng=np.random.default_rng(seed), truth=truth)
            res.append(metrics(run, m.frequency_hz, m.speed_m_s, m.duration_s - 1.0 / m.frequency_hz))
        rows.append((kind, np.array(res), t_truth))
    chord = 0.192
    k = np.pi * m.frequency_hz * chord / m.speed_m_s
    print(f"### The thesis' manoeuvre: ±{m.amplitude_deg:g}° at {m.frequency_hz:g} Hz, {m.speed_m_s:g} m/s, k = {k:.2f}\n")
    print("The `joukowski` scenario's potential-trained estimator (POD of the quasi-steady library, grid filter, "
          "4 sensors, 10 % noise); median over noise seeds 0–9 (range). α and Q RMSE after the first second; "
          "amplitude ratio and phase lag of α̂ against α from the last full period.\n")
    print("| truth | α RMSE | amplitude ratio α̂/α | phase lag of α̂ | Q RMSE | truth built in |")
    print("|---|---|---|---|---|---|")
    label = {"steady": "quasi-steady potential flow (closed form, as so far)",
             "unsteady_panel": "unsteady panel method, free wake, pivot at mid-chord"}
    for kind, res, t_truth in rows:
        med, lo, hi = np.median(res, 0), res.min(0), res.max(0)
        print(f"| {label[kind]} | {med[0]:.2f}° ({lo[0]:.2f}–{hi[0]:.2f}) | {med[1]:.3f} ({lo[1]:.3f}–{hi[1]:.3f}) | "
              f"{med[2]:+.1f}° ({lo[2]:+.1f}–{hi[2]:+.1f}) | {1e3 * med[3]:.1f} mm/s ({1e3 * lo[3]:.1f}–{1e3 * hi[3]:.1f}) | "
              f"{t_truth:.0f} s |")
    print(f"\n(load average {os.getloadavg()[0]:.1f} on 2 cores)\n")


if __name__ == "__main__":
    with page("unsteady.md"):
        start("unsteady-gap")
        gap_table()
