"""The thesis' measurement: pairwise differences of Bernoulli pressures predicted from a velocity POD (eq. 2.5-2.11)."""

from __future__ import annotations

import numpy as np

from .._docstrings import fill
from ..constants import WATER_DENSITY
from ..errors import ConfigError
from ..pod import POD
from .layout import SensorLayout, pair_indices, reporting_sensors
from .noise import CORRELATED, NoiseModel

__all__ = ["PressureDifferences"]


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
