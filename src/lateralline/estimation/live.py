"""The per-sample assimilation step: one pressure sample in, the flow estimate out.

:class:`Estimator` is the one implementation of "difference, predict,
update, summarise, map, judge" that every front end uses: the chapter-4
study (:func:`lateralline.studies.run_estimation_study`), the closed loop
(:func:`lateralline.studies.run_control_study`) and live tracking
(``lateralline track``).  It is built from an offline model
(:class:`lateralline.offline.OfflineModel`, built by
:func:`lateralline.build_model` or read by :func:`lateralline.load_model`;
any object with the attributes of :class:`LiveModel` will do).  Each call of
:meth:`Estimator.update` takes the time and the N gauge pressures of one
sample, forms the pairwise differences, runs the filter's ``predict(dt)``
(none before the first sample) and ``update``, pushes the posterior through
the mapping and returns an :class:`Estimate`.

Health flag of an estimate, in order of precedence:

``"no-data"``
    Fewer than two sensors reported: the estimate is the prediction alone.
``"reset:gap"``
    The time since the previous sample exceeded ``health.max_gap_s``
    (default 10 s): the filter was reset to its prior instead of letting the
    random walk diffuse over the gap (the old posterior says nothing after
    it), and the tests' windows were emptied.
``"outside-envelope"``
    The MAP node lies on the edge of the filter grid (the flow is probably
    outside the library's (Q, alpha) range), or no node of the grid explains
    the readings: the smallest chi-square of the whitened residual over the
    grid exceeds the level that noise alone reaches with probability
    :data:`MISFIT_PROBABILITY` (wrong noise level, a faulty sensor, a flow the
    model does not describe).
``"fault:<i>,<j>..."``
    Those sensors (1-based) were found faulty by the tests of
    :class:`~lateralline.estimation.health.SensorHealth` (stuck, a window of
    readings inconsistent with the others, or a spike in this sample; the
    kinds are in :attr:`Estimate.faults`) and, with ``health.exclude``, left
    out of the update.
``"inconsistent"``
    The readings of the last ``health.window_s`` disagree with one another
    beyond noise, but no single sensor can be blamed (too few redundant
    sensors to isolate it): treat the estimate with suspicion.
``"missing:<i>,<j>..."``
    Those sensors (1-based, the column numbers of ``p1 ... pN``) gave no
    reading (NaN); the others were used.
``"ok"``
    Otherwise.

Times are data too: a time that is not finite, not after the previous one,
or beyond :data:`MAX_TIME_S` in magnitude (nanosecond or millisecond
timestamps) is refused with a :class:`~lateralline.errors.StreamError`.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, replace
from typing import Protocol

import numpy as np
from scipy.special import chdtri

from ..errors import ModelFileError, StreamError
from ..scenario.sections import HealthSection
from .health import SensorHealth

__all__ = ["MISFIT_PROBABILITY", "MAX_TIME_S", "Estimate", "Estimator", "LiveModel"]

#: false-alarm probability per sample of the misfit test of the health flag
MISFIT_PROBABILITY = 1e-6
#: largest sample time accepted [s] (about 3000 years: larger values are milli-, micro- or nanoseconds)
MAX_TIME_S = 1e11


@dataclass(frozen=True, eq=False)
class Estimate:
    """The flow estimate after one pressure sample.

    Parameters
    ----------
    time : float
        Sample time [s].
    coefficients : numpy.ndarray, shape (O,)
        MAP POD coefficients (sub-grid refined), as the batch study's ``coeff_map``.
    coefficients_mean : numpy.ndarray, shape (O,)
        Posterior mean of the coefficients.
    coefficients_cov : numpy.ndarray, shape (O, O)
        Posterior covariance of the coefficients.
    alpha : float
        Angle of attack of the MAP coefficients through the mapping [rad]
        (the batch study's ``alpha_est``).
    alpha_median : float
        Posterior median of alpha [rad].
    alpha_interval : numpy.ndarray, shape (2,)
        Equal-tailed credible interval of alpha [rad].
    speed : float
        Flow speed of the MAP coefficients [m/s].
    speed_median : float
        Posterior median of the speed [m/s].
    speed_interval : numpy.ndarray, shape (2,)
        Credible interval of the speed [m/s].
    credibility : float
        Probability inside the intervals.
    health : str
        ``"ok"``, ``"missing:<i>,..."``, ``"inconsistent"``, ``"fault:<i>,..."``,
        ``"outside-envelope"``, ``"reset:gap"`` or ``"no-data"`` (see the
        module docstring).
    missing : tuple of int
        0-based indices of the sensors without a reading.
    misfit : float
        Smallest chi-square of the whitened residual over the grid nodes
        (NaN without data); about ``dof`` when the model explains the readings.
    dof : int
        Independent pressure differences used (N - 1 of the reporting
        sensors for the exact likelihood).
    on_edge : bool
        The MAP node lies on the boundary of the filter grid.
    latency_s : float
        Wall time of this update [s].
    filter_seconds : float
        Wall time of the filter's predict and update alone [s].
    alpha_density : numpy.ndarray, shape (B,)
        Marginal posterior density of alpha on the model's bins [1/rad].
    faults : dict of int to str
        0-based sensor -> ``"stuck"``, ``"inconsistent"`` or ``"spike"``.
    excluded : tuple of int
        0-based sensors left out of this update because they were found faulty.
    reset : bool
        The filter was reset to its prior before this sample (a time gap).
    """

    time: float
    coefficients: np.ndarray
    coefficients_mean: np.ndarray
    coefficients_cov: np.ndarray
    alpha: float
    alpha_median: float
    alpha_interval: np.ndarray
    speed: float
    speed_median: float
    speed_interval: np.ndarray
    credibility: float
    health: str
    missing: tuple
    misfit: float
    dof: int
    on_edge: bool
    latency_s: float
    filter_seconds: float = float("nan")
    alpha_density: np.ndarray | None = None
    faults: dict | None = None
    excluded: tuple = ()
    reset: bool = False

    def to_dict(self):
        """JSON-ready summary (angles in degrees, as ``lateralline track`` prints it).

        Returns
        -------
        dict
            ``t_s``, ``coefficients``, ``coefficients_mean``, ``alpha_deg``,
            ``alpha_median_deg``, ``alpha_interval_deg``, ``speed_m_s``,
            ``speed_median_m_s``, ``speed_interval_m_s``, ``credibility``,
            ``health``, ``faults`` (1-based sensor -> kind), ``misfit``,
            ``dof``, ``latency_ms``.
        """
        return {
            "t_s": self.time,
            "coefficients": self.coefficients.tolist(),
            "coefficients_mean": self.coefficients_mean.tolist(),
            "alpha_deg": float(np.degrees(self.alpha)),
            "alpha_median_deg": float(np.degrees(self.alpha_median)),
            "alpha_interval_deg": np.degrees(self.alpha_interval).tolist(),
            "speed_m_s": self.speed,
            "speed_median_m_s": self.speed_median,
            "speed_interval_m_s": self.speed_interval.tolist(),
            "credibility": self.credibility,
            "health": self.health,
            "faults": {str(k + 1): v for k, v in sorted((self.faults or {}).items())},
            "misfit": None if np.isnan(self.misfit) else self.misfit,
            "dof": self.dof,
            "latency_ms": self.latency_s * 1e3,
        }


class LiveModel(Protocol):
    """What :class:`Estimator` needs of an offline model.

    Attributes
    ----------
    scenario : lateralline.scenario.Scenario
        Its ``name`` appears in error messages.
    layout : lateralline.sensors.SensorLayout
        The N sensors, in the order of the pressures.
    measurement : lateralline.sensors.MeasurementModel
        Turns the N readings into the filter's outputs.
    mapping : lateralline.estimation.Mapping
        Coefficients -> (alpha, Q).
    """

    def make_filter(self):
        """A fresh filter with its prior."""

    def make_parameters(self, filt):
        """The (alpha, Q) summariser of ``filt``'s posterior points (:class:`~lateralline.estimation.ParameterPosterior`)."""


class Estimator:
    """Recursive flow estimation from one robot's offline model, sample by sample.

    Parameters
    ----------
    model : LiveModel
        An :class:`~lateralline.offline.OfflineModel` (from
        :func:`lateralline.build_model` or :func:`lateralline.load_model`).
    source : str
        Where the model comes from, for error messages.

    Attributes
    ----------
    model : LiveModel
    filter : Filter
        The filter (its prior at the start).
    parameters : ParameterPosterior
        The (alpha, Q) summariser of the filter's posterior.
    """

    def __init__(self, model: LiveModel, source="the model"):
        self.model = model
        self.source = source
        self.filter = model.make_filter()
        # the filter's own measurement model: an unsteady one keeps the gyro's input state (lateralline.sensors.unsteady)
        self.measurement = getattr(self.filter, "model", None) or model.measurement
        self.parameters = model.make_parameters(self.filter)
        self.settings = getattr(model.scenario, "health", None) or HealthSection()  # stand-in models may have no health section
        self.health = SensorHealth(model.measurement, self.settings, model.layout.n_sensors)
        self.reset()

    @property
    def n_sensors(self):
        """Number of pressures N expected per sample."""
        return self.model.layout.n_sensors
    def reset(self):
        """Forget all samples: uniform prior, no previous time, empty health windows."""
        self.filter.reset()
        self.health.reset()
        getattr(self.measurement, "reset", lambda: None)()
        self._t_prev = None

    def observe(self, pressures):
        """The measurement's outputs of one sample (the pairwise differences), NaN where a sensor is missing.

        Parameters
        ----------
        pressures : array_like, shape (N,)
            Gauge pressures [Pa]; NaN (or another non-finite value) is a missing reading.

        Returns
        -------
        numpy.ndarray, shape (K,)
            ``model.measurement.observe(pressures)``: ``p_i - p_j`` for the
            pairs of :func:`~lateralline.sensors.pair_indices` [Pa].

        Raises
        ------
        ModelFileError
            If the number of pressures is not the model's number of sensors.
        """
        p = np.asarray(pressures, dtype=float).ravel()
        if p.size != self.n_sensors:
            raise ModelFileError(
                f"{self.source} (scenario {self.model.scenario.name!r}) has {self.n_sensors} sensors, "
                f"got {p.size} pressures: is it the model of this robot?"
            )
        return self.measurement.observe(p)

    def update(self, t, pressures, control=None) -> Estimate:
        """Assimilate one sample.

        Parameters
        ----------
        t : float
            Sample time [s], later than the previous sample's.
        pressures : array_like, shape (N,)
            Gauge pressures of the N sensors [Pa], in the model's sensor
            order; NaN marks a missing reading (its pairs are dropped).
        control : float, optional
            The known input of the filter's transition model over the
            interval since the previous sample: for ``filter.motion =
            "rotation"`` the robot's mean turn rate, the rate of change of
            the angle of attack it causes [rad/s] (an integrated gyro, or the
            commanded rotation); ignored by the random walk.  With
            ``filter.model = "unsteady"`` it is also the body rate of the
            unsteady measurement model (its motion pressure and wake lag
            states); None there means a robot that does not turn.

        Returns
        -------
        Estimate

        Raises
        ------
        StreamError
            If ``t`` is not finite or not after the previous sample's time.
        ModelFileError
            If the number of pressures is not the model's number of sensors.
        """
        tic = time.perf_counter()
        try:
            t = float(t)
        except (TypeError, ValueError):
            raise StreamError(f"sample time must be a number of seconds, got {t!r}") from None
        if not np.isfinite(t):
            raise StreamError(f"sample time must be a finite number of seconds, got {t!r}")
        if abs(t) > MAX_TIME_S:
            raise StreamError(f"sample time {t!r} s is beyond {MAX_TIME_S:g} s: times must be in seconds "
                              "(divide nanosecond, microsecond or millisecond timestamps)")
        if self._t_prev is not None and not t > self._t_prev:
            raise StreamError(f"sample time {t!r} s is not after the previous sample's {self._t_prev!r} s")
        readings = np.asarray(pressures, dtype=float).ravel()
        self.observe(readings)  # checks the number of readings
        filt = self.filter
        tic_filter = time.perf_counter()
        gap = self._t_prev is not None and t - self._t_prev > self.settings.max_gap_s
        advance = getattr(self.measurement, "advance", None)  # an unsteady model's body rate and wake lag states
        if gap:
            filt.reset()
            self.health.reset()
            getattr(self.measurement, "reset", lambda: None)()
        elif self._t_prev is not None:
            filt.predict(t - self._t_prev, control)
            if advance is not None:
                advance(t - self._t_prev, control)
        self._t_prev = t
        prior = filt.posterior_points()  # after the prediction: the prior of this sample
        motion = getattr(self.measurement, "offset_", 0.0)  # the body-motion pressure an unsteady model predicts [Pa]
        verdict = self.health.assess(t, readings - motion, prior.points, prior.weights)
        used = readings.copy()
        used[list(verdict.exclude)] = np.nan
        est = filt.update(self.observe(used))
        filter_seconds = time.perf_counter() - tic_filter
        summary = self.parameters.summarise(filt.posterior_points())
        alpha, speed = self.model.mapping.predict(est.map)
        shift = getattr(self.measurement, "alpha_shift_", 0.0)  # an unsteady model's state is the effective flow's
        if shift:
            alpha = alpha - shift
            summary = replace(summary, alpha_median=summary.alpha_median - shift, alpha_interval=summary.alpha_interval - shift)
        missing = tuple(int(i) for i in np.flatnonzero(~np.isfinite(readings)))
        misfit, dof, on_edge = est.misfit, est.dof, est.on_boundary
        if dof == 0:
            health = "no-data"
        elif gap:
            health = "reset:gap"
        elif on_edge or misfit > chdtri(dof, MISFIT_PROBABILITY):
            health = "outside-envelope"
        elif verdict.faults:
            health = "fault:" + ",".join(str(i + 1) for i in sorted(verdict.faults))
        elif verdict.inconsistent:
            health = "inconsistent"
        elif missing:
            health = "missing:" + ",".join(str(i + 1) for i in missing)
        else:
            health = "ok"
        return Estimate(
            time=t, coefficients=est.map, coefficients_mean=est.mean, coefficients_cov=est.cov,
            alpha=float(alpha), alpha_median=summary.alpha_median, alpha_interval=summary.alpha_interval,
            speed=float(speed), speed_median=summary.speed_median, speed_interval=summary.speed_interval,
            credibility=self.parameters.credibility, health=health, missing=missing, misfit=misfit, dof=dof,
            on_edge=on_edge, latency_s=time.perf_counter() - tic, filter_seconds=filter_seconds,
            alpha_density=summary.alpha_density, faults=verdict.faults, excluded=verdict.exclude, reset=bool(gap),
        )
