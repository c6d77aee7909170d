"""The simulation study of the thesis' chapter 4: a robot rotating in a uniform flow.

The *true* flow at each instant is the closed-form potential flow at the true
``(Q, alpha(t))`` (not the POD model); the sensors sample its Bernoulli
pressure with noise; the live :class:`~lateralline.estimation.Estimator`
assimilates each sample exactly as ``lateralline track`` does; the estimated
field is the POD reconstruction of the MAP coefficients; Ē(t) compares the
two speed fields over the fluid points (eq. 3.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import make_body
from ..errors import ConfigError
from ..estimation import Estimator, OfflineModel
from ..flow import SinusoidalRotation
from ..offline import build_layout, build_model
from ..pod import percent_error
from ..scenario import Scenario, check_within_library
from .truth import make_truth, recorded_truth, truth_library

__all__ = ["FIELD_TIMES_S", "EstimationRun", "check_run", "simulate_estimation", "EstimationStudy", "rotation_of", "motion_range",
           "run_estimation_study"]

#: Instants at which the whole field is kept for the figures: the thesis' Table 4.1 times [s].
FIELD_TIMES_S = (0.0, 1.25, 2.5, 3.75, 5.0)


@dataclass(frozen=True, eq=False)
class EstimationRun:
    """Result of one estimation simulation; arrays are indexed by sample.

    Parameters
    ----------
    times : numpy.ndarray, shape (T,)
        [s]
    alpha_true : numpy.ndarray, shape (T,)
        [rad]
    speed_true : numpy.ndarray, shape (T,)
        [m/s]
    pressures : numpy.ndarray, shape (T, N)
        Noisy gauge pressures read by the sensors [Pa].
    measurements : numpy.ndarray, shape (T, K)
        Pairwise differences fed to the filter [Pa].
    coeff_true : numpy.ndarray, shape (T, O)
        Projection of the true field on the modes (the best the model can do).
    coeff_map, coeff_mean : numpy.ndarray, shape (T, O)
    coeff_cov : numpy.ndarray, shape (T, O, O)
    ebar : numpy.ndarray, shape (T,)
        Ē between estimated (MAP) and true speed fields [%].
    ebar_projection : numpy.ndarray, shape (T,)
        Ē of the true field's own projection (the model-reduction floor) [%].
    update_seconds : numpy.ndarray, shape (T,)
        Wall time of each filter predict + update [s].
    frame_index : numpy.ndarray of int, shape (F,)
        Samples at which the whole speed field was kept (for Figs. 4.2 / 4.3).
    speed_true_frames, speed_est_frames : numpy.ndarray, shape (F, P)
        True and estimated (POD reconstruction of the MAP) local speed at the
        fluid points at those samples [m/s].
    alpha_est, speed_est : numpy.ndarray, shape (T,) or None
        The mapping of the MAP coefficients [rad], [m/s] (None without a mapping).
    alpha_interval, speed_interval : numpy.ndarray, shape (T, 2) or None
        Credible intervals under the posterior [rad], [m/s].
    alpha_edges : numpy.ndarray, shape (B + 1,) or None
        Bins of ``alpha_density`` [rad].
    alpha_density : numpy.ndarray, shape (T, B) or None
        Marginal posterior density of alpha [1/rad].
    """

    times: np.ndarray
    alpha_true: np.ndarray
    speed_true: np.ndarray
    pressures: np.ndarray
    measurements: np.ndarray
    coeff_true: np.ndarray
    coeff_map: np.ndarray
    coeff_mean: np.ndarray
    coeff_cov: np.ndarray
    ebar: np.ndarray
    ebar_projection: np.ndarray
    update_seconds: np.ndarray
    frame_index: np.ndarray
    speed_true_frames: np.ndarray
    speed_est_frames: np.ndarray
    alpha_est: np.ndarray | None = None
    speed_est: np.ndarray | None = None
    alpha_interval: np.ndarray | None = None
    speed_interval: np.ndarray | None = None
    alpha_edges: np.ndarray | None = None
    alpha_density: np.ndarray | None = None

    def alpha_rmse(self, t_min=1.0):
        """RMS error of ``alpha_est`` [rad] over samples with ``t >= t_min`` (None without a mapping or samples)."""
        if self.alpha_est is None:
            return None
        sel = self.times >= t_min - 1e-12
        if not sel.any():
            return None
        return float(np.sqrt(np.mean((self.alpha_est[sel] - self.alpha_true[sel]) ** 2)))

    def median_ebar(self, t_min=1.0):
        """Median Ē [%] over samples with ``t >= t_min``, or None if there are none."""
        sel = self.ebar[self.times >= t_min - 1e-12]
        return float(np.median(sel)) if sel.size else None


def check_run(speed, duration, sample_rate=None):
    """Refuse the settings of a simulated run that no run can have (every ``simulate_*`` checks them first).

    Parameters
    ----------
    speed : float
        Flow speed [m/s]; must be positive.
    duration : float
        Length of the run [s]; must be non-negative.
    sample_rate : float, optional
        Sample rate [Hz]; must be positive (not checked if None).

    Raises
    ------
    ConfigError
        Naming the first invalid value (speed, sample rate, duration).
    """
    if not speed > 0:
        raise ConfigError(f"flow speed must be positive, got {speed!r} m/s")
    if sample_rate is not None and not sample_rate > 0:
        raise ConfigError(f"sample rate must be positive, got {sample_rate!r} Hz")
    if not duration >= 0:
        raise ConfigError(f"duration must be non-negative, got {duration!r} s")


def simulate_estimation(model: OfflineModel, rotation: SinusoidalRotation, *, speed, duration, sample_rate,
                        rng: np.random.Generator, progress=None, field_times=FIELD_TIMES_S, truth=None, history=0.0):
    """Run the chapter-4 estimation study on an offline model.

    Parameters
    ----------
    model : OfflineModel
        From :func:`~lateralline.offline.build_model` (with its body, library
        and POD): the truth is the closed-form flow past ``model.body``, Ē is
        evaluated on the library's fluid points, and ``model.noise`` is both
        the noise added to the readings and the noise the filter assumes.
    rotation : SinusoidalRotation
        The robot's angle of attack over time.
    speed : float
        Free-stream speed [m/s].
    duration : float
        [s]; samples at ``0, 1/fs, ..., duration``.
    sample_rate : float
        [Hz]
    rng : numpy.random.Generator
        Source of the sensor noise.
    progress : callable, optional
        Called as ``progress(k, n)`` after each sample.
    field_times : sequence of float
        Instants [s] at which the whole true and estimated speed fields are
        kept (matched to the nearest sample; later ones are skipped).
    truth : TrueFlow or ViscousTruth or RecordedTruth, optional
        What the sensors and the field really are: ``field(Q, alpha)`` at
        the library's fluid points, ``sensor_pressure(Q, alpha, rho)`` at the
        sensors (and ``pressure_field`` for a joint POD); a truth with
        ``at(t)`` (a recorded unsteady run) is asked at each sample time.
        Default: the closed-form flow past ``model.body``.
    history : float
        The robot has been rotating along ``rotation`` for this long before
        t = 0 [s] (a recorded run's window starts after its start-up): an
        unsteady measurement model (``filter.model = "unsteady"``) is
        advanced over that rate history first, as its gyro would have been.

    Returns
    -------
    EstimationRun

    Raises
    ------
    ConfigError
        If the speed or sample rate is not positive or the duration negative.
    """
    check_run(speed, duration, sample_rate)
    pod, layout = model.pod, model.layout
    n_modes = model.n_modes
    density = model.scenario.fluid.density_kg_m3
    times = np.arange(int(np.floor(duration * sample_rate + 1e-9)) + 1) * (1.0 / sample_rate)
    alpha = rotation.alpha(times)
    truth = make_truth(model) if truth is None else truth
    joint = pod.formulation == "joint"
    estimator = Estimator(model)
    advance = getattr(estimator.measurement, "advance", None)
    if advance is not None and history > 0:  # the gyro's record before the study's window (from rest at -history)
        past = rotation.alpha(np.arange(-int(round(history * sample_rate)), 1) / sample_rate)
        for da in np.diff(past):
            advance(1.0 / sample_rate, da * sample_rate)
    t_n = times.size
    frames = np.unique([int(np.argmin(np.abs(times - t))) for t in field_times if t <= times[-1] + 1e-9])
    n_bins = model.alpha_edges.size - 1
    out = {
        "pressures": np.empty((t_n, layout.n_sensors)), "measurements": np.empty((t_n, layout.n_pairs)),
        "coeff_true": np.empty((t_n, n_modes)), "coeff_map": np.empty((t_n, n_modes)), "coeff_mean": np.empty((t_n, n_modes)),
        "coeff_cov": np.empty((t_n, n_modes, n_modes)), "ebar": np.empty(t_n), "ebar_projection": np.empty(t_n),
        "update_seconds": np.empty(t_n), "alpha_est": np.empty(t_n), "speed_est": np.empty(t_n),
        "alpha_interval": np.empty((t_n, 2)), "speed_interval": np.empty((t_n, 2)), "alpha_density": np.empty((t_n, n_bins)),
        "speed_true_frames": np.empty((frames.size, model.snapshots.n_points)),
        "speed_est_frames": np.empty((frames.size, model.snapshots.n_points)),
    }
    recorded = truth
    # an unsteady panel truth wants the time; a recorded run is sampled by time through its ``at``
    at = (lambda t: {"t": t}) if getattr(recorded, "time_dependent", False) and not hasattr(recorded, "at") else (lambda t: {})
    for k, (t, a) in enumerate(zip(times, alpha)):
        truth = recorded.at(t) if hasattr(recorded, "at") else recorded  # a recorded unsteady run is sampled by time
        p = model.noise.sample(truth.sensor_pressure(speed, a, density, **at(t)), rng)
        # the robot knows its own rotation (the commanded motion): the mean turn rate since the last sample
        turn = (a - alpha[k - 1]) / (t - times[k - 1]) if k else 0.0
        est = estimator.update(t, p, control=turn)
        u, v = truth.field(speed, a, **at(t))
        true_speed = np.hypot(u, v)
        est_speed = pod.reconstruct_speed(est.coefficients)
        c_true = pod.transform(np.nan_to_num(pod.field_vectors(u, v, truth.pressure_field(speed, a, density, **at(t)) if joint else None)), n_modes)
        out["pressures"][k] = p
        out["measurements"][k] = estimator.observe(p)
        out["coeff_true"][k] = c_true
        out["coeff_map"][k], out["coeff_mean"][k], out["coeff_cov"][k] = est.coefficients, est.coefficients_mean, est.coefficients_cov
        out["ebar"][k] = percent_error(true_speed, est_speed)
        out["ebar_projection"][k] = percent_error(true_speed, pod.reconstruct_speed(c_true))
        out["update_seconds"][k] = est.filter_seconds
        out["alpha_est"][k], out["speed_est"][k] = est.alpha, est.speed
        out["alpha_interval"][k], out["speed_interval"][k] = est.alpha_interval, est.speed_interval
        out["alpha_density"][k] = est.alpha_density
        if k in frames:
            f = int(np.searchsorted(frames, k))
            out["speed_true_frames"][f], out["speed_est_frames"][f] = true_speed, est_speed
        if progress is not None:
            progress(k + 1, t_n)
    return EstimationRun(
        times=times, alpha_true=alpha, speed_true=np.full(t_n, float(speed)), frame_index=frames,
        alpha_edges=model.alpha_edges, **out,
    )


@dataclass(frozen=True, eq=False)
class EstimationStudy:
    """The chapter-4 estimation study and the offline model it used.

    Parameters
    ----------
    scenario : Scenario
        The settings of the study.
    run : EstimationRun
        Time series of the simulated rotation (true and estimated
        coefficients, Ē, pressures, alpha and Q).
    model : OfflineModel
        The offline stage: body, sensors, library (Ē is evaluated on its
        fluid points), POD, filter settings and mapping.
    """

    scenario: Scenario
    run: EstimationRun
    model: OfflineModel

    def summary(self):
        """The study as a JSON-ready dict (what ``lateralline estimate --json`` prints).

        Returns
        -------
        dict
            ``times_s``, ``alpha_true_deg``, ``alpha_est_deg``,
            ``alpha_interval_deg``, ``speed_est``, ``ebar_percent``,
            ``median_ebar_after_1s_percent``, ``alpha_rmse_after_1s_deg``,
            ``update_ms`` (median filter update) and the settings used.
        """
        sc, run = self.scenario, self.run
        rmse = run.alpha_rmse(1.0)
        return {
            "scenario": sc.name, "formulation": sc.pod.formulation, "n_modes": sc.pod.n_modes,
            "times_s": run.times.tolist(), "alpha_true_deg": np.degrees(run.alpha_true).tolist(),
            "ebar_percent": run.ebar.tolist(), "ebar_projection_percent": run.ebar_projection.tolist(),
            "coeff_map": run.coeff_map.tolist(), "coeff_true": run.coeff_true.tolist(),
            "median_ebar_after_1s_percent": run.median_ebar(1.0), "update_ms": float(np.median(run.update_seconds) * 1e3),
            "sensor_xy_m": [[float(z.real), float(z.imag)] for z in self.model.layout.z], "seed": sc.run.seed,
            "mapping": sc.mapping.kind, "alpha_est_deg": np.degrees(run.alpha_est).tolist(),
            "alpha_interval_deg": np.degrees(run.alpha_interval).tolist(), "speed_est": run.speed_est.tolist(),
            "speed_interval_m_s": run.speed_interval.tolist(),
            "alpha_rmse_after_1s_deg": None if rmse is None else float(np.degrees(rmse)),
        }


def rotation_of(sc: Scenario) -> SinusoidalRotation:
    """The chapter-4 rotation of a scenario's ``motion`` section, checked against the library's range.

    Parameters
    ----------
    sc : Scenario
        Uses ``motion`` (speed [m/s], amplitude and offset [deg], frequency
        [Hz], duration [s], sample rate [Hz]) and the ``library`` range.

    Returns
    -------
    SinusoidalRotation

    Raises
    ------
    ConfigError
        If the speed or sample rate is not positive, the duration negative,
        or the motion leaves the library's (Q, alpha) range.
    """
    m = sc.motion
    for name, value in (("speed_m_s", m.speed_m_s), ("sample_rate_hz", m.sample_rate_hz)):
        if not value > 0:
            raise ConfigError(f"motion.{name} must be positive, got {value!r}")
    if not m.duration_s >= 0:
        raise ConfigError(f"motion.duration_s must be non-negative, got {m.duration_s!r}")
    check_within_library(sc, *motion_range(sc))
    return SinusoidalRotation(np.radians(m.amplitude_deg), m.frequency_hz, np.radians(m.offset_deg))


def motion_range(sc: Scenario):
    """The (Q [m/s], lowest alpha [deg], highest alpha [deg], "the motion") of a scenario's chapter-4 rotation."""
    m = sc.motion
    return m.speed_m_s, m.offset_deg - abs(m.amplitude_deg), m.offset_deg + abs(m.amplitude_deg), "the motion"


def run_estimation_study(sc: Scenario, progress=None, model: OfflineModel | None = None) -> EstimationStudy:
    """Offline stage, then the simulated rotation with the filter in the loop.

    Parameters
    ----------
    sc : Scenario
        All settings; the ``motion`` section gives the rotation and the
        sampling, and ``run.seed`` seeds the sensor noise.
    progress : callable, optional
        Called as ``progress(k, n)`` after each of the n samples.
    model : OfflineModel, optional
        An offline model of this scenario already built (reused, e.g. by the
        placement study); default: :func:`~lateralline.offline.build_model`.

    Returns
    -------
    EstimationStudy

    Raises
    ------
    ConfigError
        If the motion speed or sample rate is not positive, the duration is
        negative, the motion leaves the library, or another setting is invalid.

    Examples
    --------
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["motion.duration_s=1", "mapping.kind='interpolation'", "field.nx=41"])   # coarse: seconds
    >>> study = ll.run_estimation_study(sc)
    >>> print(study.run.times.size, "samples at 20 Hz; median error of the field after 0.5 s", f"{study.run.median_ebar(0.5):.1f} %")
    21 samples at 20 Hz; median error of the field after 0.5 s 0.9 %
    """
    rotation = rotation_of(sc)
    if str(sc.truth.file).startswith("urans:"):  # a shipped URANS run of the robot's motion (lateralline.io.urans)
        model = build_model(sc) if model is None else model
        truth = recorded_truth(model.scenario, model)
    else:
        lib = truth_library(sc, [motion_range(sc)], layout=model.layout if model is not None else build_layout(sc, make_body(sc.body)))
        model = build_model(sc) if model is None else model
        truth = make_truth(model, lib)
    m = model.scenario.motion
    run = simulate_estimation(
        model, rotation, speed=m.speed_m_s, duration=m.duration_s, sample_rate=m.sample_rate_hz,
        rng=np.random.default_rng(model.scenario.run.seed), progress=progress, truth=truth,
    )
    return EstimationStudy(scenario=model.scenario, run=run, model=model)
