"""Sensor health: per-sensor residual tests, fault isolation and exclusion, and the robust likelihood.

:class:`SensorHealth` is called by the live
:class:`~lateralline.estimation.Estimator` once per sample, after the
filter's prediction and before its update.  It judges each sensor by two
tests (docs/reliability.md measures them):

*Leave-one-sensor-out consistency.*  With the filter's prior over its
hypotheses (grid nodes) as ``L = -2 log prior``, the statistic of sensor
``s`` is ``Delta_s = min(chi2_all + L) - min(chi2_without_s + L)``, where
``chi2`` is the Mahalanobis norm of the whitened residual of the pressure
differences with and without the pairs of ``s``.  Dropping the pairs of one
sensor removes one independent difference, so for healthy sensors
``Delta_s`` is about chi-square with one degree of freedom; an offset,
drift or spike of ``s`` inflates ``Delta_s`` above the others'.  Over the
last ``health.window_s`` seconds the sum of ``Delta_s`` (each sample's term
clipped at the one-sample threshold, so that one spike alone does not
condemn a sensor) is compared with the chi-square level of false-alarm
probability ``health.false_alarm``; a sensor whose sum exceeds it and the
other sensors' sums by the same one-sample threshold (a likelihood ratio
between "s is faulty" and "the next one is") is *faulty*.  A single sample
with ``Delta_s`` above the one-sample level and isolated the same way is a
*spike*.  A sum above the level that no sensor can be blamed for alone
marks the sample *inconsistent* (for instance with four sensors and two
modes, where one redundant difference detects a fault but cannot always
isolate it).

*Stuck readings.*  ``health.stuck_samples`` identical readings in a row:
noise of the sensor's own standard deviation makes that impossible.

A faulty, stuck or spiking sensor is left out of the update (its reading
treated as missing) when ``health.exclude`` is true, and taken back once its
window is consistent again (or its readings move).  The health flag of the
estimate names it (:mod:`lateralline.estimation.live`).

The robust likelihood is a small object the grid filter applies to the
squared norm of its whitened residuals: :class:`GaussianResiduals` (the
default, the thesis' likelihood) or :class:`StudentTResiduals`, whose heavy
tails keep one bad sample from dragging the posterior away.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.special import chdtri

from ..errors import ConfigError

__all__ = ["GaussianResiduals", "StudentTResiduals", "residuals_of", "Assessment", "SensorHealth"]


class _Residuals:
    """A likelihood of whitened residuals by their squared norms (what a filter's update weighs its hypotheses with).

    A subclass implements ``_loglik(chi2, dof)``.
    """

    def loglik(self, chi2, dof):
        """Log-likelihood per hypothesis (up to a constant).

        Parameters
        ----------
        chi2 : numpy.ndarray, shape (G,)
            Squared norm of the whitened residual per hypothesis.
        dof : int
            Its number of components R.

        Returns
        -------
        numpy.ndarray, shape (G,)
        """
        return self._loglik(chi2, dof)


@dataclass(frozen=True)
class GaussianResiduals(_Residuals):
    """Gaussian likelihood of whitened residuals: ``log L = -chi2 / 2`` (eq. 2.10)."""

    def _loglik(self, chi2, dof):
        return -0.5 * chi2


@dataclass(frozen=True)
class StudentTResiduals(_Residuals):
    """Multivariate Student-t likelihood of whitened residuals: ``log L = -(nu + R)/2 log(1 + chi2 / nu)``.

    Parameters
    ----------
    dof : float
        Degrees of freedom ``nu`` (small: heavy tails; large: Gaussian).
    """

    dof: float = 4.0

    def __post_init__(self):
        if not (np.isfinite(self.dof) and self.dof > 0):
            raise ConfigError(f"health.student_dof must be a positive number, got {self.dof!r}")

    def _loglik(self, chi2, dof):
        return -0.5 * (self.dof + dof) * np.log1p(chi2 / self.dof)


def residuals_of(section):
    """The likelihood of a scenario's ``health`` section (``residuals``, ``student_dof``).

    Parameters
    ----------
    section : lateralline.scenario.sections.HealthSection
        The settings.

    Returns
    -------
    GaussianResiduals or StudentTResiduals
    """
    return StudentTResiduals(section.student_dof) if section.residuals == "student-t" else GaussianResiduals()


@dataclass(frozen=True)
class Assessment:
    """What the health tests found in one sample.

    Parameters
    ----------
    exclude : tuple of int
        0-based sensors to leave out of this update.
    faults : dict of int to str
        0-based sensor -> ``"stuck"``, ``"inconsistent"`` (its window failed)
        or ``"spike"`` (this sample).
    inconsistent : bool
        The window fails but no single sensor is to blame.
    statistic : numpy.ndarray, shape (N,)
        ``Delta_s`` of this sample (NaN where not computed).
    """

    exclude: tuple = ()
    faults: dict = field(default_factory=dict)
    inconsistent: bool = False
    statistic: np.ndarray | None = None


class SensorHealth:
    """Per-sensor tests over a sliding window, and which sensors to leave out.

    Parameters
    ----------
    measurement : MeasurementModel
        Predicts the outputs of hypotheses and whitens their residuals.
    settings : lateralline.scenario.sections.HealthSection
        ``detect``, ``exclude``, ``window_s``, ``false_alarm``, ``stuck_samples``.
    n_sensors : int
        Readings per sample N.
    """

    #: hypotheses whose prior is this far (in -2 log) below the best one are left out of the minima
    PRIOR_SPAN = 60.0

    def __init__(self, measurement, settings, n_sensors):
        self.measurement = measurement
        self._n = int(n_sensors)
        self.settings = settings
        self.level_one = float(chdtri(1, settings.false_alarm))
        self._pred = None
        self._nodes_id = None
        self._white = {}
        self.reset()

    def reset(self):
        """Forget every window, stuck run and exclusion."""
        n = self._n
        self._window = deque()  # (t, clipped Delta (N,))
        self._recent = deque(maxlen=int(self.settings.stuck_samples))
        self._excluded = {}  # sensor -> kind
        self._i, self._j = np.triu_indices(n, k=1)

    def _predictions(self, nodes):
        if self._nodes_id != id(nodes) or self._pred is None:
            self._pred = self.measurement.predict(nodes)
            self._nodes_id = id(nodes)
            self._white = {}
        return self._pred

    def _chi2(self, z, ok, keep):
        """Squared whitened residual norm over the kept hypotheses using the sensors ``ok``."""
        key = ok.tobytes()
        if key not in self._white:
            w = self.measurement.whitener(self.measurement.output_mask(ok))
            self._white[key] = (w, self._pred @ w.T)
        w, pred_w = self._white[key]
        if w.shape[0] == 0:
            return np.zeros(keep.size)
        r = pred_w[keep] - w @ np.nan_to_num(z)
        return np.einsum("gr,gr->g", r, r)

    def _likely(self, prior):
        """Hypotheses within PRIOR_SPAN of the most probable one (ascending indices) and their -2 log prior.

        A grid's prior is mostly exact zeros (far below the span whenever the
        prior has a value above ~1e-287): the logarithm is then taken of the
        non-zero values only, with the same result.
        """
        floor = float(-2.0 * np.log(np.maximum(np.zeros(1), 1e-300))[0])  # what the zeros give below
        hit = np.flatnonzero(prior != 0)
        if 0 < hit.size < prior.size and not np.isnan(prior).any():
            lp = -2.0 * np.log(np.maximum(prior[hit], 1e-300))
            if floor > lp.min() + self.PRIOR_SPAN:
                sel = lp <= lp.min() + self.PRIOR_SPAN
                return hit[sel], lp[sel]
        lp = -2.0 * np.log(np.maximum(prior, 1e-300))
        keep = np.flatnonzero(lp <= lp.min() + self.PRIOR_SPAN)
        return keep, lp[keep]

    def _stuck(self, readings):
        self._recent.append(np.array(readings, dtype=float))
        if len(self._recent) < self._recent.maxlen:
            return set()
        r = np.stack(self._recent)
        noise = getattr(self.measurement, "noise", None)
        sigma = np.asarray(getattr(noise, "sigma", 0.0), dtype=float)
        return {int(s) for s in np.flatnonzero(np.all(np.isfinite(r), axis=0) & (np.ptp(r, axis=0) <= 1e-6 * sigma))}

    def assess(self, t, readings, nodes, prior):
        """Test each sensor on one sample against the filter's prior.

        Parameters
        ----------
        t : float
            Sample time [s].
        readings : numpy.ndarray, shape (N,)
            Gauge pressures [Pa], NaN where missing.
        nodes : numpy.ndarray, shape (G, O) or None
            The filter's hypotheses (grid nodes); None (a filter without
            them) leaves only the stuck test.
        prior : numpy.ndarray, shape (G,) or the grid's shape, or None
            Their prior probabilities for this sample.

        Returns
        -------
        Assessment
        """
        if not self.settings.detect:
            return Assessment()
        p = np.asarray(readings, dtype=float)
        have = np.isfinite(p)
        stuck = self._stuck(p)
        faults = dict.fromkeys(stuck, "stuck")
        delta = np.full(self._n, np.nan)
        usable = have.copy()
        usable[list(stuck)] = False
        if usable.sum() >= 3 and nodes is not None and prior is not None:
            self._predictions(nodes)
            z = self.measurement.observe(p)
            keep, lp = self._likely(np.asarray(prior, dtype=float).ravel())
            base = float(np.min(self._chi2(z, usable, keep) + lp))
            for s in np.flatnonzero(usable):
                without = usable.copy()
                without[s] = False
                delta[s] = max(0.0, base - float(np.min(self._chi2(z, without, keep) + lp)))
        clipped = np.where(np.isfinite(delta), np.minimum(delta, self.level_one), 0.0)
        self._window.append((t, clipped))
        while self._window and self._window[0][0] <= t - self.settings.window_s:
            self._window.popleft()
        total = np.sum([c for _, c in self._window], axis=0)
        level = float(chdtri(len(self._window), self.settings.false_alarm))
        inconsistent = False
        order = np.argsort(-np.nan_to_num(total, nan=-1.0))
        best = int(order[0])
        second = float(total[order[1]]) if self._n > 1 else 0.0
        # a window's fault can be pinned on one sensor only with two redundant differences or more:
        # with one, every subset of N - 1 sensors fits exactly and the prior is biased by the faulty one
        if total[best] > level:
            dof = int(self.measurement.whitener(self.measurement.output_mask(usable)).shape[0])
            isolable = dof - self.measurement.n_modes >= 2
            if isolable and total[best] - second > self.level_one:
                faults.setdefault(best, "inconsistent")
            else:
                inconsistent = True
        for s, kind in list(self._excluded.items()):  # readmit once consistent again
            if s in faults:
                continue
            if kind == "stuck" or total[s] <= level:
                del self._excluded[s]
        if np.isfinite(delta).any():
            d = np.nan_to_num(delta, nan=-1.0)
            top = np.argsort(-d)
            if d[top[0]] > self.level_one and d[top[0]] - max(d[top[1]], 0.0) > self.level_one and int(top[0]) not in faults:
                faults[int(top[0])] = "spike"
        for s, kind in faults.items():
            if kind != "spike":
                self._excluded[s] = kind
        exclude = tuple(sorted(set(self._excluded) | set(faults))) if self.settings.exclude else ()
        report = {**dict(self._excluded), **faults}
        return Assessment(exclude=exclude, faults=report, inconsistent=inconsistent and not report, statistic=delta)
