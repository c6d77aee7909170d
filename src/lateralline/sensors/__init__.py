"""Pressure sensors on the body and the pairwise pressure-difference measurement.

Measurement (thesis eq. 2.5-2.8): each sensor reads the quasi-steady gauge
pressure plus Gaussian noise; the measurement vector holds all N(N-1)/2
differences ``p_i - p_j`` (i < j, sensors in counter-clockwise order).

Measurement models for real (viscous) data, linear in the coefficients, are
in :mod:`lateralline.sensors.linear`: velocity probes and pressure taps of a
joint (u, v, p) POD.

Model prediction (eq. 2.9, 2.11): the velocity at a sensor is affine in the
POD coefficients ``Lambda``, so with ``L = [1, Lambda]``::

    p_i - p_j = rho/2 (|w_j|^2 - |w_i|^2) = L^T A_ij L,

a quadratic form evaluated exactly (:class:`PressureDifferences`, one
:class:`MeasurementModel`: what every filter uses of a measurement).  Without a
subtracted mean the forms are homogeneous, hence ``D(Lambda) = D(-Lambda)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..bodies import Body
from .._docstrings import fill
from ..constants import WATER_DENSITY
from ..errors import ConfigError
from ..pod import POD

__all__ = [
    "SensorLayout", "NoiseModel", "MeasurementModel", "PressureDifferences", "pair_indices", "difference_matrix",
    "reporting_sensors", "LinearSensors", "VelocityProbes", "PressureTaps", "QuadraticTaps",
]


def pair_indices(n):
    """Index pairs ``(i, j)``, i < j, in the order of eq. 2.8, shape (K, 2)."""
    i, j = np.triu_indices(n, k=1)
    return np.stack([i, j], axis=1)


def difference_matrix(n):
    """Matrix ``B`` with ``B @ p`` the pairwise differences, shape (K, n)."""
    pairs = pair_indices(n)
    b = np.zeros((pairs.shape[0], n))
    b[np.arange(pairs.shape[0]), pairs[:, 0]] = 1.0
    b[np.arange(pairs.shape[0]), pairs[:, 1]] = -1.0
    return b


def reporting_sensors(n, available=None):
    """Which of n sensors reported, from the availability of their pairwise differences.

    Parameters
    ----------
    n : int
        Number of sensors.
    available : numpy.ndarray of bool, shape (n(n-1)/2,), optional
        Differences that are finite (all by default), in the order of :func:`pair_indices`.

    Returns
    -------
    numpy.ndarray of bool, shape (n,)
        False for a sensor whose every pair is missing.

    Raises
    ------
    ConfigError
        If a difference is missing although both of its sensors reported.
    """
    pairs = pair_indices(n)
    bad = np.zeros(pairs.shape[0], bool) if available is None else ~np.asarray(available, bool)
    ok = np.ones(n, bool)
    for s in range(n):
        touching = (pairs[:, 0] == s) | (pairs[:, 1] == s)
        if np.all(bad[touching]):
            ok[s] = False
    if np.any(bad & ok[pairs[:, 0]] & ok[pairs[:, 1]]):
        raise ConfigError("a pressure difference is missing although both of its sensors reported")
    return ok


@dataclass(frozen=True, eq=False)
class SensorLayout:
    """Sensor positions on a body.

    Parameters
    ----------
    theta : numpy.ndarray, shape (N,)
        Circle-plane polar angles [rad].
    z : numpy.ndarray of complex, shape (N,)
        Physical positions [m].
    """

    theta: np.ndarray
    z: np.ndarray

    @classmethod
    def from_angles(cls, body: Body, angles_deg):
        """Sensors at circle-plane polar angles given in degrees."""
        angles = np.atleast_1d(np.asarray(angles_deg, dtype=float))
        _check_count(angles)
        theta = np.radians(angles)
        wrapped = np.mod(angles, 360.0)
        for i in range(angles.size):
            for j in range(i):
                if abs((wrapped[i] - wrapped[j] + 180.0) % 360.0 - 180.0) < 1e-9:
                    raise ConfigError(f"sensors {j + 1} and {i + 1} are at the same polar angle ({angles[j]:g} and {angles[i]:g} deg)")
        return cls(theta=theta, z=body.surface_point(theta))

    @classmethod
    def from_arc_fractions(cls, body: Body, fractions):
        """Sensors at arc-length fractions of the perimeter, counter-clockwise from the tail (parameter 0).

        Parameters
        ----------
        body : ConformalBody or PanelBody
            Any body with ``surface_point``; its perimeter is measured on 4096
            points uniform in the surface parameter.
        fractions : array_like of float, shape (N,)
            Fractions in [0, 1): 0 is the tail (trailing edge), about 0.5 the head.

        Returns
        -------
        SensorLayout
        """
        f = np.atleast_1d(np.asarray(fractions, dtype=float))
        _check_count(f)
        if np.any((f < 0) | (f >= 1)):
            raise ConfigError(f"sensor arc-length fractions must be in [0, 1), got {f.tolist()}")
        grid = np.linspace(0.0, 2.0 * np.pi, 4097)
        s = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(body.surface_point(grid))))])
        return cls.from_angles(body, np.degrees(np.interp(f * s[-1], s, grid)))

    @classmethod
    def from_coordinates(cls, body: Body, xy):
        """Sensors at physical coordinates ``[[x, y], ...]`` [m] that lie on the surface."""
        xy = np.atleast_2d(np.asarray(xy, dtype=float))
        if xy.shape[1] != 2:
            raise ConfigError(f"sensor coordinates must be pairs [x, y], got shape {xy.shape}")
        _check_count(xy[:, 0])
        z = xy[:, 0] + 1j * xy[:, 1]
        theta = body.angles_from_coordinates(z)
        for i in range(z.size):
            for j in range(i):
                if abs(z[i] - z[j]) < 1e-9 * body.length:
                    raise ConfigError(f"sensors {j + 1} and {i + 1} are at the same point ({z[i].real:g}, {z[i].imag:g}) m")
        return cls(theta=theta, z=z)

    @property
    def n_sensors(self):
        """Number of sensors N."""
        return self.theta.size

    @property
    def n_pairs(self):
        """Number of pairwise differences K = N(N-1)/2."""
        return self.n_sensors * (self.n_sensors - 1) // 2


def _check_count(values):
    if values.size < 2:
        raise ConfigError(f"at least two sensors are needed for a pressure difference, got {values.size}")
    if not np.all(np.isfinite(values)):
        raise ConfigError(f"sensor positions must be finite numbers, got {values.tolist()}")


#: The ``correlated`` flag of the whiteners of pressure differences.
CORRELATED = """
correlated : bool
    True: the exact covariance ``B Sigma B^T`` of the differences (they
    share sensors, so only N-1 of them are independent; pseudo-inverse).
    False: the thesis' eq. 2.11, every pair independent with variance
    ``sigma_i^2 + sigma_j^2`` (over-counts the information).
"""


@dataclass(frozen=True, eq=False)
class NoiseModel:
    """Independent Gaussian noise on each sensor's pressure.

    Parameters
    ----------
    sigma : numpy.ndarray, shape (N,)
        Standard deviation per sensor [Pa].
    """

    sigma: np.ndarray

    def __post_init__(self):
        if np.any(~np.isfinite(self.sigma)) or np.any(self.sigma <= 0):
            raise ConfigError(f"sensor noise standard deviations must be positive, got {np.asarray(self.sigma).tolist()} Pa")

    @classmethod
    def from_fraction(cls, fraction, speed, n_sensors, density=WATER_DENSITY):
        """``sigma = fraction * rho Q^2 / 2`` (free-stream dynamic pressure) on each sensor."""
        if not fraction > 0:
            raise ConfigError(f"noise fraction must be positive, got {fraction!r}")
        if not speed > 0:
            raise ConfigError(f"speed must be positive, got {speed!r} m/s")
        return cls(np.full(n_sensors, fraction * 0.5 * density * speed**2))

    @classmethod
    def absolute(cls, sigma_pa, n_sensors):
        """The same standard deviation [Pa] on every sensor."""
        return cls(np.full(n_sensors, float(sigma_pa)))

    def sample(self, pressures, rng: np.random.Generator):
        """Noisy readings of true pressures.

        Parameters
        ----------
        pressures : array_like, shape (..., N)
            True gauge pressures at the N sensors [Pa].
        rng : numpy.random.Generator
            Source of the standard-normal draws.

        Returns
        -------
        numpy.ndarray, shape (..., N)
            ``pressures`` plus independent Gaussian noise of standard
            deviation ``sigma`` per sensor [Pa].
        """
        return pressures + rng.normal(size=np.shape(pressures)) * self.sigma

    @fill(correlated=CORRELATED)
    def whitener(self, available=None, correlated=True):
        """Matrix ``W`` with ``||W r||^2`` the Mahalanobis norm of a residual of the pairwise differences.

        Parameters
        ----------
        available : numpy.ndarray of bool, shape (N,), optional
            Sensors that delivered a reading; pairs touching a missing one are dropped.
        {correlated}

        Returns
        -------
        numpy.ndarray, shape (R, K)
            Rows act on the full K-vector of differences; columns of dropped
            pairs are zero.
        """
        n = self.sigma.size
        pairs = pair_indices(n)
        ok = np.ones(n, bool) if available is None else np.asarray(available, bool)
        use = ok[pairs[:, 0]] & ok[pairs[:, 1]]
        k = pairs.shape[0]
        if not use.any():
            return np.zeros((0, k))
        b = difference_matrix(n)[use]
        if correlated:
            cov = b @ np.diag(self.sigma**2) @ b.T
            lam, vec = np.linalg.eigh(cov)
            keep = lam > lam.max() * 1e-10
            w_sub = (vec[:, keep] / np.sqrt(lam[keep])).T
        else:
            w_sub = np.diag(1.0 / np.sqrt(b**2 @ self.sigma**2))
        w = np.zeros((w_sub.shape[0], k))
        w[:, use] = w_sub
        return w


@runtime_checkable
class MeasurementModel(Protocol):
    """What a filter uses of a measurement: readings -> outputs, their prediction from coefficients, their noise.

    A filter never asks which kind of sensor it has: it calls
    :meth:`observe` on the N readings of a sample, compares the K outputs with
    :meth:`predict` of its hypotheses, linearises with :meth:`jacobian` and
    weighs residuals with :meth:`whitener`.

    Attributes
    ----------
    n_modes : int
        Number of POD coefficients O.
    n_sensors : int
        Readings per sample N.
    n_outputs : int
        Outputs per sample K.
    """

    n_modes: int
    n_sensors: int
    n_outputs: int

    def observe(self, readings):
        """Outputs ``z`` (shape (K,), NaN where a reading is missing) of one sample's readings (shape (N,))."""

    def predict(self, coefficients):
        """Predicted outputs of coefficients, shape (..., O) -> (..., K)."""

    def jacobian(self, coefficients):
        """``dz / dLambda`` at one point, shape (O,) -> (K, O)."""

    def whitener(self, available=None):
        """Matrix ``W`` (R, K) with ``||W r||^2`` the Mahalanobis norm of a residual of the available outputs."""

    def output_mask(self, readings_ok):
        """The outputs (K,) that use only the readings marked available in ``readings_ok`` (N,)."""


@fill(correlated=CORRELATED)
class PressureDifferences:
    """Pairwise differences of Bernoulli pressures predicted from a velocity POD (the thesis' measurement model).

    Parameters
    ----------
    pod : POD
        Fitted POD model with probes at (or around) the sensor angles.
    layout : SensorLayout
        The N sensors.
    n_modes : int
        Number of POD coefficients O in the state.
    noise : NoiseModel
        Noise on each sensor's pressure [Pa].
    density : float
        Fluid density [kg/m^3].
    {correlated}

    Attributes
    ----------
    sensor_modes_ : numpy.ndarray, shape (N, C, O+1)
        The affine velocity model at the sensors (:meth:`POD.modes_at`).
    forms_ : numpy.ndarray, shape (K, O+1, O+1)
        Symmetric matrices ``A_k`` with ``D_k = [1, Lambda] A_k [1, Lambda]^T`` [Pa].
    speed_forms_ : numpy.ndarray, shape (N, O+1, O+1)
        ``|w_i|^2`` as quadratic forms [m^2/s^2].
    """

    def __init__(self, pod: POD, layout: SensorLayout, n_modes, noise: NoiseModel, density=WATER_DENSITY, correlated=True):
        if pod.formulation not in ("components", "speed"):
            raise ConfigError(
                f"Bernoulli pressure differences need a velocity POD ('components' or 'speed'), not {pod.formulation!r}; "
                "the joint (u, v, p) POD predicts the pressure itself: use PressureTaps"
            )
        if pod.no_slip_:
            raise ConfigError(
                "Bernoulli pressure differences are refused on no-slip (viscous) data: the velocity at the wall is zero there, "
                "so rho |w|^2 / 2 at the sensors says nothing about the pressure; use pressure taps of a joint (u, v, p) POD "
                "(sensors.kind = 'pressure_taps') or velocity probes off the wall ('velocity_probes')"
            )
        self._set(layout, pod.modes_at(layout.theta, int(n_modes)), noise, density, pod.formulation, correlated)

    @classmethod
    def from_sensor_modes(cls, sensor_modes, layout: SensorLayout, noise: NoiseModel, density=WATER_DENSITY, formulation="components",
                          correlated=True):
        """The model from stored modes at the sensors, without the POD (for a saved model file).

        Parameters
        ----------
        sensor_modes : numpy.ndarray, shape (N, C, O+1)
            :attr:`sensor_modes_` of a model built from a POD: per sensor and
            velocity channel, the row ``[mean, mode_1, ..., mode_O]``.
        layout : SensorLayout
            The N sensors.
        noise : NoiseModel
            Noise on each sensor's pressure [Pa].
        density : float
            Fluid density [kg/m^3].
        formulation : {"components", "speed"}
            The POD formulation the rows come from (C = 2 or 1).
        correlated : bool
            The exact covariance of the differences, or eq. 2.11.

        Returns
        -------
        PressureDifferences

        Raises
        ------
        ConfigError
            If the rows do not match the layout or the formulation.
        """
        rows = np.asarray(sensor_modes, dtype=float)
        channels = 1 if formulation == "speed" else 2
        if rows.ndim != 3 or rows.shape[:2] != (layout.n_sensors, channels) or rows.shape[2] < 2:
            raise ConfigError(
                f"sensor modes must have shape ({layout.n_sensors}, {channels}, O+1) for {layout.n_sensors} sensors "
                f"and the {formulation!r} formulation, got {rows.shape}"
            )
        obj = cls.__new__(cls)
        obj._set(layout, rows, noise, density, formulation, correlated)
        return obj

    def _set(self, layout, rows, noise, density, formulation, correlated):
        if noise.sigma.size != layout.n_sensors:
            raise ConfigError(f"noise model has {noise.sigma.size} sensors, layout has {layout.n_sensors}")
        self.layout = layout
        self.noise = noise
        self.correlated = bool(correlated)
        self.n_sensors = layout.n_sensors
        self.n_outputs = layout.n_pairs
        self._pairs = pair_indices(layout.n_sensors)
        self._whiteners = {}
        self.n_modes = rows.shape[2] - 1
        self.density = float(density)
        self.formulation = formulation
        self.sensor_modes_ = rows  # (N, C, O+1)
        self.speed_forms_ = np.einsum("nca,ncb->nab", rows, rows)
        pairs = pair_indices(layout.n_sensors)
        self.forms_ = 0.5 * self.density * (self.speed_forms_[pairs[:, 1]] - self.speed_forms_[pairs[:, 0]])

    def observe(self, readings):
        """Pairwise differences of one sample's pressures.

        Parameters
        ----------
        readings : array_like, shape (N,)
            Gauge pressures [Pa]; NaN (or any non-finite value) is a missing reading.

        Returns
        -------
        numpy.ndarray, shape (K,)
            ``p_i - p_j`` for the pairs of :func:`pair_indices` [Pa], NaN where either is missing.
        """
        p = np.asarray(readings, dtype=float).ravel()
        p = np.where(np.isfinite(p), p, np.nan)
        return p[self._pairs[:, 0]] - p[self._pairs[:, 1]]

    def output_mask(self, readings_ok):
        """The pairwise differences whose two sensors both report.

        Parameters
        ----------
        readings_ok : numpy.ndarray of bool, shape (N,)
            Sensors available.

        Returns
        -------
        numpy.ndarray of bool, shape (K,)
        """
        ok = np.asarray(readings_ok, bool)
        return ok[self._pairs[:, 0]] & ok[self._pairs[:, 1]]

    def whitener(self, available=None):
        """Matrix ``W`` with ``||W r||^2`` the Mahalanobis norm of a difference residual.

        Parameters
        ----------
        available : numpy.ndarray of bool, shape (K,), optional
            Outputs that are finite (all by default).  A sensor whose every
            pair is missing gave no reading; the pairs of the others are used.

        Returns
        -------
        numpy.ndarray, shape (R, K)
            Rows act on the full K-vector of differences; columns of dropped
            pairs are zero; R = N' - 1 for N' reporting sensors (all their
            pairs for eq. 2.11).

        Raises
        ------
        ConfigError
            If a difference is missing although both of its sensors reported.
        """
        ok = reporting_sensors(self.n_sensors, available)
        key = ok.tobytes()
        if key not in self._whiteners:
            self._whiteners[key] = self.noise.whitener(ok, self.correlated)
        return self._whiteners[key]

    @staticmethod
    def _augment(coefficients):
        c = np.asarray(coefficients, dtype=float)
        return np.concatenate([np.ones(c.shape[:-1] + (1,)), c], axis=-1)

    def predict(self, coefficients):
        """Predicted differences ``D_s``, shape (..., O) -> (..., K) [Pa]."""
        lam = self._augment(coefficients)
        k, t = self.forms_.shape[:2]
        half = (lam.reshape(-1, t) @ self.forms_.reshape(k * t, t).T).reshape(-1, k, t)  # A_k L, one matrix product
        return np.einsum("gka,ga->gk", half, lam.reshape(-1, t)).reshape(lam.shape[:-1] + (k,))

    def sensor_speed_squared(self, coefficients):
        """``|w_i|^2`` at the sensors, shape (..., O) -> (..., N) [m^2/s^2]."""
        lam = self._augment(coefficients)
        return np.einsum("...a,nab,...b->...n", lam, self.speed_forms_, lam, optimize=True)

    def jacobian(self, coefficients):
        """``dD_s / dLambda`` at a point, shape (O,) -> (K, O) [Pa per unit coefficient]."""
        lam = self._augment(coefficients)
        return 2.0 * np.einsum("kab,b->ka", self.forms_, lam)[:, 1:]


from .linear import LinearSensors, PressureTaps, QuadraticTaps, VelocityProbes  # noqa: E402  (they build on the names above)
