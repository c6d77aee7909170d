"""Generate docs/reliability.md: fault detection, isolation and mitigation of the live estimator, measured by injection.

    python scripts/reliability_tables.py [docs/reliability.md]

For each robot (the default four-sensor Joukowski robot and the tutorial's
six-sensor layout on the same body), the chapter-4 rotation (+-5 deg at
0.2 Hz, 0.3 m/s, 10 % noise, 20 Hz) is read by sensors of which one (sensor
3) fails from t = 2 s on, in each way of lateralline.studies.reliability.FAULTS
and at several magnitudes, with two noise seeds; the live Estimator (what
`lateralline track` runs) processes it without mitigation (health.exclude =
false, Gaussian likelihood), with exclusion of the sensors it finds faulty
(the default), and with exclusion plus the Student-t likelihood.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np

from lateralline import load_scenario
from lateralline.estimation.adequacy import parity_residual
from lateralline.io.files import write_text
from lateralline.offline import build_model
from lateralline.studies.reliability import (
    FAULTS,
    clean_readings,
    gyro_rates,
    inject_fault,
    run_fault_trial,
    viscous_readings,
)

ROBOTS = {
    "4 sensors (default joukowski)": [],
    "6 sensors (tutorial layout)": ["sensors.angles_deg=[150.0, 160.0, 170.0, 190.0, 200.0, 210.0]"],
}
CELLS = [("clean", None), ("dropout", 0.2), ("dropout", 1.0), ("offset", 10.0), ("offset", 30.0), ("offset", 100.0),
         ("drift", 3.0), ("drift", 10.0), ("drift", 30.0), ("stuck", 0.0), ("spikes", 30.0), ("spikes", 100.0), ("spikes", 300.0)]
UNITS = {"dropout": "of samples", "offset": "Pa", "drift": "Pa/s", "stuck": "", "spikes": "Pa"}
VARIANTS = {"none": dict(exclude=False), "exclusion": dict(), "exclusion + Student-t": dict(residuals="student-t")}
SENSOR, ONSET, SEEDS, DURATION = 2, 2.0, (1, 2), 6.0


def _magnitude(kind, m):
    if kind == "clean":
        return "-"
    if kind == "dropout":
        return f"{m:.0%} {UNITS[kind]}"
    return f"{m:g} {UNITS[kind]}".strip() if kind != "stuck" else "frozen"


def measure(model):
    rows = []
    for kind, magnitude in CELLS:
        acc = {v: [] for v in VARIANTS}
        for seed in SEEDS:
            times, alpha, clean = clean_readings(model, np.random.default_rng(seed), DURATION)
            rng = np.random.default_rng(100 + seed)
            data = clean if kind == "clean" else inject_fault(times, clean, kind, SENSOR, magnitude, ONSET, rng)
            for name, settings in VARIANTS.items():
                acc[name].append(run_fault_trial(model, times, alpha, data, None if kind == "clean" else SENSOR, ONSET, **settings))
        after = times >= ONSET
        ref = acc["exclusion"]
        first = [t.first_detection_s for t in ref]
        rows.append({
            "fault": kind, "magnitude": _magnitude(kind, magnitude),
            "flagged": np.mean([t.flagged[after].mean() for t in ref]),
            "named": np.mean([t.named[after].mean() for t in ref]) if kind != "clean" else float("nan"),
            "detect_s": float("nan") if any(np.isnan(first)) else float(np.mean(first)),
            **{f"alpha_{v}": np.mean([t.alpha_rmse_deg for t in acc[v]]) for v in VARIANTS},
            **{f"speed_{v}": np.mean([t.speed_rmse for t in acc[v]]) for v in VARIANTS},
            **{f"cover_{v}": np.mean([t.coverage for t in acc[v]]) for v in VARIANTS},
        })
    return rows


#: The goal cases of issue 25: offset 3 sigma, drift 0.5 % of q per second; long runs for the memory of the fault ratios.
GOALS = (("offset", 3.0, "3 σ"), ("drift", 0.005, "0.5 % q/s"))
GOAL_ONSET, GOAL_DURATION, CLEAN_DURATION, WITHIN = 5.0, 60.0, 100.0, 100


def _drift_samples(model, rate_pa_per_sample, level):
    """Fewest samples after which even a test matched to the ramp reaches ``level``: n^3 |g|^2 d^2 / 3 = level.

    ``|g|^2`` is the mean squared parity signature of a 1 Pa offset of the faulty sensor over a clean run (at the MAP
    coefficients of each update), ``d`` the drift per sample [Pa].
    """
    from lateralline.estimation import Estimator

    est = Estimator(model)
    times, _, clean = clean_readings(model, np.random.default_rng(0), 20.0)
    g2 = []
    for t, p in zip(times, clean):
        _, g, dof = parity_residual(model.measurement, p, est.update(t, p).coefficients)
        g2.append(float(g[SENSOR] @ g[SENSOR]) if dof > 0 else 0.0)
    return (3.0 * level / (np.mean(g2) * rate_pa_per_sample**2)) ** (1.0 / 3.0)


def measure_goals(model):
    """Delay, share flagged and named for the goal faults (with the gyro), and the clean false-alarm rate over 2 000 samples."""
    from scipy.special import chdtri

    sigma = float(model.noise.sigma[SENSOR])
    q = 0.5 * model.scenario.fluid.density_kg_m3 * model.scenario.motion.speed_m_s**2
    times, alpha, clean = clean_readings(model, np.random.default_rng(11), CLEAN_DURATION)
    ref = run_fault_trial(model, times, alpha, clean, rates=gyro_rates(times, alpha))
    out = {"false_alarms": int(ref.flagged.sum()), "clean_samples": int(times.size), "rows": []}
    rate = 1.0 / model.scenario.motion.sample_rate_hz
    for kind, m, label in GOALS:
        mag = m * sigma if kind == "offset" else m * q
        acc = []
        for seed in SEEDS:
            times, alpha, data = clean_readings(model, np.random.default_rng(seed), GOAL_DURATION)
            data = inject_fault(times, data, kind, SENSOR, mag, GOAL_ONSET, np.random.default_rng(100 + seed))
            acc.append(run_fault_trial(model, times, alpha, data, SENSOR, GOAL_ONSET, rates=gyro_rates(times, alpha)))
        after = times >= GOAL_ONSET - 1e-12
        delays = [int(np.argmax(t.flagged[after])) if t.flagged[after].any() else None for t in acc]
        row = {"fault": kind, "label": label, "magnitude": mag, "delay": delays,
               "flagged": float(np.mean([t.flagged[after].mean() for t in acc])),
               "within": float(np.mean([t.flagged[after][WITHIN:].mean() for t in acc])),
               "named": float(np.mean([t.named[after].mean() for t in acc]))}
        if kind == "drift":
            row["bound"] = _drift_samples(model, mag * rate, float(chdtri(1, model.scenario.health.false_alarm)))
        out["rows"].append(row)
    return out


def goal_table(results):
    out = ["| robot | fault | magnitude | detection delay [samples] | faulty samples flagged | flagged after the first 100 | faulty sensor named | clean false alarms |",
           "|" + "---|" * 8]
    for robot, res in results.items():
        fa = f"{res['false_alarms']} in {res['clean_samples']}"
        for r in res["rows"]:
            delay = ", ".join("never" if d is None else str(d) for d in r["delay"])
            out.append(f"| {robot} | {r['fault']} | {r['label']} ({r['magnitude']:.3g} {'Pa' if r['fault'] == 'offset' else 'Pa/s'}) | "
                       f"{delay} | {r['flagged'] * 100:.1f} % | {r['within'] * 100:.1f} % | {r['named'] * 100:.1f} % | {fa} |")
    return out


def measure_adequacy(model):
    """Model-mismatch share, alpha RMSE and coverage on potential and viscous truth, without and with the gyro."""
    times, alpha, clean = clean_readings(model, np.random.default_rng(21), CLEAN_DURATION)
    visc = viscous_readings(model, times, alpha, np.random.default_rng(22))
    rows = []
    for truth, data in (("potential flow", clean), ("viscous (CFD library)", visc)):
        for gyro in (False, True):
            t = run_fault_trial(model, times, alpha, data, rates=gyro_rates(times, alpha) if gyro else None, start_s=GOAL_ONSET)
            after = times >= GOAL_ONSET - 1e-12
            mismatch = np.array([h == "model-mismatch" for h in t.health])
            rows.append({"truth": truth, "gyro": gyro, "samples": int(times.size), "mismatch": float(mismatch[after].mean()),
                         "false": int(mismatch.sum()), "flagged": float(t.flagged[after].mean()), "rmse": t.alpha_rmse_deg,
                         "coverage": t.coverage})
    return rows


def adequacy_table(rows):
    out = ["| truth | gyro | samples | `model-mismatch` after 5 s | any flag after 5 s | α RMSE [deg] | α 95 % coverage (after widening) |",
           "|" + "---|" * 7]
    for r in rows:
        out.append(f"| {r['truth']} | {'yes' if r['gyro'] else 'no'} | {r['samples']} | {r['mismatch'] * 100:.1f} % ({r['false']} samples) | "
                   f"{r['flagged'] * 100:.1f} % | {r['rmse']:.2f} | {r['coverage'] * 100:.1f} % |")
    return out


def _f(x, fmt):
    return "-" if x != x else format(x, fmt)


def table(rows):
    head = ("| fault | magnitude | samples flagged | faulty sensor named | time to detect [s] | "
            "α RMSE [deg] none / excl. / excl.+t | Q RMSE [mm/s] none / excl. / excl.+t | α 95 % coverage none / excl. / excl.+t |")
    out = [head, "|" + "---|" * 8]
    for r in rows:
        a = " / ".join(_f(r[f"alpha_{v}"], ".2f") for v in VARIANTS)
        q = " / ".join(_f(r[f"speed_{v}"] * 1e3, ".1f") for v in VARIANTS)
        c = " / ".join(_f(r[f"cover_{v}"] * 100, ".0f") + " %" for v in VARIANTS)
        flagged = _f(r["flagged"] * 100, ".1f") + " %" + (" (false alarms)" if r["fault"] == "clean" else "")
        named = _f(r["named"] * 100, ".0f") + (" %" if r["named"] == r["named"] else "")
        out.append(f"| {r['fault']} | {r['magnitude']} | {flagged} | {named} | {_f(r['detect_s'], '.2f')} | {a} | {q} | {c} |")
    return out


def main(argv):
    path = Path(argv[0] if argv else Path(__file__).resolve().parents[1] / "docs" / "reliability.md")
    tic = time.perf_counter()
    text = [
        "# Reliability: sensor faults, their detection and what they cost",
        "",
        "<!-- generated by `python scripts/reliability_tables.py` from lateralline.studies.reliability; do not edit -->",
        "",
        "The live estimator (`lateralline track`, `Estimator.update`) tests every sensor on every sample "
        "(`lateralline.estimation.health`): a *leave-one-sensor-out* statistic, the drop of the best prior-weighted "
        "chi-square of the whitened pressure differences when one sensor's pairs are left out (about chi-square with one "
        "degree of freedom for a healthy sensor), summed over `health.window_s` = 1 s and compared with the level of "
        "false-alarm probability `health.false_alarm` = 1e-6; a *spike* test on single samples; and a *stuck* test "
        "(8 identical readings). A sensor found faulty is named in the health flag (`fault:3`) and, with "
        "`health.exclude = true` (the default), left out of the updates until its window is consistent again. "
        "Readings that disagree beyond noise without a sensor to blame are flagged `inconsistent`.",
        "",
        f"Set-up: the chapter-4 rotation (±5° at 0.2 Hz, Q = 0.3 m/s, noise 10 % of the dynamic pressure, 20 Hz) for "
        f"{DURATION:g} s; sensor {SENSOR + 1} fails from t = {ONSET:g} s; {len(SEEDS)} noise seeds per row; errors and "
        "coverage over t ≥ 1 s. *Samples flagged*: health other than `ok` after the onset (for clean data: over the "
        "whole run, i.e. the false-alarm rate). *Faulty sensor named*: the health names the faulty sensor "
        "(`fault:3` or `missing:3`). *Time to detect*: first flagged sample after the onset. Columns *none / excl. / "
        "excl.+t*: no mitigation (`health.exclude = false`), exclusion (the default), exclusion with the Student-t "
        "likelihood (`health.residuals = \"student-t\"`, 4 degrees of freedom). Faults: "
        + "; ".join(f"*{k}*: {v}" for k, v in FAULTS.items()) + ".",
        "",
    ]
    goals, adequacy = {}, None
    for robot, extra in ROBOTS.items():
        model = build_model(load_scenario("joukowski", extra))
        text += [f"## {robot}", ""] + table(measure(model)) + [""]
        goals[robot.split(" (")[0]] = measure_goals(model)
        if adequacy is None:
            adequacy = measure_adequacy(model)
    text += goal_section(goals) + adequacy_section(adequacy)
    text += [
        "## Reading the tables",
        "",
        "- With four sensors and two modes the three independent differences leave *one* redundant difference: a fault "
        "is detected (`inconsistent`) but cannot always be pinned on one sensor, because every subset of three sensors "
        "fits the two coefficients exactly. Then nothing is excluded and the errors stay those of the faulty data: the "
        "flag is the protection. A stuck sensor and spikes are still named (the stuck test needs no redundancy; a "
        "spike stands out against the prior of the previous samples). Six sensors leave three redundant differences and "
        "isolate offsets and drifts as well.",
        "- After exclusion one sensor fewer informs the filter: the errors return towards, not always to, the clean ones.",
        "- Credible intervals: on clean data the 95 % intervals of α cover the truth about as often as they claim "
        "(first row); a fault left in the update makes them overconfident, exclusion restores them.",
        "",
        f"Generated in {time.perf_counter() - tic:.0f} s.",
    ]
    write_text(path, "\n".join(text) + "\n")
    print(f"wrote {path}")


def goal_section(goals):
    four = goals["4 sensors"]
    drift4 = [r for r in four["rows"] if r["fault"] == "drift"][0]
    return [
        "## Faults with memory: the goal cases",
        "",
        "Besides the one-window tests above, every sensor has a likelihood ratio with memory "
        "(`lateralline.estimation.adequacy`): the parity residual (the part of the whitened residual no flow of the "
        "model can produce) is correlated with each sensor's offset signature, with exponential forgetting over "
        "`health.fault_memory_s` = 5 s; above the chi-square level of `health.false_alarm` a fault is detected, and "
        "named when one sensor's ratio exceeds every other's by the same level. "
        f"Set-up: the rotation for {GOAL_DURATION:g} s, sensor {SENSOR + 1} faulty from t = {GOAL_ONSET:g} s, "
        f"{len(SEEDS)} seeds (one delay per seed), with the gyro; clean false alarms: any flag in "
        f"{CLEAN_DURATION * 20:.0f} clean samples. σ is the sensor noise (10 % of q = ρQ²/2).",
        "",
        *goal_table(goals),
        "",
        "- Four sensors detect a 3 σ offset within a few samples but cannot name the sensor: with two modes the three "
        "independent differences leave one parity direction, every sensor's offset signature lies along it, and the "
        "ratios of all four sensors are equal (the health says `inconsistent`). Six sensors leave three parity "
        "directions and name it.",
        f"- A drift of 0.5 % of q per second is {drift4['magnitude']:.3g} Pa/s, {drift4['magnitude'] / 20:.3g} Pa per sample: "
        f"after 100 samples the error is {drift4['magnitude'] * 5:.2g} Pa, a quarter of the noise. Even a test matched to "
        f"the ramp (its whole parity signal, n³ |g|² d² / 3, against the same level) needs at least "
        f"{drift4['bound']:.0f} samples with four sensors: the goal of 100 samples is beyond what the readings contain "
        "at this noise level, whatever the test; the memory detects it later, as the table shows.",
        "",
    ]


def adequacy_section(rows):
    pot = [r for r in rows if r["truth"].startswith("potential") and not r["gyro"]][0]
    visc = [r for r in rows if r["truth"].startswith("viscous") and not r["gyro"]][0]
    return [
        "## Model adequacy: does the model fit?",
        "",
        "After each update the parity residuals of the last `health.mismatch_window_s` = 5 s are summed and compared "
        "with the chi-square level of their degrees of freedom (`health.mismatch_false_alarm` = 1e-6); with the "
        "robot's gyro (the known rate of change of α, the `control` of `Estimator.update`), the estimated α is also "
        "regressed on the integrated rate over the window, and a slope that differs from 1 by more than "
        "`health.rate_tolerance` = 10 % (and by more than its standard error allows) is a mismatch too. A mismatch is "
        "flagged `model-mismatch` and the intervals are widened (`health.on_mismatch`: by the residual excess, and the "
        "α interval to hold the gyro's angle) or withheld. The default four-sensor robot, potential-flow model, "
        "on the rotation for 100 s read in potential flow and in the viscous flow of the shipped Joukowski CFD library:",
        "",
        *adequacy_table(rows),
        "",
        f"- Without a gyro the viscous readings are not flagged ({visc['mismatch'] * 100:.1f} %): on this foil the viscous "
        "wall pressure at the four sensors is almost exactly the potential flow's at a smaller angle (about 0.8 α: the "
        "viscous lift slope is lower), leaving a noise-free parity chi-square of 0.003 to 0.09 per sample against 1 for "
        "noise. No test of these pressures can tell that flow from a potential one; the α error "
        f"({visc['rmse']:.2f}° RMS) is a scale error the gyro exposes at once.",
        f"- On potential truth the intervals keep their coverage ({pot['coverage'] * 100:.1f} %).",
        "- `lateralline track` reads pressures only: until its input carries a gyro column the gyro test runs in the "
        "studies and the Python API (`Estimator.update(t, p, control=rate)`).",
        "",
    ]


if __name__ == "__main__":
    main(sys.argv[1:])
