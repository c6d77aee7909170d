"""The simulation study of the thesis' chapter 4: a robot rotating in a uniform flow.

The *true* flow at each instant is the closed-form potential flow at the true
``(Q, alpha(t))`` (not the POD model); the sensors sample its Bernoulli
pressure with noise; the filter estimates the POD coefficients; the estimated
field is the POD reconstruction of the MAP coefficients; Ē(t) compares the
two speed fields over the fluid points (eq. 3.1).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .errors import ConfigError
from .geometry import ConformalBody
from .pod import POD, percent_error
from .potential import WATER_DENSITY, basis_fields, combine_basis, gauge_pressure, surface_complex_velocity
from .sensors import NoiseModel, SensorLayout, difference_matrix
from .snapshots import SnapshotSet

__all__ = ["SinusoidalMotion", "EstimationRun", "simulate_estimation"]


@dataclass(frozen=True)
class SinusoidalMotion:
    """Angle of attack ``alpha(t) = offset + amplitude * sin(2 pi f t)``.

    Parameters
    ----------
    amplitude : float
        [rad]
    frequency : float
        [Hz]
    offset : float
        [rad]
    """

    amplitude: float
    frequency: float
    offset: float = 0.0

    def __post_init__(self):
        if not np.isfinite(self.amplitude) or not np.isfinite(self.frequency) or self.frequency < 0:
            raise ConfigError(f"motion needs a finite amplitude and a non-negative frequency, got {self}")

    def alpha(self, t):
        """Angle of attack [rad] at times ``t`` [s]."""
        return self.offset + self.amplitude * np.sin(2.0 * np.pi * self.frequency * np.asarray(t, dtype=float))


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
        Wall time of each predict + update [s].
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


class TrueFlow:
    """Closed-form flow at the field points and sensors, for any ``(Q, alpha)``.

    Parameters
    ----------
    body : ConformalBody
    points : numpy.ndarray of complex, shape (P,)
    sensor_theta : numpy.ndarray, shape (N,)
    circulation : float
        [m^2/s], for a body without trailing edge.
    """

    def __init__(self, body: ConformalBody, points, sensor_theta, circulation=0.0):
        self.body = body
        self.circulation = circulation
        self._field = basis_fields(body, points)
        self._theta = np.asarray(sensor_theta, dtype=float)

    def field(self, speed, alpha):
        """Velocity ``(u, v)`` at the field points, each shape (P,) [m/s]."""
        w = combine_basis(self._field, speed, alpha, self.circulation)
        return w.real, -w.imag

    def sensor_pressure(self, speed, alpha, density=WATER_DENSITY):
        """Gauge pressure at the sensors, shape (N,) [Pa]."""
        w = surface_complex_velocity(self.body, self._theta, speed, alpha, self.circulation)
        return gauge_pressure(np.abs(w), speed, density)


def simulate_estimation(
    body: ConformalBody,
    snapshots: SnapshotSet,
    pod: POD,
    layout: SensorLayout,
    true_noise: NoiseModel,
    estimator,
    motion: SinusoidalMotion,
    *,
    speed,
    duration,
    sample_rate,
    rng: np.random.Generator,
    circulation=0.0,
    density=WATER_DENSITY,
    progress=None,
    mapping=None,
    parameters=None,
):
    """Run the chapter-4 estimation study.

    Parameters
    ----------
    body : ConformalBody
    snapshots : SnapshotSet
        Supplies the field points on which Ē is evaluated.
    pod : POD
        Fitted POD model.
    layout : SensorLayout
    true_noise : NoiseModel
        Noise added to the simulated sensor readings.
    estimator : GridBayesFilter
        A filter with ``predict(dt)`` and ``update(z)``; it is reset first.
    motion : SinusoidalMotion
    speed : float
        Free-stream speed [m/s].
    duration : float
        [s]; samples at ``0, 1/fs, ..., duration``.
    sample_rate : float
        [Hz]
    rng : numpy.random.Generator
    circulation : float
    density : float
    progress : callable, optional
        Called as ``progress(k, n)`` after each sample.
    mapping : object, optional
        ``predict(coefficients) -> (alpha, speed)``; fills ``alpha_est`` and ``speed_est``.
    parameters : ParameterPosterior, optional
        Built on the estimator's nodes; fills the intervals and the density.

    Returns
    -------
    EstimationRun
    """
    if not speed > 0:
        raise ConfigError(f"flow speed must be positive, got {speed!r} m/s")
    if not sample_rate > 0:
        raise ConfigError(f"sample rate must be positive, got {sample_rate!r} Hz")
    if not duration >= 0:
        raise ConfigError(f"duration must be non-negative, got {duration!r} s")
    n_modes = estimator.model.n_modes
    dt = 1.0 / sample_rate
    times = np.arange(int(np.floor(duration * sample_rate + 1e-9)) + 1) * dt
    alpha = motion.alpha(times)
    flow = TrueFlow(body, snapshots.points(), layout.theta, circulation)
    bmat = difference_matrix(layout.n_sensors)
    t_n = times.size
    out = {
        "pressures": np.empty((t_n, layout.n_sensors)),
        "measurements": np.empty((t_n, layout.n_pairs)),
        "coeff_true": np.empty((t_n, n_modes)),
        "coeff_map": np.empty((t_n, n_modes)),
        "coeff_mean": np.empty((t_n, n_modes)),
        "coeff_cov": np.empty((t_n, n_modes, n_modes)),
        "ebar": np.empty(t_n),
        "ebar_projection": np.empty(t_n),
        "update_seconds": np.empty(t_n),
    }
    if parameters is not None:
        out["alpha_interval"] = np.empty((t_n, 2))
        out["speed_interval"] = np.empty((t_n, 2))
        out["alpha_density"] = np.empty((t_n, parameters.alpha_edges.size - 1))
    estimator.reset()
    for k, (t, a) in enumerate(zip(times, alpha)):
        p = true_noise.sample(flow.sensor_pressure(speed, a, density), rng)
        z = bmat @ p
        tic = time.perf_counter()
        if k > 0:
            estimator.predict(dt)
        est = estimator.update(z)
        out["update_seconds"][k] = time.perf_counter() - tic
        u, v = flow.field(speed, a)
        true_speed = np.hypot(u, v)
        c_true = pod.transform(pod.field_vectors(u, v), n_modes)
        out["pressures"][k] = p
        out["measurements"][k] = z
        out["coeff_true"][k] = c_true
        out["coeff_map"][k] = est.map
        out["coeff_mean"][k] = est.mean
        out["coeff_cov"][k] = est.cov
        out["ebar"][k] = percent_error(true_speed, pod.reconstruct_speed(est.map))
        out["ebar_projection"][k] = percent_error(true_speed, pod.reconstruct_speed(c_true))
        if parameters is not None:
            summary = parameters.summarise(estimator.posterior_)
            out["alpha_interval"][k] = summary.alpha_interval
            out["speed_interval"][k] = summary.speed_interval
            out["alpha_density"][k] = summary.alpha_density
        if progress is not None:
            progress(k + 1, t_n)
    if mapping is not None:
        out["alpha_est"], out["speed_est"] = mapping.predict(out["coeff_map"])
    if parameters is not None:
        out["alpha_edges"] = parameters.alpha_edges
    return EstimationRun(times=times, alpha_true=alpha, speed_true=np.full(t_n, float(speed)), **out)
