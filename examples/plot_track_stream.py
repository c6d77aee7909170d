"""
Track a recorded stream
=======================

Live estimation as ``lateralline track`` does it: build the model once, then feed a stream of
``t, p1, ..., pN`` lines (time [s], gauge pressures [Pa]) to the :class:`~lateralline.Estimator`, one
sample at a time. The recording here is simulated (the robot turning ±5° at 0.2 Hz, 10 % noise), and
one sensor drops out for two seconds.
"""

import io

import matplotlib.pyplot as plt
import numpy as np

from lateralline import Estimator, load_scenario, run_estimation_study
from lateralline.io import read_samples

study = run_estimation_study(load_scenario("joukowski", ["motion.duration_s=8"]))
truth = study.run          # a simulated recording, with the true alpha

# %%
# The recording as the CSV text a robot would send; sensor 2 reads nothing from 3 s to 5 s.
lines = ["t,p1,p2,p3,p4"]
for t, p in zip(truth.times, truth.pressures):
    fields = [repr(float(v)) for v in p]
    if 3.0 <= t < 5.0:
        fields[1] = ""
    lines.append(",".join([repr(float(t)), *fields]))
stream = io.StringIO("\n".join(lines) + "\n")

# %%
# The offline stage once (here the study's own model; on the robot ``load_model("model.nc")``, the file
# ``lateralline build`` writes), then one filter step per sample.
est = Estimator(study.model)
rows = [est.update(t, p) for _, t, p in read_samples(stream, est.n_sensors)]
alpha = np.degrees([e.alpha for e in rows])
lo, hi = np.degrees(np.array([e.alpha_interval for e in rows])).T
print("health flags:", sorted({e.health for e in rows}))
print(f"median latency {1e3 * np.median([e.latency_s for e in rows]):.1f} ms per sample")

fig, ax = plt.subplots(figsize=(7, 3.2))
ax.fill_between(truth.times, lo, hi, alpha=0.3, label="95 % credible interval")
ax.plot(truth.times, np.degrees(truth.alpha_true), "k--", label="true α")
ax.plot(truth.times, alpha, label="estimated α")
ax.axvspan(3.0, 5.0, color="0.9", label="sensor 2 missing")
ax.set_xlabel("t [s]")
ax.set_ylabel("α [deg]")
ax.legend(loc="upper right", fontsize=8)
fig.tight_layout()
