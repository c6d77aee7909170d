"""
Estimate the flow around your own contour
=========================================

Any closed 2-D outline can be a robot: here a blunt, slightly asymmetric hull given as
coordinates, written to a CSV file (``x, y`` columns, as a CAD export would be). The panel method
computes its potential flow, and the chapter-4 study estimates the flow around it from four
pressure sensors near the nose while it turns ±5° in a 0.3 m/s stream.
"""

import tempfile
from pathlib import Path

import numpy as np

from lateralline import load_scenario, run_estimation_study
from lateralline.viz import plot_estimated_fields

# %%
# The outline: a rounded head, a tapering tail and a little camber, 200 points
# counter-clockwise from the tail (the orientation and start point are fixed if not).
s = np.linspace(0.0, 2.0 * np.pi, 200, endpoint=False)
x = 0.5 + 0.5 * np.cos(s)
y = 0.09 * np.sin(s) * (1.0 - 0.6 * x) ** 0.8 * (1.0 + 0.3 * np.cos(s)) + 0.01 * np.sin(np.pi * x)
path = Path(tempfile.mkdtemp()) / "hull.csv"
path.write_text("x,y\n" + "\n".join(f"{a:.6f},{b:.6f}" for a, b in zip(x, y)) + "\n")

# %%
# A scenario names the file (``body.contour``), the length of the robot and where the sensors sit
# (arc-length fractions: 0.5 is the head); 4 s of the rotation keep this example quick.
scenario = load_scenario("joukowski", [
    "body.kind='contour'", f"body.contour='{path}'", "body.chord_m=0.25",
    "sensors.angles_deg=[]", "sensors.arc_fractions=[0.47, 0.49, 0.51, 0.53]",
    "motion.duration_s=4",
])
study = run_estimation_study(scenario)
print(f"median error over t >= 1 s: {study.run.median_ebar():.2f} %")

# %%
# True and estimated flow speed at the last kept frame, with the sensors.
fig = plot_estimated_fields(study)
