"""
Place the sensors
=================

Where should four sensors go on the Joukowski robot? The placement study sweeps every symmetric
placement (two angles and their mirrors) on a 1° grid, scores each by the observability Gramian of
its pressure differences, and searches free placements. This example skips the Monte Carlo check of
the candidates (``placement.mc_seeds=0``); the full study: ``lateralline place-sensors joukowski``.
"""

from lateralline import load_scenario, run_placement_study
from lateralline.viz import plot_placement_maps

study = run_placement_study(load_scenario("joukowski", ["placement.mc_seeds=0"]))
for name, sweep in study.sweeps.items():
    g1, g2, value = sweep.best["log_trace_inv"]
    print(f"{name:>13}: best symmetric placement {g1:g}° / {g2:g}° (log tr W^-1 = {value:.3f})")
for name, opt in study.optima.items():
    print(f"{name:>13}: free optimum", ", ".join(f"{a:g}°" for a in opt.angles_deg))

# %%
# The full-vector Gramian measures over (γ₁, γ₂), at the nominal point and over the envelope:
fig = plot_placement_maps(study.sweeps, ["neg_log_min_eig", "log_trace_inv"])
