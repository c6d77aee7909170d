"""The unsteady estimator (``filter.model = "unsteady"``) beside the quasi-steady one on held-out unsteady truths.

Truths: the unsteady panel method at reduced frequencies k = pi f c / Q of
0.1, 0.2, 0.4, 0.8 (+-5 deg, pitch about ``truth.pivot_fraction``), whose
frequencies and amplitude are in no training motion of the unsteady tap
model (``filter.unsteady_training``), and a shipped moving-mesh URANS run of
the thesis' manoeuvre.  Both estimators share one offline model (POD,
mapping, grid); the unsteady one adds the identified tap model and the body
rate as a known input.  Each row: alpha RMSE after ``t_min``, amplitude ratio
and phase lag of alpha-hat against alpha (their fundamentals over the last
whole period), Q RMSE, per noise seed.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..errors import ConfigError
from ..flow.recorded import harmonic_fit
from ..scenario import Scenario
from ..sensors.unsteady import build_tap_model
from .estimation import rotation_of, simulate_estimation
from .truth import _check_motion, make_truth, urans_truth

__all__ = ["ESTIMATORS", "estimator_pair", "panel_case", "run_case", "urans_case", "reduced_frequency", "SensorsOnly"]

#: The two estimators of every row: label -> filter.model.
ESTIMATORS = {"quasi-steady": "quasi_steady", "unsteady": "unsteady"}


def reduced_frequency(sc: Scenario, chord):
    """The reduced frequency ``k = pi f c / Q`` of the scenario's motion.

    Parameters
    ----------
    sc : Scenario
        Its motion's frequency [Hz] and speed [m/s].
    chord : float
        c [m].

    Returns
    -------
    float
    """
    return np.pi * sc.motion.frequency_hz * chord / sc.motion.speed_m_s


def estimator_pair(model, progress=None):
    """The quasi-steady model and the unsteady one (its tap model identified from the training motions).

    Parameters
    ----------
    model : OfflineModel
        A quasi-steady model built from a scenario (with its body).
    progress : callable, optional
        ``progress(k, n)`` after each training run.

    Returns
    -------
    dict
        ``{"quasi-steady": model, "unsteady": model with filter.model = "unsteady"}``.
    """
    sc = model.scenario
    taps = build_tap_model(sc, model.body, model.layout.z, progress=progress)
    unsteady = replace(model, scenario=replace(sc, filter=replace(sc.filter, model="unsteady")), unsteady=taps)
    return {"quasi-steady": replace(model, scenario=replace(sc, filter=replace(sc.filter, model="quasi_steady"))), "unsteady": unsteady}


def panel_case(models, k, chord, amplitude_deg=5.0):
    """Both estimators' models for the unsteady panel truth at reduced frequency ``k``, and that truth.

    Parameters
    ----------
    models : dict
        From :func:`estimator_pair`.
    k : float
        Reduced frequency (positive).
    chord : float
        [m]
    amplitude_deg : float
        Pitch amplitude [deg].

    Returns
    -------
    cases : dict
        Label -> model whose scenario's motion is the case's (``truth.kind =
        "unsteady_panel"``, duration one second plus one period plus one
        second, at least the scenario's).
    truth : UnsteadyTruth

    Raises
    ------
    ConfigError
        For a training motion with the case's frequency or amplitude.
    """
    base = models["unsteady"].scenario
    f = k * base.motion.speed_m_s / (np.pi * chord)
    for amp, freq in base.filter.unsteady_training:
        if np.isclose(freq, f, rtol=0.02) or np.isclose(amp, amplitude_deg):
            raise ConfigError(f"the test motion (±{amplitude_deg:g}° at {f:.4g} Hz) is not held out: a training motion is ±{amp:g}° at {freq:g} Hz")
    motion = replace(base.motion, frequency_hz=f, amplitude_deg=amplitude_deg, offset_deg=0.0,
                     duration_s=max(base.motion.duration_s, 2.0 + 1.0 / f))
    cases = {}
    for label, m in models.items():
        sc = replace(m.scenario, motion=motion, truth=replace(m.scenario.truth, kind="unsteady_panel"))
        cases[label] = replace(m, scenario=sc)
    return cases, make_truth(cases["unsteady"])


class SensorsOnly:
    """A truth read at the sensors only: its field (for Ē, not used here) is a uniform stream, not evaluated.

    The unsteady panel truth's field costs far more than its sensors; these
    studies score alpha and Q alone.

    Parameters
    ----------
    truth : UnsteadyTruth or RecordedTruth
    n_points : int
        Field points P.
    t : float, optional
        The sample time [s] of this instant (:meth:`at`).
    """

    def __init__(self, truth, n_points, t=None):
        self.truth, self.n, self.t = truth, int(n_points), t

    def at(self, t):
        """This truth at the sample time ``t`` [s]."""
        return SensorsOnly(self.truth, self.n, float(t))

    def sensor_pressure(self, speed, alpha, density):
        """The wrapped truth's sensor pressures at this instant.

        Parameters
        ----------
        speed : float
            Q [m/s].
        alpha : float
            [rad]
        density : float
            [kg/m^3]

        Returns
        -------
        numpy.ndarray, shape (N,)
            [Pa]
        """
        if hasattr(self.truth, "at"):
            return self.truth.at(self.t).sensor_pressure(speed, alpha, density)
        return self.truth.sensor_pressure(speed, alpha, density, t=self.t)

    def field(self, speed, alpha):
        """A uniform unit stream at the P field points (not the truth's field).

        Parameters
        ----------
        speed : float
            Q [m/s] (unused).
        alpha : float
            [rad] (unused).

        Returns
        -------
        u, v : numpy.ndarray, shape (P,)
            [m/s]
        """
        return np.ones(self.n), np.zeros(self.n)


def run_case(model, truth, seeds=range(10), t_min=1.0, history=0.0, keep_run=False):
    """One estimator on one unsteady truth over the noise seeds.

    Parameters
    ----------
    model : OfflineModel
        Its scenario's motion is the truth's.
    truth : UnsteadyTruth or RecordedTruth
    seeds : iterable of int
        Noise seeds.
    t_min : float
        The alpha and Q RMSE leave out samples before this time [s].
    history : float
        Seconds the robot had been rotating before t = 0 (:func:`simulate_estimation`).
    keep_run : bool
        Also return the first seed's run (for a figure).

    Returns
    -------
    dict
        Per seed ``alpha_rmse_deg``, ``amplitude_ratio``, ``phase_lag_deg``
        (positive: alpha-hat lags), ``speed_rmse_m_s``; ``run`` if asked.
    """
    m = model.scenario.motion
    out = {"alpha_rmse_deg": [], "amplitude_ratio": [], "phase_lag_deg": [], "speed_rmse_m_s": []}
    for seed in seeds:
        r = simulate_estimation(model, rotation_of(model.scenario), speed=m.speed_m_s, duration=m.duration_s,
                                sample_rate=m.sample_rate_hz, rng=np.random.default_rng(int(seed)),
                                truth=SensorsOnly(truth, model.snapshots.n_points),
                                field_times=(), history=history)
        sel = r.times >= t_min - 1e-12
        a_true, a_est = np.degrees(r.alpha_true), np.degrees(r.alpha_est)
        ft, fe = (harmonic_fit(r.times[sel], a[sel], m.frequency_hz, periods=1) for a in (a_true, a_est))
        out["alpha_rmse_deg"].append(float(np.sqrt(np.mean((a_est[sel] - a_true[sel]) ** 2))))
        out["amplitude_ratio"].append(fe["amplitude"] / ft["amplitude"])
        out["phase_lag_deg"].append(float((ft["phase_deg"] - fe["phase_deg"] + 180.0) % 360.0 - 180.0))
        out["speed_rmse_m_s"].append(float(np.sqrt(np.mean((r.speed_est[sel] - m.speed_m_s) ** 2))))
        if keep_run and "run" not in out:
            out["run"] = r
    return out


def urans_case(models, run):
    """Both estimators' models for a shipped URANS run and its recorded truth (per model: its field points).

    Parameters
    ----------
    models : dict
        From :func:`estimator_pair`.
    run : lateralline.io.urans.UransRun

    Returns
    -------
    dict
        Label -> (model with the run's motion and duration, RecordedTruth).
    """
    out = {}
    span = float(run.meta["kept_to_s"] - run.meta["kept_from_s"])
    for label, m in models.items():
        sc = m.scenario
        rm = run.meta["motion"]
        sc = replace(sc, motion=replace(sc.motion, amplitude_deg=float(rm["amplitude_deg"]), frequency_hz=float(rm["frequency_hz"]),
                                        offset_deg=float(rm.get("offset_deg", 0.0)), speed_m_s=float(run.meta["speed_m_s"]),
                                        duration_s=span))
        _check_motion(sc, run)
        out[label] = (replace(m, scenario=sc), urans_truth(run, m.layout.z, m.snapshots.points()))
    return out
