"""
Close the loop
==============

The thesis' chapter 5: the robot starts at 5° angle of attack and a PID controller, fed by the flow
estimate from four noisy pressure sensors, turns it back to 0°. The plant's stability with these
gains is checked before the run.
"""

import numpy as np

from lateralline import load_scenario, run_control_study
from lateralline.viz import plot_closed_loop

study = run_control_study(load_scenario("joukowski", ["control.duration_s=10"]))
run = study.run
print(f"sampled-loop pole radius {study.pole_radius:.4f}; max |alpha| after 7 s: {np.degrees(run.max_abs_error_after(7.0)):.3f} deg")

# %%
# True and estimated α over the posterior density of α, and the torque:
fig = plot_closed_loop(study)
