"""Closed-loop angle-of-attack regulation with flow-estimation feedback (thesis ch. 5, Fig. 5.1).

Each sample: the true flow at the true ``alpha`` (closed-form potential flow)
gives the sensor pressures; noise is added; the live
:class:`~lateralline.estimation.Estimator` assimilates them (as ``track``
does) and maps the MAP coefficients to ``alpha_est``; the PID turns
``alpha_des - alpha_est`` into a torque held over the next interval while
the ODE solver advances the plant.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from ..bodies import make_body
from ..control import PIDController, RotationDynamics, check_stability
from ..errors import ConfigError
from ..estimation import Estimator, OfflineModel
from ..flow import TrueFlow
from ..offline import build_layout, build_model
from ..scenario import Scenario, check_within_library
from .estimation import check_run
from .truth import make_truth, truth_library

__all__ = ["ClosedLoopRun", "simulate_closed_loop", "ControlStudy", "build_control", "run_control_study"]


@dataclass(frozen=True, eq=False)
class ClosedLoopRun:
    """Time series of one closed-loop simulation, indexed by sample.

    Parameters
    ----------
    times : numpy.ndarray, shape (T,)
        Sample times [s].
    alpha_true : numpy.ndarray, shape (T,)
        True angle of attack at each sample [rad].
    omega : numpy.ndarray, shape (T,)
        Angular velocity [rad/s].
    alpha_est : numpy.ndarray, shape (T,)
        Angle of attack fed back (mapping of the MAP coefficients) [rad].
    speed_est : numpy.ndarray, shape (T,)
        Estimated flow speed [m/s].
    alpha_interval : numpy.ndarray, shape (T, 2)
        Credible interval of alpha under the posterior [rad].
    alpha_edges : numpy.ndarray, shape (B + 1,)
        Bins of ``alpha_density`` [rad].
    alpha_density : numpy.ndarray, shape (T, B)
        Marginal posterior density of alpha [1/rad] (Fig. 5.5).
    torque : numpy.ndarray, shape (T,)
        Control torque held from each sample to the next [N m].
    coeff_map : numpy.ndarray, shape (T, O)
        MAP POD coefficients.
    update_seconds : numpy.ndarray, shape (T,)
        Wall time of each filter step plus mapping and controller [s].
    alpha_desired : float
        Set point [rad].
    speed : float
        True flow speed [m/s].
    speed_interval : numpy.ndarray, shape (T, 2) or None
        Credible interval of the flow speed [m/s].
    """

    times: np.ndarray
    alpha_true: np.ndarray
    omega: np.ndarray
    alpha_est: np.ndarray
    speed_est: np.ndarray
    alpha_interval: np.ndarray
    alpha_edges: np.ndarray
    alpha_density: np.ndarray
    torque: np.ndarray
    coeff_map: np.ndarray
    update_seconds: np.ndarray
    alpha_desired: float
    speed: float
    speed_interval: np.ndarray | None = None

    def max_abs_error_after(self, t_min):
        """Largest ``|alpha_true - alpha_desired|`` [rad] over samples with ``t >= t_min`` (None if none)."""
        sel = self.times >= t_min - 1e-12
        if not sel.any():
            return None
        return float(np.abs(self.alpha_true[sel] - self.alpha_desired).max())

    def settling_time(self, band):
        """First time [s] after which ``|alpha_true - alpha_desired|`` stays within ``band`` [rad] (None if never)."""
        outside = np.nonzero(np.abs(self.alpha_true - self.alpha_desired) > band)[0]
        if outside.size == 0:
            return float(self.times[0])
        last = outside[-1]
        return float(self.times[last + 1]) if last + 1 < self.times.size else None


def simulate_closed_loop(model: OfflineModel, dynamics: RotationDynamics, controller: PIDController, *, speed, alpha0,
                         alpha_desired=0.0, duration, rng: np.random.Generator, progress=None, truth=None):
    """Simulate the regulation loop of Fig. 5.1.

    Parameters
    ----------
    model : OfflineModel
        From :func:`~lateralline.offline.build_model`: its body gives the
        true flow (closed form at the true alpha), its noise the readings'
        noise; the live :class:`~lateralline.estimation.Estimator` on it
        estimates alpha.
    dynamics : RotationDynamics
        The plant.
    controller : PIDController
        Its ``dt`` is the sample interval; reset first.
    speed : float
        Flow speed Q [m/s].
    alpha0 : float
        Initial angle of attack [rad] (at rest).
    alpha_desired : float
        Set point [rad].
    duration : float
        [s]; samples at ``0, dt, ..., duration``.
    rng : numpy.random.Generator
        Source of the sensor noise.
    progress : callable, optional
        ``progress(k, n)`` after each sample.
    truth : TrueFlow or ViscousTruth, optional
        What the sensors read: ``sensor_pressure(Q, alpha, rho)``; default
        the closed-form flow past ``model.body``.

    Returns
    -------
    ClosedLoopRun

    Raises
    ------
    ConfigError
        If the speed or duration is invalid or the gains destabilise the loop.
    """
    check_run(speed, duration)
    check_stability(dynamics, controller, speed)
    dt = controller.dt
    density = model.scenario.fluid.density_kg_m3
    times = np.arange(int(np.floor(duration / dt + 1e-9)) + 1) * dt
    t_n = times.size
    if truth is None:
        truth = TrueFlow(model.body, np.zeros(0, dtype=complex), model.layout.theta, model.circulation)
    estimator = Estimator(model)
    o = model.n_modes
    out = {
        "alpha_true": np.empty(t_n), "omega": np.empty(t_n), "alpha_est": np.empty(t_n), "speed_est": np.empty(t_n),
        "alpha_interval": np.empty((t_n, 2)), "speed_interval": np.empty((t_n, 2)),
        "alpha_density": np.empty((t_n, model.alpha_edges.size - 1)),
        "torque": np.empty(t_n), "coeff_map": np.empty((t_n, o)), "update_seconds": np.empty(t_n),
    }
    controller.reset()
    state = np.array([float(alpha0), 0.0])
    previous = None
    for k, t in enumerate(times):
        p = model.noise.sample(truth.sensor_pressure(speed, state[0], density), rng)
        # an integrating gyro: the mean turn rate since the last sample (used by filter.motion = "rotation")
        turn = 0.0 if previous is None else (state[0] - previous) / dt
        previous = state[0]
        est = estimator.update(t, p, control=turn)
        tic = time.perf_counter()
        torque = controller.step(alpha_desired - est.alpha)
        out["update_seconds"][k] = est.latency_s + time.perf_counter() - tic
        out["alpha_true"][k], out["omega"][k] = state
        out["alpha_est"][k], out["speed_est"][k] = est.alpha, est.speed
        out["alpha_interval"][k], out["speed_interval"][k] = est.alpha_interval, est.speed_interval
        out["alpha_density"][k] = est.alpha_density
        out["torque"][k] = torque
        out["coeff_map"][k] = est.coefficients
        if k + 1 < t_n:
            state = dynamics.advance(state, torque, speed, dt)
        if progress is not None:
            progress(k + 1, t_n)
    return ClosedLoopRun(
        times=times, alpha_edges=model.alpha_edges, alpha_desired=float(alpha_desired), speed=float(speed), **out
    )


@dataclass(frozen=True, eq=False)
class ControlStudy:
    """A closed-loop regulation run and the objects it used.

    Parameters
    ----------
    scenario : Scenario
    run : ClosedLoopRun
    dynamics : RotationDynamics
    controller : PIDController
    pole_radius : float
        Largest closed-loop pole magnitude with perfect feedback.
    model : OfflineModel
        The offline stage (body, sensors, POD, filter settings, mapping).
    """

    scenario: Scenario
    run: ClosedLoopRun
    dynamics: RotationDynamics
    controller: PIDController
    pole_radius: float
    model: OfflineModel

    def summary(self):
        """What ``lateralline control --json`` prints: the run's time series and verdict, JSON-ready.

        Returns
        -------
        dict
            The settings (scenario, formulation, gains, inertia), ``times_s``, ``alpha_true_deg``, ``alpha_est_deg``,
            ``alpha_interval_deg``, ``speed_est``, ``torque_n_m``,
            ``max_abs_alpha_error_after_deg``, ``settling_time_s``,
            ``within_tolerance``, ``pole_radius``, ``update_ms`` and the settings used.
        """
        sc, run, c = self.scenario, self.run, self.scenario.control
        worst = run.max_abs_error_after(c.settle_after_s)
        return {
            "scenario": sc.name, "formulation": sc.pod.formulation, "n_modes": sc.pod.n_modes, "mapping": sc.mapping.kind,
            "inertia_kg_m2": c.inertia_kg_m2, "gains": {"kp": c.kp, "ki": c.ki, "kd": c.kd}, "pole_radius": self.pole_radius,
            "times_s": run.times.tolist(), "alpha_true_deg": np.degrees(run.alpha_true).tolist(),
            "alpha_est_deg": np.degrees(run.alpha_est).tolist(), "alpha_interval_deg": np.degrees(run.alpha_interval).tolist(),
            "speed_est": run.speed_est.tolist(), "torque_n_m": run.torque.tolist(),
            "max_abs_alpha_error_after_deg": None if worst is None else float(np.degrees(worst)),
            "settle_after_s": c.settle_after_s, "settling_time_s": run.settling_time(np.radians(c.tolerance_deg)),
            "tolerance_deg": c.tolerance_deg,
            "within_tolerance": bool(worst is not None and np.degrees(worst) <= c.tolerance_deg),
            "update_ms": float(np.median(run.update_seconds) * 1e3), "seed": sc.run.seed,
        }


def build_control(sc: Scenario):
    """Plant and controller of the scenario, checked for closed-loop stability.

    Parameters
    ----------
    sc : Scenario
        Uses the ``control`` section, ``motion.sample_rate_hz`` [Hz] and
        ``motion.speed_m_s`` [m/s].

    Returns
    -------
    dynamics : RotationDynamics
    controller : PIDController
    pole_radius : float
        Largest pole magnitude of the sampled loop (below 1).

    Raises
    ------
    ConfigError
        For a non-positive inertia or sample rate, or gains that make the
        sampled loop unstable.
    """
    c = sc.control
    if not sc.motion.sample_rate_hz > 0:
        raise ConfigError(f"motion.sample_rate_hz must be positive, got {sc.motion.sample_rate_hz!r}")
    dynamics = RotationDynamics(c.inertia_kg_m2, c.moment_coeff, c.damping)
    limit = c.torque_limit_n_m if c.torque_limit_n_m > 0 else np.inf
    controller = PIDController(c.kp, c.ki, c.kd, dt=1.0 / sc.motion.sample_rate_hz, torque_limit=limit)
    return dynamics, controller, check_stability(dynamics, controller, sc.motion.speed_m_s)


def run_control_study(sc: Scenario, progress=None, model: OfflineModel | None = None) -> ControlStudy:
    """Offline stage, then the closed loop of Fig. 5.1 from ``control.alpha0_deg``.

    Parameters
    ----------
    sc : Scenario
        All settings (``control`` for the loop, ``motion.speed_m_s`` and
        ``motion.sample_rate_hz`` for the flow and the sampling, ``run.seed``
        for the sensor noise).
    progress : callable, optional
        ``progress(k, n)`` after each sample.
    model : OfflineModel, optional
        An offline model of this scenario already built (reused); default:
        :func:`~lateralline.offline.build_model`.

    Returns
    -------
    ControlStudy

    Raises
    ------
    ConfigError
        For invalid settings, unstable gains, or angles outside the library.

    Examples
    --------
    >>> import numpy as np
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41"])   # coarse: seconds
    >>> study = ll.run_control_study(sc)   # from 5 deg to 0 deg, 20 s
    >>> print(f"max |alpha| after 7 s: {np.degrees(study.run.max_abs_error_after(7.0)):.2f} deg")
    max |alpha| after 7 s: 0.15 deg
    """
    c = sc.control
    if sc.truth.kind == "unsteady_panel":
        raise ConfigError("truth.kind = 'unsteady_panel' needs a prescribed motion (the estimate study's); "
                          "in the closed loop the controller sets alpha(t): use truth.kind = 'steady'")
    ranges = [(sc.motion.speed_m_s, getattr(c, name), getattr(c, name), f"control.{name}") for name in ("alpha0_deg", "alpha_desired_deg")]
    for r in ranges:
        check_within_library(sc, *r)
    lo, hi = min(c.alpha0_deg, c.alpha_desired_deg), max(c.alpha0_deg, c.alpha_desired_deg)
    ranges.append((sc.motion.speed_m_s, lo, hi, "the closed loop (from control.alpha0_deg to alpha_desired_deg)"))
    dynamics, controller, radius = build_control(sc)
    lib = truth_library(sc, ranges, layout=build_layout(sc, make_body(sc.body)))
    model = build_model(sc) if model is None else model
    run = simulate_closed_loop(
        model, dynamics, controller, speed=sc.motion.speed_m_s, alpha0=np.radians(c.alpha0_deg),
        alpha_desired=np.radians(c.alpha_desired_deg), duration=c.duration_s, rng=np.random.default_rng(sc.run.seed),
        progress=progress, truth=None if lib is None else make_truth(model, lib),
    )
    return ControlStudy(scenario=model.scenario, run=run, dynamics=dynamics, controller=controller, pole_radius=radius, model=model)
