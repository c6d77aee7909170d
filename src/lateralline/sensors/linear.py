"""Measurement models linear in the POD coefficients: velocity probes and pressure taps for real (viscous) data.

A velocity POD (``components``) or a joint velocity-pressure POD (``joint``)
makes every channel at a point affine in the coefficients ``c``:
``reading_n = b_n + H_n c`` with ``[b_n, H_n]`` the row of
:meth:`~lateralline.pod.POD.modes_at` (surface probes) or
:meth:`~lateralline.pod.POD.modes_at_points` (field points).  The outputs are
the readings themselves, or their pairwise differences ``B r`` when the
reference of the readings is unknown.  Both are exact linear-Gaussian
models: ``z = H_z c + b_z + e``, ``e ~ N(0, R)`` with ``R = diag(sigma^2)``
or ``B diag(sigma^2) B^T``; :meth:`LinearSensors.affine` gives ``(H_z, b_z)``
to a Kalman filter, and :meth:`~LinearSensors.whitener` the ``W`` with
``W^T W = R^+``, like every other :class:`~lateralline.sensors.MeasurementModel`.

Pressure taps: which reference?  A tap on a real robot reads pressure
against some reference (the ambient pressure at depth, a reference port)
that is not the free-stream static pressure of the CFD run, and solvers fix
their own pressure level (OpenFOAM's outlet value, Nek5000's mean).  The
default ``reference="differences"`` therefore uses the N(N-1)/2 pairwise
differences (as the thesis does), which no unknown common offset affects;
``reference="absolute"`` uses the taps as they are, relative to the free
stream as the data are, for a rig that measures it (one more independent
output per sample).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from ..pod import POD
from .layout import difference_matrix, pair_indices, reporting_sensors
from .noise import NoiseModel

__all__ = ["LinearSensors", "VelocityProbes", "PressureTaps", "QuadraticTaps"]


class LinearSensors:
    """Readings affine in the coefficients, with independent Gaussian noise; outputs the readings or their differences.

    Parameters
    ----------
    rows : numpy.ndarray, shape (N, 1 + O)
        ``reading_n = rows[n] @ [1, c_1, ..., c_O]`` (physical units).
    sigma : array_like, shape (N,) or scalar
        Noise standard deviation of each reading (its units).
    differences : bool
        Outputs are the pairwise differences ``r_i - r_j`` (i < j, order of
        :func:`~lateralline.sensors.pair_indices`) instead of the readings.
    labels : sequence of str, optional
        One name per reading (for messages).

    Attributes
    ----------
    n_modes : int
        Coefficients O.
    n_sensors : int
        Readings per sample N.
    n_outputs : int
        Outputs per sample K (N, or N(N-1)/2 with ``differences``).
    """

    def __init__(self, rows, sigma, differences=False, labels=None):
        rows = np.asarray(rows, dtype=float)
        if rows.ndim != 2 or rows.shape[1] < 2 or not np.all(np.isfinite(rows)):
            raise ConfigError(f"linear sensor rows must be a finite (N, 1 + O) array, got shape {rows.shape}")
        n = rows.shape[0]
        sigma = np.broadcast_to(np.asarray(sigma, dtype=float), (n,)).copy()
        if np.any(~np.isfinite(sigma)) or np.any(sigma <= 0):
            raise ConfigError(f"sensor noise standard deviations must be positive, got {sigma.tolist()}")
        if differences and n < 2:
            raise ConfigError(f"at least two readings are needed for differences, got {n}")
        self.rows = rows
        self.sigma = sigma
        self.differences = bool(differences)
        self.labels = list(labels) if labels is not None else [f"reading {i + 1}" for i in range(n)]
        self.n_sensors = n
        self.n_modes = rows.shape[1] - 1
        self._transform = difference_matrix(n) if self.differences else np.eye(n)
        self.n_outputs = self._transform.shape[0]
        self._whiteners = {}

    def affine(self):
        """The model as ``z = H c + b``.

        Returns
        -------
        H : numpy.ndarray, shape (K, O)
            Output per unit coefficient.
        b : numpy.ndarray, shape (K,)
            Output at ``c = 0`` (the mean's).
        """
        return self._transform @ self.rows[:, 1:], self._transform @ self.rows[:, 0]

    def noise_covariance(self):
        """Covariance ``R`` of the outputs' noise, shape (K, K)."""
        return self._transform @ np.diag(self.sigma**2) @ self._transform.T

    def observe(self, readings):
        """Outputs of one sample's readings.

        Parameters
        ----------
        readings : array_like, shape (N,)
            The readings; NaN (or any non-finite value) is a missing one.

        Returns
        -------
        numpy.ndarray, shape (K,)
            The readings, or their pairwise differences (NaN where one is missing).
        """
        r = np.asarray(readings, dtype=float).ravel()
        if r.size != self.n_sensors:
            raise ConfigError(f"expected {self.n_sensors} readings, got {r.size}")
        r = np.where(np.isfinite(r), r, np.nan)
        if not self.differences:
            return r
        pairs = pair_indices(self.n_sensors)
        return r[pairs[:, 0]] - r[pairs[:, 1]]

    def readings(self, coefficients):
        """Noise-free readings of coefficients, shape (..., O) -> (..., N)."""
        c = np.asarray(coefficients, dtype=float)
        return self.rows[:, 0] + c @ self.rows[:, 1:].T

    def predict(self, coefficients):
        """Predicted outputs of coefficients, shape (..., O) -> (..., K)."""
        h, b = self.affine()
        return b + np.asarray(coefficients, dtype=float) @ h.T

    def jacobian(self, coefficients):
        """``dz / dc``, shape (O,) -> (K, O): constant, the model is linear."""
        return self.affine()[0]

    def output_mask(self, readings_ok):
        """The outputs that use only available readings: the readings themselves, or the pairs of two available ones.

        Parameters
        ----------
        readings_ok : numpy.ndarray of bool, shape (N,)
            Readings available.

        Returns
        -------
        numpy.ndarray of bool, shape (K,)
        """
        ok = np.asarray(readings_ok, bool)
        if not self.differences:
            return ok.copy()
        i, j = np.triu_indices(self.n_sensors, k=1)
        return ok[i] & ok[j]

    def whitener(self, available=None):
        """Matrix ``W`` with ``||W r||^2`` the Mahalanobis norm of a residual of the available outputs.

        Parameters
        ----------
        available : numpy.ndarray of bool, shape (K,), optional
            Outputs that are finite (all by default).

        Returns
        -------
        numpy.ndarray, shape (R, K)
            Columns of missing outputs are zero; ``W^T W`` is the
            (pseudo-)inverse of the covariance of the available outputs.
        """
        if self.differences:
            ok = reporting_sensors(self.n_sensors, available)
        else:
            ok = np.ones(self.n_sensors, bool) if available is None else np.asarray(available, bool).copy()
        key = ok.tobytes()
        if key not in self._whiteners:
            self._whiteners[key] = self._whitener(ok)
        return self._whiteners[key]

    def _whitener(self, ok):
        k = self.n_outputs
        if not self.differences:
            w = np.zeros((int(ok.sum()), k))
            w[np.arange(w.shape[0]), np.flatnonzero(ok)] = 1.0 / self.sigma[ok]
            return w
        return NoiseModel(self.sigma).whitener(ok, correlated=True)  # the exact covariance B Sigma B^T of the differences


def _check_velocity(pod: POD):
    if pod.formulation not in ("components", "joint"):
        raise ConfigError(f"velocity probes need the u and v channels of a 'components' or 'joint' POD, not {pod.formulation!r}")


class VelocityProbes(LinearSensors):
    """Flow sensors at points near the body (like superficial neuromasts), each reading (u, v), linear in the coefficients.

    Parameters
    ----------
    pod : POD
        A fitted ``components`` or ``joint`` POD.
    points : array_like of complex, shape (N,)
        Probe positions ``x + iy`` [m] in the fluid; modes are interpolated
        there (:meth:`~lateralline.pod.POD.modes_at_points`) unless a probe is
        a data point.
    n_modes : int
        Coefficients O.
    sigma : float or array_like, shape (2N,)
        Noise standard deviation per reading [m/s].

    Attributes
    ----------
    points : numpy.ndarray of complex, shape (N,)
    interpolation_error_ : numpy.ndarray, shape (2N, 1 + O)
        The interpolation's error estimate of each row (0 at data points).

    Notes
    -----
    The readings of a sample are ordered ``(u_1, v_1, u_2, v_2, ...)`` [m/s].
    """

    def __init__(self, pod: POD, points, n_modes, sigma):
        _check_velocity(pod)
        self.points = np.atleast_1d(np.asarray(points, dtype=complex)).ravel()
        rows, err = pod.modes_at_points(self.points, int(n_modes))
        self.interpolation_error_ = err[:, :2].reshape(-1, 1 + int(n_modes))
        labels = [f"{c} at ({z.real:.4g}, {z.imag:.4g}) m" for z in self.points for c in ("u", "v")]
        super().__init__(rows[:, :2].reshape(-1, 1 + int(n_modes)), sigma, differences=False, labels=labels)


class PressureTaps(LinearSensors):
    """Pressure taps on the wall read from a joint (u, v, p) POD: pressure affine in the coefficients (viscous data).

    Parameters
    ----------
    pod : POD
        A fitted ``joint`` POD whose snapshot set had wall probes with pressure.
    theta : array_like, shape (N,)
        Surface parameters of the taps [rad] (as the probes' ``probe_theta``:
        a probe is used exactly, others are interpolated along the wall).
    n_modes : int
        Coefficients O.
    sigma : float or array_like, shape (N,)
        Noise standard deviation per tap [Pa].
    reference : {"differences", "absolute"}
        Pairwise differences (the reference pressure is unknown; default) or
        the taps relative to the free stream (see the module docstring).
    """

    def __init__(self, pod: POD, theta, n_modes, sigma, reference="differences"):
        if pod.formulation != "joint":
            raise ConfigError(f"pressure taps need a joint (u, v, p) POD (pod.formulation = 'joint'), not {pod.formulation!r}")
        if reference not in ("differences", "absolute"):
            raise ConfigError(f"unknown pressure reference {reference!r}; use 'differences' or 'absolute'")
        self.theta = np.atleast_1d(np.asarray(theta, dtype=float))
        self.reference = reference
        rows = pod.modes_at(self.theta, int(n_modes))[:, 2, :]
        labels = [f"tap at {np.degrees(t):.4g} deg" for t in self.theta]
        super().__init__(rows, sigma, differences=reference == "differences", labels=labels)


class QuadraticTaps(LinearSensors):
    """Readings that are quadratic forms of the coefficients: ``r_n = [1, c] A_n [1, c]^T`` (e.g. wall pressure fitted to CFD).

    The structure of the thesis' Bernoulli model (a pressure is a quadratic
    form of the velocity coefficients, so ``D(c) = D(-c)`` between the two
    branches), with the forms fitted to data instead of derived from
    potential flow.  Outputs, noise and whitening are those of
    :class:`LinearSensors`; there is no affine form (use a filter that
    linearises or samples: ``grid``, ``moving_grid``, ``particle``, ``ekf``, ``ukf``).

    Parameters
    ----------
    forms : numpy.ndarray, shape (N, 1 + O, 1 + O)
        Symmetric matrices ``A_n`` (reading units).
    sigma : array_like, shape (N,) or scalar
        Noise standard deviation of each reading.
    differences : bool
        Outputs are the pairwise differences (default) instead of the readings.
    labels : sequence of str, optional
        One name per reading.
    """

    def __init__(self, forms, sigma, differences=True, labels=None):
        forms = np.asarray(forms, dtype=float)
        if forms.ndim != 3 or forms.shape[1] != forms.shape[2] or forms.shape[1] < 2 or not np.all(np.isfinite(forms)):
            raise ConfigError(f"quadratic sensor forms must be a finite (N, 1 + O, 1 + O) array, got shape {forms.shape}")
        self.forms = 0.5 * (forms + np.transpose(forms, (0, 2, 1)))
        super().__init__(self.forms[:, 0, :] * np.r_[1.0, 2.0 * np.ones(forms.shape[1] - 1)], sigma, differences, labels)

    def affine(self):
        """Not available: the model is quadratic.

        Raises
        ------
        ConfigError
            Always (a filter that needs ``z = H c + b`` cannot use these sensors).
        """
        raise ConfigError("quadratic pressure taps have no affine form; use filter.kind 'grid', 'moving_grid', 'particle', 'ekf' or 'ukf'")

    def readings(self, coefficients):
        """Noise-free readings of coefficients, shape (..., O) -> (..., N)."""
        c = np.asarray(coefficients, dtype=float)
        x = np.concatenate([np.ones(c.shape[:-1] + (1,)), c], axis=-1)
        return np.einsum("...a,nab,...b->...n", x, self.forms, x)

    def predict(self, coefficients):
        """Predicted outputs of coefficients, shape (..., O) -> (..., K)."""
        return self.readings(coefficients) @ self._transform.T

    def jacobian(self, coefficients):
        """``dz / dc`` at one point, shape (O,) -> (K, O)."""
        x = np.concatenate([[1.0], np.asarray(coefficients, dtype=float).ravel()])
        return self._transform @ (2.0 * np.einsum("nab,b->na", self.forms, x)[:, 1:])

    @classmethod
    def fit(cls, coefficients, readings, sigma, differences=True, labels=None):
        """Least-squares quadratic forms through a library's (coefficients, readings) pairs.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (M, O)
        readings : numpy.ndarray, shape (M, N)
        sigma : array_like, shape (N,) or scalar
        differences : bool
        labels : sequence of str, optional

        Returns
        -------
        QuadraticTaps

        Raises
        ------
        ConfigError
            If the library has fewer samples than the (O + 1)(O + 2)/2 terms of a form.
        """
        c = np.asarray(coefficients, dtype=float)
        r = np.asarray(readings, dtype=float)
        m, o = c.shape
        x = np.column_stack([np.ones(m), c])
        i, j = np.triu_indices(o + 1)
        if m < i.size:
            raise ConfigError(f"fitting quadratic taps of {o} coefficients needs at least {i.size} library samples, got {m}")
        design = x[:, i] * x[:, j]
        beta, *_ = np.linalg.lstsq(design, r, rcond=None)  # (terms, N)
        forms = np.zeros((r.shape[1], o + 1, o + 1))
        half = np.where(i == j, 1.0, 0.5)
        forms[:, i, j] = (beta * half[:, None]).T
        forms[:, j, i] = (beta * half[:, None]).T
        return cls(forms, sigma, differences, labels)
