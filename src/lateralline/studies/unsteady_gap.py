"""Today's quasi-steady estimators on a viscous *unsteady* truth: a shipped URANS run of the pitching robot.

The truth is :class:`~lateralline.flow.recorded.RecordedTruth` of a run
(:func:`urans_truth`): the sensors read the run's wall pressure at their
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
from ..errors import ConfigError
from ..flow.recorded import RecordedTruth, harmonic_fit
from ..offline import build_layout, build_model
from ..scenario import Scenario
from .estimation import rotation_of, simulate_estimation
from .truth import truth_library
from .viscous_model import build_cfd_model, held_out

__all__ = ["urans_truth", "recorded_truth", "run_urans_gap", "scenario_for_run", "UNSTEADY_ROWS"]

UNSTEADY_ROWS = ("potential-trained, URANS truth", "CFD-trained quasi-steady (α = ±4° held out), URANS truth")


def urans_truth(run, sensor_z, points, max_distance=None):
    """A recorded truth from a shipped URANS run for sensors at ``sensor_z`` and field points ``points``.

    Parameters
    ----------
    run : lateralline.io.urans.UransRun
        The run.
    sensor_z : array_like of complex, shape (N,)
        Sensor positions [m] (body frame of the run).
    points : array_like of complex, shape (P,)
        Field points [m]; the run's frames are interpolated bilinearly onto
        them (NaN where a neighbour is inside the body or off the grid).
    max_distance : float, optional
        Largest sensor distance from the run's wall [m] (default 0.2 % of the chord).

    Returns
    -------
    RecordedTruth
        Study time 0 at the start of the run's kept window.
    """
    from scipy.interpolate import RegularGridInterpolator

    z = np.asarray(points, dtype=complex).ravel()
    q = np.column_stack([z.imag, z.real])
    frames = []
    for name in ("u", "v", "p"):
        a = np.asarray(getattr(run, name), dtype=float)
        if a.size == 0:
            frames.append(np.full((len(run.field_t), z.size), np.nan))
            continue
        frames.append(np.stack([RegularGridInterpolator((run.y, run.x), f, bounds_error=False, fill_value=np.nan)(q) for f in a]))
    chord = float(run.meta.get("chord_m", 0.192))
    tol = 2e-3 * chord if max_distance is None else max_distance
    return RecordedTruth(run.wall_t, run.wall_x + 1j * run.wall_y, run.wall_p, sensor_z, run.field_t, *frames,
                         t0=float(run.meta["kept_from_s"]), max_distance=tol)


def recorded_truth(sc: Scenario, model):
    """The truth of ``truth.file = "urans:<run>"``: a shipped URANS run read at the model's sensors and field points.

    Parameters
    ----------
    sc : Scenario
        Its motion must be the run's, its duration within the run's kept window.
    model : OfflineModel
        The estimator's offline model (sensors, field points).

    Returns
    -------
    RecordedTruth

    Raises
    ------
    ConfigError
        An unknown run, another motion, a longer duration, sensors off the run's wall.
    """
    from ..io.urans import read_urans_run

    name = str(sc.truth.file).split(":", 1)[1]
    run = read_urans_run(name)
    _check_motion(sc, run)
    span = float(run.meta["kept_to_s"] - run.meta["kept_from_s"])
    if sc.motion.duration_s > span + 1e-9:
        raise ConfigError(f"motion.duration_s = {sc.motion.duration_s:g} s is longer than the URANS run {name!r} ({span:g} s kept)")
    try:
        return urans_truth(run, model.layout.z, model.snapshots.points())
    except ConfigError as exc:
        raise ConfigError(f"truth.file = {sc.truth.file!r}: {exc}") from None


def _check_motion(sc, run):
    m, rm = sc.motion, run.meta["motion"]
    same = (np.isclose(m.amplitude_deg, rm["amplitude_deg"]) and np.isclose(m.frequency_hz, rm["frequency_hz"])
            and np.isclose(m.offset_deg, rm.get("offset_deg", 0.0)) and np.isclose(m.speed_m_s, run.meta["speed_m_s"]))
    if not same:
        raise ConfigError(f"the scenario's motion (±{m.amplitude_deg:g}° at {m.frequency_hz:g} Hz, offset {m.offset_deg:g}°, "
                          f"{m.speed_m_s:g} m/s) is not the URANS run's {run.name!r} (±{rm['amplitude_deg']:g}° at "
                          f"{rm['frequency_hz']:g} Hz, {run.meta['speed_m_s']:g} m/s)")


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
