"""The unsteady estimator beside the quasi-steady one on held-out unsteady truths (docs/results/unsteady_estimator.md).

Run:  nice python scripts/unsteady_estimator.py
(about 15 minutes on 2 shared cores: four training runs of the unsteady panel method, four test truths, 2 x 5 x 10
filter runs).  The `joukowski` scenario (4 sensors, 10 % noise, grid filter); the unsteady estimator's tap model is
identified from `filter.unsteady_training` (+-3 and +-7 deg at 0.07, 0.14, 0.28, 0.55 Hz); the test motions are
+-5 deg at k = 0.1, 0.2, 0.4, 0.8 (unsteady panel truth, in no training set) and the shipped URANS run of the
thesis' manoeuvre.  Writes the table between the page's ``generated`` markers and docs/img/unsteady_estimator.png.
"""

from __future__ import annotations

import io
import os
import time

import numpy as np
from pages import ROOT, page, start

from lateralline import load_scenario
from lateralline.io.files import write_bytes
from lateralline.io.urans import read_urans_run
from lateralline.offline import build_model
from lateralline.studies.unsteady_estimator import ESTIMATORS, estimator_pair, panel_case, run_case, urans_case

SEEDS = range(10)
KS = (0.1, 0.2, 0.4, 0.8)
URANS_RUN = "thesis_sst"


def _cells(res):
    a = {k: np.median(v) for k, v in res.items() if k != "run"}
    return (f"{a['alpha_rmse_deg']:.2f}°", f"{a['amplitude_ratio']:.3f}", f"{a['phase_lag_deg']:+.1f}°",
            f"{1e3 * a['speed_rmse_m_s']:.1f} mm/s")


def main():
    tic = time.time()
    models = estimator_pair(build_model(load_scenario("joukowski")))
    taps = models["unsteady"].unsteady
    chord = taps.chord
    rows, runs = [], {}
    for k in KS:
        cases, truth = panel_case(models, k, chord)
        for label, model in cases.items():
            res = run_case(model, truth, SEEDS, keep_run=True)
            rows.append((f"unsteady panel, k = {k:g} ({model.scenario.motion.frequency_hz:.3f} Hz)", label, res))
            runs[(f"panel k = {k:g}", label)] = res["run"]
    run = read_urans_run(URANS_RUN)
    for label, (model, truth) in urans_case(models, run).items():
        res = run_case(model, truth, SEEDS, history=float(run.meta["kept_from_s"]), keep_run=True)
        rows.append((f"URANS thesis run `{URANS_RUN}` (k = {run.meta['motion']['reduced_frequency_k']:.2f})", label, res))
        runs[("URANS thesis", label)] = res["run"]
    e = taps.shift
    print("The `joukowski` scenario's estimators (POD of the quasi-steady potential library, grid filter, 4 sensors, "
          "10 % noise), ±5° pitch about mid-chord at 0.3 m/s; median over noise seeds 0–9. α and Q RMSE after the first "
          "second; amplitude ratio and phase lag (positive: α̂ lags) of α̂'s fundamental against α's over the last "
          "period. The unsteady estimator's tap model was identified from unsteady panel runs of "
          + ", ".join(f"±{a:g}° at {f:g} Hz" for a, f in taps.training)
          + f" (fit residual {taps.fit_rms:.2f} Pa RMS over the training samples; the noise is "
          f"{0.1 * 0.5 * 1000 * 0.3 ** 2:.1f} Pa); identified effective-angle shift e = ({e[0]:.3f}, {e[1]:.3f}, {e[2]:.3f}) "
          f"against thin-aerofoil theory's ({taps.lever / chord:.3f}, -1, -1).\n")
    print("| truth (held out) | estimator | α RMSE | amplitude ratio α̂/α | phase lag of α̂ | Q RMSE |")
    print("|---|---|---|---|---|---|")
    for truth, label, res in rows:
        print(f"| {truth} | {label} | " + " | ".join(_cells(res)) + " |")
    print(f"\n(load average {os.getloadavg()[0]:.1f} on 2 cores; {time.time() - tic:.0f} s)\n")
    figure(runs)


def figure(runs):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = sorted({k for k, _ in runs}, key=lambda s: (s.startswith("URANS"), s))
    fig, axs = plt.subplots(len(keys), 1, figsize=(9, 2.3 * len(keys)), layout="constrained")
    for ax, key in zip(np.atleast_1d(axs), keys):
        r = runs[(key, "unsteady")]
        ax.plot(r.times, np.degrees(r.alpha_true), "k-", lw=1.5, label="α (truth)")
        for label, style in zip(ESTIMATORS, ("C3--", "C0-")):
            rr = runs[(key, label)]
            ax.plot(rr.times, np.degrees(rr.alpha_est), style, lw=1, label=f"α̂ {label}")
        ax.set_title(f"{key}, noise seed 0", fontsize=9)
        ax.set_ylabel("α [deg]")
        ax.grid(alpha=0.3)
    np.atleast_1d(axs)[0].legend(fontsize=8, ncol=3)
    np.atleast_1d(axs)[-1].set_xlabel("t [s]")
    buf = io.BytesIO()
    fig.savefig(buf, dpi=90, bbox_inches="tight", format="png")
    write_bytes(ROOT / "docs" / "img" / "unsteady_estimator.png", buf.getvalue())


if __name__ == "__main__":
    with page("results/unsteady_estimator.md"):
        start("unsteady-estimator")
        main()
