"""Closed-loop angle-of-attack regulation with flow-estimation feedback (thesis ch. 5, Fig. 5.1).

Each sample: the true flow at the true ``alpha`` (closed-form potential flow)
gives the sensor pressures; noise is added; the filter assimilates the
pairwise differences; the mapping turns the MAP coefficients into
``alpha_est``; the PID turns ``alpha_des - alpha_est`` into a torque held
over the next interval while the ODE solver advances the plant.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .control import PIDController, RotationDynamics, check_stability
from .errors import ConfigError
from .estimation.parameters import ParameterPosterior
from .potential import WATER_DENSITY
from .sensors import NoiseModel, SensorLayout, difference_matrix
from .study import TrueFlow

__all__ = ["ClosedLoopRun", "simulate_closed_loop"]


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


def simulate_closed_loop(
    body,
    layout: SensorLayout,
    true_noise: NoiseModel,
    estimator,
    mapping,
    parameters: ParameterPosterior,
    dynamics: RotationDynamics,
    controller: PIDController,
    *,
    speed,
    alpha0,
    alpha_desired=0.0,
    duration,
    rng: np.random.Generator,
    circulation=0.0,
    density=WATER_DENSITY,
    progress=None,
):
    """Simulate the regulation loop of Fig. 5.1.

    Parameters
    ----------
    body : ConformalBody
        Gives the true flow (closed form at the true alpha).
    layout : SensorLayout
    true_noise : NoiseModel
        Noise on the simulated readings [Pa].
    estimator : GridBayesFilter
        Reset first; ``predict(dt)`` / ``update(z)`` each sample.
    mapping : object
        ``predict(coefficients) -> (alpha, speed)``.
    parameters : ParameterPosterior
        Built on the estimator's nodes with the same mapping.
    dynamics : RotationDynamics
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
    circulation : float
        [m^2/s] for a body without a trailing edge.
    density : float
        [kg/m^3]
    progress : callable, optional
        ``progress(k, n)`` after each sample.

    Returns
    -------
    ClosedLoopRun

    Raises
    ------
    ConfigError
        If the speed or duration is invalid or the gains destabilise the loop.
    """
    if not speed > 0:
        raise ConfigError(f"flow speed must be positive, got {speed!r} m/s")
    if not duration >= 0:
        raise ConfigError(f"duration must be non-negative, got {duration!r} s")
    check_stability(dynamics, controller, speed)
    dt = controller.dt
    times = np.arange(int(np.floor(duration / dt + 1e-9)) + 1) * dt
    t_n = times.size
    flow = TrueFlow(body, np.zeros(0, dtype=complex), layout.theta, circulation)
    bmat = difference_matrix(layout.n_sensors)
    o = estimator.model.n_modes
    out = {
        "alpha_true": np.empty(t_n), "omega": np.empty(t_n), "alpha_est": np.empty(t_n), "speed_est": np.empty(t_n),
        "alpha_interval": np.empty((t_n, 2)), "speed_interval": np.empty((t_n, 2)), "alpha_density": np.empty((t_n, parameters.alpha_edges.size - 1)),
        "torque": np.empty(t_n), "coeff_map": np.empty((t_n, o)), "update_seconds": np.empty(t_n),
    }
    estimator.reset()
    controller.reset()
    state = np.array([float(alpha0), 0.0])
    for k in range(t_n):
        p = true_noise.sample(flow.sensor_pressure(speed, state[0], density), rng)
        tic = time.perf_counter()
        if k > 0:
            estimator.predict(dt)
        est = estimator.update(bmat @ p)
        a_est, q_est = mapping.predict(est.map)
        torque = controller.step(alpha_desired - float(a_est))
        out["update_seconds"][k] = time.perf_counter() - tic
        summary = parameters.summarise(estimator.posterior_)
        out["alpha_true"][k], out["omega"][k] = state
        out["alpha_est"][k], out["speed_est"][k] = float(a_est), float(q_est)
        out["alpha_interval"][k] = summary.alpha_interval
        out["speed_interval"][k] = summary.speed_interval
        out["alpha_density"][k] = summary.alpha_density
        out["torque"][k] = torque
        out["coeff_map"][k] = est.map
        if k + 1 < t_n:
            state = dynamics.advance(state, torque, speed, dt)
        if progress is not None:
            progress(k + 1, t_n)
    return ClosedLoopRun(
        times=times, alpha_edges=parameters.alpha_edges, alpha_desired=float(alpha_desired), speed=float(speed), **out
    )
