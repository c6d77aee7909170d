"""Fault injection: the chapter-4 rotation read by sensors that fail, and what the live estimator makes of it.

:func:`inject_fault` corrupts one sensor's readings in one of five ways
(:data:`FAULTS`); :func:`run_fault_trial` feeds the readings to the live
:class:`~lateralline.estimation.Estimator` (as ``lateralline track`` would)
with the scenario's health settings or others, and measures what the
reliability table of ``docs/reliability.md`` reports: detection and
isolation of the faulty sensor, false alarms, time to detect, the alpha and
Q errors, and the coverage of the credible intervals.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..errors import ConfigError
from ..estimation import Estimator, OfflineModel
from ..flow import SinusoidalRotation, TrueFlow

__all__ = ["FAULTS", "inject_fault", "FaultTrial", "clean_readings", "gyro_rates", "viscous_readings", "run_fault_trial"]

#: The fault kinds and what ``magnitude`` means for each.
FAULTS = {
    "dropout": "fraction of the samples without a reading (NaN), from the onset",
    "offset": "constant error added to the reading [Pa]",
    "drift": "error growing linearly from the onset [Pa/s]",
    "stuck": "the reading freezes at its value at the onset (magnitude unused)",
    "spikes": "errors of this size [Pa], random sign, on 5 % of the samples after the onset",
}


def inject_fault(times, readings, kind, sensor, magnitude, onset_s, rng: np.random.Generator):
    """One sensor's readings corrupted from ``onset_s`` on.

    Parameters
    ----------
    times : numpy.ndarray, shape (T,)
        Sample times [s].
    readings : numpy.ndarray, shape (T, N)
        Noisy gauge pressures [Pa].
    kind : str
        A key of :data:`FAULTS`.
    sensor : int
        0-based sensor.
    magnitude : float
        As :data:`FAULTS` describes.
    onset_s : float
        Time the fault starts [s].
    rng : numpy.random.Generator
        Draws the dropout and spike samples.

    Returns
    -------
    numpy.ndarray, shape (T, N)
        A corrupted copy.

    Raises
    ------
    ConfigError
        For an unknown kind.
    """
    p = np.array(readings, dtype=float)
    on = times >= onset_s - 1e-12
    k0 = int(np.argmax(on)) if on.any() else p.shape[0]
    if kind == "dropout":
        p[on & (rng.random(times.size) < magnitude), sensor] = np.nan
    elif kind == "offset":
        p[on, sensor] += magnitude
    elif kind == "drift":
        p[on, sensor] += magnitude * (times[on] - onset_s)
    elif kind == "stuck":
        p[on, sensor] = p[k0, sensor] if k0 < p.shape[0] else np.nan
    elif kind == "spikes":
        hit = on & (rng.random(times.size) < 0.05)
        p[hit, sensor] += magnitude * rng.choice([-1.0, 1.0], size=int(hit.sum()))
    else:
        raise ConfigError(f"fault kind must be one of {', '.join(FAULTS)}, got {kind!r}")
    return p


def clean_readings(model: OfflineModel, rng: np.random.Generator, duration_s=None):
    """Times, true alpha and noisy readings of the scenario's rotation (the chapter-4 motion).

    Parameters
    ----------
    model : OfflineModel
        With its body (from :func:`~lateralline.offline.build_model`).
    rng : numpy.random.Generator
        Sensor noise.
    duration_s : float, optional
        Replaces ``motion.duration_s``.

    Returns
    -------
    times : numpy.ndarray, shape (T,)
        [s]
    alpha : numpy.ndarray, shape (T,)
        True angle of attack [rad].
    readings : numpy.ndarray, shape (T, N)
        Noisy gauge pressures [Pa].
    """
    m = model.scenario.motion
    duration = m.duration_s if duration_s is None else duration_s
    times = np.arange(int(np.floor(duration * m.sample_rate_hz + 1e-9)) + 1) / m.sample_rate_hz
    alpha = SinusoidalRotation(np.radians(m.amplitude_deg), m.frequency_hz, np.radians(m.offset_deg)).alpha(times)
    truth = TrueFlow(model.body, np.zeros(1, complex), model.layout.theta, model.circulation)
    clean = np.array([truth.sensor_pressure(m.speed_m_s, a, model.scenario.fluid.density_kg_m3) for a in alpha])
    return times, alpha, model.noise.sample(clean, rng)


def gyro_rates(times, alpha):
    """What a gyro tells the estimator: the mean rate of change of alpha over the interval before each sample.

    Parameters
    ----------
    times, alpha : numpy.ndarray, shape (T,)
        Sample times [s] and the true angle [rad].

    Returns
    -------
    numpy.ndarray, shape (T,)
        [rad/s] (0 for the first sample).
    """
    return np.r_[0.0, np.diff(alpha) / np.diff(times)]


def viscous_readings(model: OfflineModel, times, alpha, rng: np.random.Generator, library="library:joukowski_viscous"):
    """Noisy readings of the rotation in viscous flow (a shipped CFD library), at the model's sensors.

    Parameters
    ----------
    model : OfflineModel
        Its sensors, noise, speed (``motion.speed_m_s``) and density.
    times, alpha : numpy.ndarray, shape (T,)
        Sample times [s] and angles [rad] (within the library's range).
    rng : numpy.random.Generator
        Sensor noise.
    library : str
        A ``truth.file`` value.

    Returns
    -------
    numpy.ndarray, shape (T, N)
        Gauge pressures [Pa].
    """
    from ..flow import ViscousTruth, wall_projection
    from ..io.viscous import library_path, read_truth_library

    lib = read_truth_library(library_path(library))
    theta, _ = wall_projection(lib.probe_z, lib.probe_theta, model.layout.z)
    truth = ViscousTruth(lib, theta)
    q = model.scenario.motion.speed_m_s
    return model.noise.sample(np.array([truth.sensor_pressure(q, a) for a in alpha]), rng)


@dataclass(frozen=True)
class FaultTrial:
    """What the live estimator made of one corrupted recording.

    Parameters
    ----------
    flagged : numpy.ndarray of bool, shape (T,)
        The health was not ``"ok"`` (any fault, inconsistency or missing reading).
    named : numpy.ndarray of bool, shape (T,)
        The health named the faulty sensor (``fault:`` or ``missing:`` with it).
    first_detection_s : float
        First time after the onset the health was not ``"ok"``, minus the onset [s] (NaN: never).
    alpha_rmse_deg, speed_rmse : float
        RMS errors of the MAP mapping over ``t >= start_s`` [deg], [m/s].
    coverage : float
        Fraction of samples (``t >= start_s``) whose alpha interval holds the true alpha.
    health : list of str
        The health of every sample.
    """

    flagged: np.ndarray
    named: np.ndarray
    first_detection_s: float
    alpha_rmse_deg: float
    speed_rmse: float
    coverage: float
    health: list


def run_fault_trial(model: OfflineModel, times, alpha, readings, sensor=None, onset_s=0.0, rates=None, start_s=1.0, **health):
    """Feed readings to the live estimator and score its health flags and estimates.

    Parameters
    ----------
    model : OfflineModel
        The offline model.
    times, alpha : numpy.ndarray, shape (T,)
        Sample times [s] and the true alpha [rad].
    readings : numpy.ndarray, shape (T, N)
        Gauge pressures [Pa] (corrupted or clean).
    sensor : int, optional
        The faulty sensor (0-based; None for clean data).
    onset_s : float
        When the fault started [s].
    rates : numpy.ndarray, shape (T,), optional
        The gyro: the rate of change of alpha over the interval before each
        sample [rad/s] (the ``control`` of the update; the adequacy test
        compares the estimated angle with it).  None: no gyro.
    start_s : float
        Errors and coverage are scored over ``t >= start_s`` [s].
    **health
        Settings of the ``health`` section to use instead of the model's
        (``exclude=False``, ``residuals="student-t"``...).

    Returns
    -------
    FaultTrial
    """
    sc = model.scenario
    live = replace(model, scenario=replace(sc, health=replace(sc.health, **health)))
    est = Estimator(live)
    rates = [None] * len(times) if rates is None else rates
    rows = [est.update(t, p, control=r) for t, p, r in zip(times, readings, rates)]
    speed = sc.motion.speed_m_s
    label = None if sensor is None else str(sensor + 1)
    flagged = np.array([r.health != "ok" for r in rows])
    named = np.array([label is not None and r.health.split(":")[0] in ("fault", "missing") and label in r.health.split(":")[1].split(",")
                      for r in rows])
    after = times >= onset_s - 1e-12
    hit = np.flatnonzero(flagged & after)
    first = float(times[hit[0]] - onset_s) if hit.size else float("nan")
    sel = times >= start_s - 1e-12
    a = np.array([r.alpha for r in rows])
    q = np.array([r.speed for r in rows])
    lo, hi = np.array([r.alpha_interval for r in rows]).T
    return FaultTrial(
        flagged=flagged, named=named, first_detection_s=first,
        alpha_rmse_deg=float(np.degrees(np.sqrt(np.mean((a - alpha)[sel] ** 2)))),
        speed_rmse=float(np.sqrt(np.mean((q - speed)[sel] ** 2))),
        coverage=float(np.mean(((alpha >= lo) & (alpha <= hi))[sel])), health=[r.health for r in rows],
    )
