"""The live estimator's result: one :class:`Estimate` per pressure sample and its :class:`Health` (see :mod:`lateralline.estimation.live`)."""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum

import numpy as np

__all__ = ["Health", "Estimate"]


class Health(StrEnum):
    """The health of an estimate, in order of precedence (the module docstring); the sensors it names are fields of :class:`Estimate`."""

    NO_DATA = "no-data"
    RESET = "reset"
    OUTSIDE_ENVELOPE = "outside-envelope"
    FAULT = "fault"
    INCONSISTENT = "inconsistent"
    MODEL_MISMATCH = "model-mismatch"
    MISSING = "missing"
    OK = "ok"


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
    status : Health
        The health of the estimate; the sensors it concerns are ``faults``
        and ``missing``, the reset ``reset`` (:attr:`health` the text).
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
        0-based sensor -> ``"stuck"``, ``"inconsistent"``, ``"spike"`` or ``"offset"`` (the fault ratios with memory).
    excluded : tuple of int
        0-based sensors left out of this update because they were found faulty.
    reset : bool
        The filter was reset to its prior before this sample (a time gap).
    inflation : float
        Factor the credible intervals were widened by on a model mismatch
        (1: none; :mod:`~lateralline.estimation.adequacy`).

    Examples
    --------
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41", "field.ny=21"])  # coarse: under a second
    >>> e = ll.Estimator(ll.build_model(sc)).update(0.0, [-43.2, -8.2, 41.7, 19.1])
    >>> print(e.health, round(float(e.speed), 3), "m/s")
    ok 0.303 m/s
    >>> print([round(a, 2) for a in e.to_dict()["alpha_interval_deg"]])   # as `lateralline track` prints it [deg]
    [2.23, 4.16]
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
    status: Health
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
    inflation: float = 1.0

    @property
    def health(self):
        """The health as text, the ``health`` of ``lateralline track``'s JSON.

        Returns
        -------
        str
            ``"ok"``, ``"missing:<i>,..."``, ``"model-mismatch"``, ``"inconsistent"``,
            ``"fault:<i>,..."``, ``"outside-envelope"``, ``"reset:gap"`` or
            ``"no-data"`` (sensors 1-based; see the module docstring).
        """
        if self.status is Health.FAULT:
            return "fault:" + ",".join(str(i + 1) for i in sorted(self.faults or {}))
        if self.status is Health.MISSING:
            return "missing:" + ",".join(str(i + 1) for i in self.missing)
        return "reset:gap" if self.status is Health.RESET else str(self.status)

    def __repr__(self):
        """One line: time, health, alpha and Q with their credible intervals (not the arrays).

        Returns
        -------
        str
        """
        a, s = np.degrees(self.alpha), self.speed
        lo, hi = np.degrees(self.alpha_interval)
        return (f"Estimate(t={self.time:g} s, health={self.health!r}, alpha={a:.2f} deg [{lo:.2f}, {hi:.2f}], "
                f"speed={s:.3f} m/s [{self.speed_interval[0]:.3f}, {self.speed_interval[1]:.3f}], "
                f"{self.credibility:.0%} intervals, {np.size(self.coefficients)} coefficients)")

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
