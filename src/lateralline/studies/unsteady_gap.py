"""Today's quasi-steady estimators on a viscous *unsteady* truth: a shipped URANS run of the pitching robot.

The truth is :class:`~lateralline.flow.recorded.RecordedTruth` of a run
(:func:`~lateralline.studies.truth.urans_truth`): the sensors read the run's wall pressure at their
positions, linear in time, from the start of its kept window (a whole number of
periods after the start, so the study's ``alpha(t) = A sin(2 pi f t)`` is the
run's). The estimators are the gap table's: the potential-trained model of the
scenario, and the CFD-trained quasi-steady model (``alpha = +-4 deg`` held out)
of the steady viscous library. Each row gives the alpha RMSE, the amplitude
ratio and phase lag of alpha-hat against alpha (their fundamentals over whole
periods), and the Q RMSE, over the noise seeds.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..bodies import make_body
from ..flow.recorded import RecordedTruth, harmonic_fit
from ..offline import build_layout, build_model
from ..scenario import Scenario
from .estimation import rotation_of, simulate_estimation
from .truth import _check_motion, truth_library, urans_truth
from .viscous_model import build_cfd_model, held_out

__all__ = ["run_urans_gap", "run_holdout_gap", "scenario_for_run", "UNSTEADY_ROWS", "HOLDOUT_ROWS"]

UNSTEADY_ROWS = ("potential-trained, URANS truth", "CFD-trained quasi-steady (α = ±4° held out), URANS truth")


def run_urans_gap(sc: Scenario, run, seeds=range(10), t_min=1.0, duration=None, progress=None):
    """The unsteady rows of the gap table: each estimator on one URANS run, over noise seeds.

    Parameters
    ----------
    sc : Scenario
        The robot (its ``truth.file`` a steady viscous library for the
        CFD-trained model; its motion that of the run).
    run : lateralline.io.urans.UransRun
        The unsteady truth.
    seeds : iterable of int
        Noise seeds.
    t_min : float
        Samples before this time [s] are left out of the errors.
    duration : float, optional
        Study duration [s] (default the run's whole kept window, 3 periods:
        the amplitude and phase are fitted over its last whole periods).
    progress : callable, optional
        ``progress(k, n)`` after each run.

    Returns
    -------
    list of dict
        Per estimator row: ``row``, per seed ``alpha_rmse_deg``,
        ``amplitude_ratio`` and ``phase_lag_deg`` (alpha-hat against alpha:
        positive lags), ``speed_rmse_m_s``; ``duration_s``.
    """
    _check_motion(sc, run)
    m = sc.motion
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    lo, hi = m.offset_deg - abs(m.amplitude_deg), m.offset_deg + abs(m.amplitude_deg)
    lib = truth_library(sc, [(m.speed_m_s, lo, hi, "the motion")], layout=layout)
    pot = build_model(sc)
    cfd = build_cfd_model(sc, lib, body, layout.z, held_out(lib, (4.0,), ()), m.speed_m_s, (lo, hi))
    duration = float(run.meta["kept_to_s"] - run.meta["kept_from_s"]) if duration is None else float(duration)
    seeds = [int(s) for s in seeds]
    rows, n, k = [], 2 * len(seeds), 0
    for label, model in zip(UNSTEADY_ROWS, (pot, cfd)):
        truth = urans_truth(run, layout.z, model.snapshots.points())
        out = {"row": label, "alpha_rmse_deg": [], "amplitude_ratio": [], "phase_lag_deg": [], "speed_rmse_m_s": [],
               "duration_s": duration, "n_modes": model.n_modes}
        for seed in seeds:
            r = simulate_estimation(model, rotation_of(sc), speed=m.speed_m_s, duration=duration, sample_rate=m.sample_rate_hz,
                                    rng=np.random.default_rng(seed), truth=truth, field_times=())
            sel = r.times >= t_min - 1e-12
            a_true, a_est = np.degrees(r.alpha_true), np.degrees(r.alpha_est)
            ft, fe = (harmonic_fit(r.times[sel], a[sel], m.frequency_hz) for a in (a_true, a_est))
            amp_t, ph_t, amp_e, ph_e = ft["amplitude"], ft["phase_deg"], fe["amplitude"], fe["phase_deg"]
            out["alpha_rmse_deg"].append(float(np.sqrt(np.mean((a_est[sel] - a_true[sel]) ** 2))))
            out["amplitude_ratio"].append(amp_e / amp_t)
            out["phase_lag_deg"].append(float((ph_t - ph_e + 180.0) % 360.0 - 180.0))
            out["speed_rmse_m_s"].append(float(np.sqrt(np.mean((r.speed_est[sel] - m.speed_m_s) ** 2))))
            k += 1
            if progress is not None:
                progress(k, n)
        rows.append(out)
    return rows


def scenario_for_run(sc: Scenario, run):
    """The scenario with its motion set to the run's (amplitude, frequency, offset, speed).

    Parameters
    ----------
    sc : Scenario
        Any scenario of the run's body.
    run : lateralline.io.urans.UransRun
        The run.

    Returns
    -------
    Scenario
    """
    rm = run.meta["motion"]
    return replace(sc, motion=replace(sc.motion, amplitude_deg=float(rm["amplitude_deg"]), frequency_hz=float(rm["frequency_hz"]),
                                      offset_deg=float(rm.get("offset_deg", 0.0)), speed_m_s=float(run.meta["speed_m_s"])))


HOLDOUT_ROWS = ("potential-trained", "CFD-trained (all library cases)")


def run_holdout_gap(sc: Scenario, holdouts, seeds=range(10), duration=3.0, t_min=1.0, progress=None):
    """Today's estimators held at each independent steady hold-out (in no library): static alpha and Q errors.

    Parameters
    ----------
    sc : Scenario
        The robot (its ``truth.file`` the steady viscous library the CFD-trained model learns from).
    holdouts : dict
        :func:`lateralline.io.urans.read_steady_holdouts`: per case ``speed``, ``alpha_deg`` and the surface
        pressure ``surface_p`` at ``surface_x``, ``surface_y``.
    seeds : iterable of int
        Noise seeds.
    duration : float
        Seconds of readings per case and seed (at the scenario's sample rate).
    t_min : float
        Samples before this time [s] are left out.
    progress : callable, optional
        ``progress(k, n)`` after each run.

    Returns
    -------
    list of dict
        Per case and estimator: ``speed``, ``alpha_deg``, ``row``, per seed ``alpha_error_deg`` (mean
        alpha-hat minus alpha) and ``speed_error_m_s`` (mean Q-hat minus Q).
    """
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    wall_z = holdouts["surface_x"] + 1j * holdouts["surface_y"]
    seeds = [int(s) for s in seeds]
    out, k = [], 0
    n = len(holdouts["speed"]) * len(HOLDOUT_ROWS) * len(seeds)
    models = {}
    for i, (q, a) in enumerate(zip(holdouts["speed"], holdouts["alpha_deg"])):
        sc_q = replace(sc, motion=replace(sc.motion, speed_m_s=float(q), amplitude_deg=0.0, offset_deg=float(a),
                                          duration_s=float(duration)))
        for label in HOLDOUT_ROWS:
            span = max(4.0, abs(float(a)))
            key = (label, float(q), span)
            if key not in models:
                if label == HOLDOUT_ROWS[0]:
                    models[key] = build_model(sc_q)
                else:  # every library case: the hold-outs are in none, so nothing needs holding out
                    lib = truth_library(sc_q, [(float(q), -span, span, "the hold-outs")], layout=layout)
                    models[key] = build_cfd_model(sc_q, lib, body, layout.z, held_out(lib, (), ()), float(q), (-span, span))
            model = models[key]
            p = holdouts["surface_p"][i]
            nf = np.full((2, model.snapshots.n_points), np.nan)
            truth = RecordedTruth([0.0, duration], wall_z, np.vstack([p, p]), layout.z, [0.0, duration], nf, nf, nf,
                                  max_distance=2e-3 * body.length)
            row = {"speed": float(q), "alpha_deg": float(a), "row": label, "alpha_error_deg": [], "speed_error_m_s": []}
            for seed in seeds:
                r = simulate_estimation(model, rotation_of(sc_q), speed=float(q), duration=duration,
                                        sample_rate=sc.motion.sample_rate_hz, rng=np.random.default_rng(seed), truth=truth,
                                        field_times=())
                sel = r.times >= t_min - 1e-12
                row["alpha_error_deg"].append(float(np.degrees(np.mean(r.alpha_est[sel])) - a))
                row["speed_error_m_s"].append(float(np.mean(r.speed_est[sel]) - q))
                k += 1
                if progress is not None:
                    progress(k, n)
            out.append(row)
    return out
