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
``"model-mismatch"``
    The parity residuals (the part of the readings no flow of the model can
    produce) of the last ``health.mismatch_window_s`` exceed their
    chi-square level: the model does not describe these readings; the
    credible intervals are widened by the residual excess
    (``health.on_mismatch``; :mod:`~lateralline.estimation.adequacy`).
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
from dataclasses import replace
from typing import Protocol

import numpy as np
from scipy.special import chdtri

from ..errors import ModelFileError, StreamError
from ..scenario.sections import HealthSection
from .adequacy import ModelAdequacy
from .estimate import Estimate, Health
from .health import SensorHealth

__all__ = ["MISFIT_PROBABILITY", "MAX_TIME_S", "Health", "Estimate", "Estimator", "LiveModel"]

#: false-alarm probability per sample of the misfit test of the health flag
MISFIT_PROBABILITY = 1e-6
#: largest sample time accepted [s] (about 3000 years: larger values are milli-, micro- or nanoseconds)
MAX_TIME_S = 1e11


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

    Examples
    --------
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41", "field.ny=21"])  # coarse: under a second
    >>> est = ll.Estimator(ll.build_model(sc))
    >>> e = est.update(0.0, [-43.2, -8.2, 41.7, 19.1])   # time [s], the four gauge pressures [Pa]
    >>> e
    Estimate(t=0 s, health='ok', alpha=2.90 deg [2.23, 4.16], speed=0.303 m/s [0.258, 0.335], 95% intervals, 2 coefficients)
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
        self.adequacy = ModelAdequacy(model.measurement, self.settings, model.layout.n_sensors)
        self._named = set()  # sensors the fault ratios named, left out while named (with health.exclude)
        self._prepare()
        self.reset()

    def _prepare(self):
        """The set-up the first update would otherwise do lazily, done now (the first sample costs what the others do).

        One update of a zero reading runs on a copy of the filter (every lazy
        table -- the mapping of the filter's nodes for the (alpha, Q)
        summaries, the health tests' predictions and whiteners -- is built,
        and the code paths are warm); the filter itself is untouched, and
        :meth:`reset` afterwards empties the health windows.
        """
        import copy

        real = self.filter
        self.filter, self._t_prev = copy.deepcopy(real), None
        try:
            self.update(0.0, np.zeros(self.n_sensors))
        finally:
            self.filter = real
            self._t_prev = None
        prior = real.posterior_points()  # the tables keyed by the filter's own points
        self.parameters.summarise(prior)
        self.health.assess(0.0, np.zeros(self.n_sensors), prior.points, prior.weights)

    @property
    def n_sensors(self):
        """Number of pressures N expected per sample."""
        return self.model.layout.n_sensors
    def reset(self):
        """Forget all samples: uniform prior, no previous time, empty health windows."""
        self.filter.reset()
        self.health.reset()
        self.adequacy.reset()
        self._named = set()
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
            A calibrated model's tare (``model.calibration``) is subtracted.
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
        calibration = getattr(self.model, "calibration", None)
        if calibration is not None:
            readings = calibration.apply(readings)  # the tare of `lateralline calibrate`
        filt = self.filter
        tic_filter = time.perf_counter()
        gap = self._t_prev is not None and t - self._t_prev > self.settings.max_gap_s
        advance = getattr(self.measurement, "advance", None)  # an unsteady model's body rate and wake lag states
        if gap:
            filt.reset()
            self.health.reset()
            self.adequacy.reset()
            self._named = set()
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
        if self.settings.exclude:
            used[sorted(self._named)] = np.nan
        if np.isfinite(used).sum() < 2:
            used = readings.copy()  # never exclude down to no data
            used[list(verdict.exclude)] = np.nan
        est = filt.update(self.observe(used))
        filter_seconds = time.perf_counter() - tic_filter
        summary = self.parameters.summarise(filt.posterior_points())
        alpha, speed = self.model.mapping.predict(est.map)
        shift = getattr(self.measurement, "alpha_shift_", 0.0)  # an unsteady model's state is the effective flow's
        if shift:
            alpha = alpha - shift
            summary = replace(summary, alpha_median=summary.alpha_median - shift, alpha_interval=summary.alpha_interval - shift)
        verdict, fit = self._adequacy(t, readings, used, est.map, verdict, float(alpha), control)
        summary = _widened(summary, fit, self.settings.on_mismatch)
        missing = tuple(int(i) for i in np.flatnonzero(~np.isfinite(readings)))
        misfit, dof, on_edge = est.misfit, est.dof, est.on_boundary
        if dof == 0:
            status = Health.NO_DATA
        elif gap:
            status = Health.RESET
        elif on_edge or misfit > chdtri(dof, MISFIT_PROBABILITY):
            status = Health.OUTSIDE_ENVELOPE
        elif verdict.faults:
            status = Health.FAULT
        elif verdict.inconsistent or fit.suspect:
            status = Health.INCONSISTENT
        elif fit.mismatch:
            status = Health.MODEL_MISMATCH
        elif missing:
            status = Health.MISSING
        else:
            status = Health.OK
        return Estimate(
            time=t, coefficients=est.map, coefficients_mean=est.mean, coefficients_cov=est.cov,
            alpha=float(alpha), alpha_median=summary.alpha_median, alpha_interval=summary.alpha_interval,
            speed=float(speed), speed_median=summary.speed_median, speed_interval=summary.speed_interval,
            credibility=self.parameters.credibility, status=status, missing=missing, misfit=misfit, dof=dof,
            on_edge=on_edge, latency_s=time.perf_counter() - tic, filter_seconds=filter_seconds,
            alpha_density=summary.alpha_density, faults=verdict.faults, excluded=verdict.exclude, reset=bool(gap),
            inflation=fit.inflation,
        )

    def _adequacy(self, t, readings, used, coefficients, verdict, alpha, rate):
        """The model-adequacy and fault-memory tests after the update; the sensors they name join the verdict."""
        stuck = [s for s, kind in verdict.faults.items() if kind == "stuck"]
        tested = readings.copy()
        tested[stuck] = np.nan
        fit = self.model_adequacy(t, tested, used, coefficients, alpha, rate)
        self._named = set(fit.faults)
        if not fit.faults:
            return verdict, fit
        faults = {**fit.faults, **verdict.faults}
        exclude = tuple(sorted(set(verdict.exclude) | set(fit.faults))) if self.settings.exclude else verdict.exclude
        return replace(verdict, faults=faults, exclude=exclude, inconsistent=False), fit

    def model_adequacy(self, t, readings, used, coefficients, alpha=float("nan"), rate=None):
        """The :class:`~lateralline.estimation.adequacy.ModelAdequacy` test of one update (a hook for other front ends).

        Parameters
        ----------
        t : float
            Sample time [s].
        readings, used : numpy.ndarray, shape (N,)
            The sample's readings (stuck sensors NaN) and those the update used [Pa].
        coefficients : numpy.ndarray, shape (O,)
            MAP coefficients after the update.
        alpha : float
            Their angle of attack [rad].
        rate : float, optional
            The known rate of change of alpha (the ``control`` of :meth:`update`) [rad/s].

        Returns
        -------
        Adequacy
        """
        return self.adequacy.assess(t, readings, used, coefficients, alpha, rate)


def _widened(summary, fit, mode):
    """The credible intervals widened about the median by ``fit.inflation`` and to the gyro's angle (or withheld) on a model mismatch."""
    if not fit.mismatch or mode == "flag":
        return summary
    if mode == "withhold":
        nan = np.full(2, np.nan)
        return replace(summary, alpha_interval=nan, speed_interval=nan.copy())
    k = fit.inflation
    a = summary.alpha_median + k * (summary.alpha_interval - summary.alpha_median)
    if np.isfinite(fit.alpha_gyro):  # hold the gyro's angle too, with the interval's width
        half = 0.5 * (a[1] - a[0])
        a = np.array([min(a[0], fit.alpha_gyro - half), max(a[1], fit.alpha_gyro + half)])
    return replace(summary, alpha_interval=a, speed_interval=summary.speed_median + k * (summary.speed_interval - summary.speed_median))
