"""Model adequacy and sensor faults with memory: tests of the whitened residual that the model cannot explain.

After each update of the live :class:`~lateralline.estimation.Estimator`,
the whitened residual of the pressure differences at the MAP coefficients,
``e = W (z - h(c))`` (R components), is split by the whitened Jacobian
``J = W dh/dc`` (R x O) into the part the coefficients could still absorb
and the *parity* part ``e_p = (I - J J^+) e``, which no flow of the model
can produce: for a model that fits and noise as stated, ``|e_p|^2`` is
chi-square with ``R - O`` degrees of freedom, and ``e_p`` has zero mean.

*Model mismatch.*  The sum of ``|e_p|^2`` over the last
``health.mismatch_window_s`` seconds is compared with the chi-square level
of its summed degrees of freedom at the false-alarm probability
``health.mismatch_false_alarm``: above it, the estimate is flagged
``model-mismatch`` and its credible intervals are widened about the median
by ``sqrt(sum / dof)`` (the ratio of the residual variance seen to the one
the model claims; ``health.on_mismatch = "widen"``), withheld (NaN,
``"withhold"``) or left (``"flag"``).

*The angle against the gyro.*  Pressures alone cannot always tell a wrong
model from another flow of it: viscous wall pressure on a foil is close to
the potential flow's at a smaller angle (the lift slope is lower), and the
parity residual then stays at noise level.  A robot's gyro gives the change
of the angle of attack independently (``control`` of
:meth:`~lateralline.estimation.Estimator.update`: the rate of change of
alpha it causes [rad/s]).  Over the window, the estimated alpha is regressed
on the integrated rate; a slope that differs from 1 by more than
``health.rate_tolerance`` and by more than its standard error times the
normal quantile of ``health.mismatch_false_alarm`` is a model mismatch too
(the alpha interval is then widened to hold the gyro's angle, the window's
mean estimate plus the integrated rate since, with the interval's own width:
"the model or the gyro is right").

*Faults with memory* (a generalised likelihood ratio per sensor).  An offset
``b`` [Pa] on sensor ``k`` shifts the outputs by ``b t_k`` (``t_k`` the
column of the difference operator) and the parity residual by ``b g_k``,
``g_k = (I - J J^+) W t_k``.  With exponential forgetting over
``health.fault_memory_s``, ``S_k = sum g_k . e_p`` and ``I_k = sum |g_k|^2``
give the likelihood ratio of "sensor k is offset" against "no fault",
``S_k^2 / I_k`` (chi-square with one degree of freedom without fault); above
the level of ``health.false_alarm`` a fault is detected.  It memorises a
small persistent offset or a slow drift that a one-window test forgets.
The sensor is *named* only if its ratio exceeds every other sensor's by the
same one-degree level: with ``R - O = 1`` (four sensors, two modes) the
parity space is one-dimensional, every ``g_k`` is parallel to it, and the
ratios of all sensors are equal: a fault is detected but cannot be pinned on
a sensor (docs/reliability.md gives the numbers).  The ratio is computed
with every reporting, non-stuck sensor, also one left out of the update, so
an excluded sensor is readmitted once its fault is forgotten.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np
from scipy.special import chdtri, ndtri

__all__ = ["ON_MISMATCH", "Adequacy", "ModelAdequacy", "parity_residual"]

#: What a model mismatch does to the credible intervals (``health.on_mismatch``).
ON_MISMATCH = ("widen", "withhold", "flag")


def parity_residual(measurement, readings, coefficients, cache=None):
    """The whitened residual's part no coefficients could explain, and each sensor's fault signature in it.

    Parameters
    ----------
    measurement : MeasurementModel
        ``observe``, ``predict``, ``jacobian``, ``whitener``, ``output_mask``.
    readings : numpy.ndarray, shape (N,)
        Gauge pressures [Pa]; NaN marks a reading left out.
    coefficients : numpy.ndarray, shape (O,)
        Where the model is linearised (the MAP coefficients).
    cache : dict, optional
        Whiteners and difference columns by sensor set (reused between samples).

    Returns
    -------
    e_p : numpy.ndarray, shape (R,)
        Parity residual (whitened, dimensionless).
    signatures : numpy.ndarray, shape (N, R)
        ``g_k``: the parity residual of a 1 Pa offset of each sensor [1/Pa]
        (zero rows for the sensors left out).
    dof : int
        ``R - O``, the degrees of freedom of ``|e_p|^2`` (0 or less: no redundancy).
    """
    cache = {} if cache is None else cache
    p = np.asarray(readings, dtype=float)
    ok = np.isfinite(p)
    key = ok.tobytes()
    if key not in cache:
        w = measurement.whitener(measurement.output_mask(ok))
        base = measurement.observe(np.zeros(p.size))
        cols = np.array([measurement.observe(np.eye(p.size)[k]) - base for k in range(p.size)])  # (N, K)
        cols[:, ~measurement.output_mask(ok)] = 0.0
        cols[~ok] = 0.0
        cache[key] = (w, cols)
    w, cols = cache[key]
    c = np.asarray(coefficients, dtype=float)
    if w.shape[0] == 0:
        return np.zeros(0), np.zeros((p.size, 0)), 0
    e = w @ np.nan_to_num(measurement.observe(p) - measurement.predict(c))
    jac = w @ measurement.jacobian(c)
    q, _ = np.linalg.qr(jac)
    rank = int(np.linalg.matrix_rank(jac))
    q = q[:, :rank]

    def project(v):
        return v - (v @ q) @ q.T

    return project(e), project(cols @ w.T), int(w.shape[0] - rank)


@dataclass(frozen=True)
class Adequacy:
    """What the adequacy and fault-memory tests found after one update.

    Parameters
    ----------
    mismatch : bool
        The window of parity residuals exceeds its chi-square level.
    inflation : float
        ``sqrt(sum |e_p|^2 / dof)`` over the window (at least 1): how much
        larger the residuals are than the model claims.
    statistic : float
        The window's sum of ``|e_p|^2``.
    dof : int
        Its degrees of freedom.
    faults : dict of int to str
        0-based sensor -> ``"offset"`` for a sensor the likelihood ratio names.
    suspect : bool
        A fault is detected that no single sensor can be blamed for.
    ratios : numpy.ndarray, shape (N,)
        The likelihood ratio ``S_k^2 / I_k`` of each sensor.
    alpha_gyro : float
        On a gyro mismatch, the angle the gyro gives (the window's mean
        estimate plus the integrated rate since) [rad]; else NaN.
    """

    mismatch: bool = False
    inflation: float = 1.0
    statistic: float = 0.0
    dof: int = 0
    faults: dict = field(default_factory=dict)
    suspect: bool = False
    ratios: np.ndarray | None = None
    alpha_gyro: float = float("nan")


class ModelAdequacy:
    """Windowed chi-square of the parity residual (model mismatch) and per-sensor likelihood ratios with memory (faults).

    Parameters
    ----------
    measurement : MeasurementModel
        The model's measurement.
    settings : lateralline.scenario.sections.HealthSection
        ``mismatch_window_s``, ``mismatch_false_alarm``, ``fault_memory_s``,
        ``false_alarm``, ``detect``.
    n_sensors : int
        Readings per sample N.
    """

    def __init__(self, measurement, settings, n_sensors):
        self.measurement = measurement
        self.settings = settings
        self._n = int(n_sensors)
        self.level = float(chdtri(1, settings.false_alarm))
        self._cache = {}
        self.reset()

    def reset(self):
        """Forget the window and the fault memory."""
        self._window = deque()  # (t, |e_p|^2, dof, alpha [rad] or NaN, integrated rate [rad] or NaN)
        self._angle = 0.0  # integrated rate [rad]
        self._s = np.zeros(self._n)
        self._i = np.zeros(self._n)
        self._t = None

    def _faults(self, t, readings, coefficients):
        e, g, dof = parity_residual(self.measurement, readings, coefficients, self._cache)
        lam = 1.0 if self._t is None else float(np.exp(-(t - self._t) / self.settings.fault_memory_s))
        self._t = t
        self._s = lam * self._s + (g @ e if dof > 0 else 0.0)
        self._i = lam * self._i + (np.einsum("nr,nr->n", g, g) if dof > 0 else 0.0)
        ratio = np.where(self._i > 1e-12 * max(1.0, self._i.max()), self._s**2 / np.maximum(self._i, 1e-300), 0.0)
        faults, suspect = {}, False
        order = np.argsort(-ratio)
        if ratio[order[0]] > self.level:
            second = ratio[order[1]] if ratio.size > 1 else 0.0
            if dof >= 2 and ratio[order[0]] - second > self.level:
                faults[int(order[0])] = "offset"
            else:
                suspect = True
        return faults, suspect, ratio

    def _rate_slope(self):
        """Slope of alpha on the integrated rate over the window, its excess over the tolerance, or None (too little rotation)."""
        rows = np.array([(a, r) for _, _, _, a, r in self._window if np.isfinite(a) and np.isfinite(r)])
        if rows.shape[0] < 10:
            return None
        y, x = rows[:, 0], rows[:, 1]
        x = x - x.mean()
        sxx = float(x @ x)
        if sxx <= 0:
            return None
        b = float(x @ (y - y.mean())) / sxx
        resid = y - y.mean() - b * x
        se = float(np.sqrt(max(resid @ resid, 0.0) / max(rows.shape[0] - 2, 1) / sxx))
        z = float(-ndtri(0.5 * self.settings.mismatch_false_alarm))
        off = abs(b - 1.0) > max(self.settings.rate_tolerance, z * se)
        return b, off, float(y.mean() + x[-1])

    def assess(self, t, readings, used, coefficients, alpha=float("nan"), rate=None):
        """Test one update.

        Parameters
        ----------
        t : float
            Sample time [s].
        readings : numpy.ndarray, shape (N,)
            The sample's gauge pressures [Pa] without the stuck sensors (NaN):
            the fault ratios use them all.
        used : numpy.ndarray, shape (N,)
            The readings the update used (faulty sensors NaN): the mismatch window uses these.
        coefficients : numpy.ndarray, shape (O,)
            The MAP coefficients after the update.
        alpha : float
            The estimated angle of attack [rad] (for the gyro test).
        rate : float, optional
            The rate of change of alpha the robot's rotation caused since the
            previous sample [rad/s] (a gyro); None: no gyro test.

        Returns
        -------
        Adequacy
        """
        if not self.settings.detect:
            return Adequacy()
        faults, suspect, ratio = self._faults(t, readings, coefficients)
        e, _, dof = parity_residual(self.measurement, used, coefficients, self._cache)
        prev = self._window[-1][0] if self._window else None
        if rate is not None and np.isfinite(rate) and prev is not None:
            self._angle += float(rate) * (t - prev)
        angle = self._angle if rate is not None and np.isfinite(rate) else np.nan
        self._window.append((t, float(e @ e) if dof > 0 else 0.0, max(dof, 0), float(alpha), angle))
        while self._window and self._window[0][0] <= t - self.settings.mismatch_window_s:
            self._window.popleft()
        total = sum(x[1] for x in self._window)
        n = sum(x[2] for x in self._window)
        mismatch = n > 0 and total > float(chdtri(n, self.settings.mismatch_false_alarm))
        inflation = float(np.sqrt(max(1.0, total / n))) if n else 1.0
        slope = self._rate_slope() if rate is not None else None
        gyro = float("nan")
        if slope is not None and slope[1]:
            mismatch, gyro = True, slope[2]
        return Adequacy(mismatch=bool(mismatch), inflation=inflation, statistic=float(total), dof=int(n),
                        faults=faults, suspect=suspect, ratios=ratio, alpha_gyro=gyro)
