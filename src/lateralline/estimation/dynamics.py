"""Transition models beyond the random walk: the robot's known rotation, and linear dynamics fitted from time series.

:class:`KnownRotation`: in a uniform stream the flow around the robot at
``(Q, alpha)`` is linear in ``q = Q (cos alpha, sin alpha)`` (the free
stream and, for a Kutta body, its circulation ``~ Q sin alpha``), so the
``components`` POD coefficients are ``Lambda = M q + c0``.  A turn that
changes the angle of attack by ``delta`` maps ``q`` to ``R(delta) q``, hence
``Lambda' = F Lambda + b`` with ``F = I - M M^+ + M R(delta) M^+`` and
``b = (I - F) c0``: the known part of the change is predicted exactly, and
only the unknown part (the stream's own changes) diffuses.

:class:`LinearDynamics`: ``Lambda_{k+1} = A Lambda_k + b + w_k`` fitted by
least squares on consecutive coefficient samples (DMD with an affine term),
with the process-noise covariance from the residuals, so that a periodic
wake is predicted rather than diffused.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .._docstrings import fill
from ..errors import ConfigError
from .base import STEP_SECTIONS
from .transition import LinearStep, _check_std

__all__ = ["KnownRotation", "LinearDynamics"]


@dataclass(frozen=True, eq=False)
class KnownRotation:
    """Rotation of the coefficients by the known change of the angle of attack, plus a random walk.

    Parameters
    ----------
    basis : numpy.ndarray, shape (O, 2)
        ``M``: the coefficients of ``Q cos alpha`` and ``Q sin alpha``.
    intercept : numpy.ndarray, shape (O,)
        ``c0`` (zero without a subtracted mean).
    std_per_sqrt_s : numpy.ndarray, shape (O,)
        The random walk of what the rotation does not explain (coefficient
        units / sqrt(s)).
    """

    basis: np.ndarray
    intercept: np.ndarray
    std_per_sqrt_s: np.ndarray

    def __post_init__(self):
        m = np.asarray(self.basis, dtype=float)
        o = m.shape[0]
        if m.ndim != 2 or m.shape[1] != 2 or np.asarray(self.intercept).shape != (o,) or np.asarray(self.std_per_sqrt_s).shape != (o,):
            raise ConfigError(f"a rotation model needs basis (O, 2), intercept (O,) and std (O,), got {m.shape}, "
                              f"{np.shape(self.intercept)}, {np.shape(self.std_per_sqrt_s)}")
        _check_std(self.std_per_sqrt_s, "diffusion standard deviations")
        object.__setattr__(self, "_pinv", np.linalg.pinv(m))

    @classmethod
    def fit(cls, coefficients, alpha, speed, std_per_sqrt_s, tolerance=1e-6):
        """Fit ``Lambda = M q + c0`` on a library, and refuse if the fit is not exact.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (M, O)
            Library coefficients.
        alpha, speed : numpy.ndarray, shape (M,)
            Their angles of attack [rad] and speeds [m/s].
        std_per_sqrt_s : numpy.ndarray, shape (O,)
            Random walk of the unexplained part (coefficient units / sqrt(s)).
        tolerance : float
            Largest relative RMS residual of the fit.

        Returns
        -------
        KnownRotation

        Raises
        ------
        ConfigError
            If the coefficients are not affine in ``Q (cos alpha, sin alpha)``
            (the ``speed`` formulation, or a flow that is not potential).
        """
        c = np.asarray(coefficients, dtype=float)
        a, q = np.asarray(alpha, dtype=float), np.asarray(speed, dtype=float)
        design = np.stack([q * np.cos(a), q * np.sin(a), np.ones_like(a)], axis=1)
        sol, *_ = np.linalg.lstsq(design, c, rcond=None)
        resid = np.sqrt(np.mean((design @ sol - c) ** 2)) / max(np.sqrt(np.mean(c**2)), 1e-300)
        if not resid <= tolerance:
            raise ConfigError(
                f"filter.motion = 'rotation' needs POD coefficients linear in Q (cos alpha, sin alpha) (the 'components' "
                f"formulation of a potential flow); the library's relative residual is {resid:.2g}: use 'random_walk'"
            )
        return cls(basis=sol[:2].T.copy(), intercept=sol[2].copy(), std_per_sqrt_s=np.asarray(std_per_sqrt_s, dtype=float))

    def matrix(self, delta):
        """``F`` for a change ``delta`` [rad] of the angle of attack, shape (O, O).

        Parameters
        ----------
        delta : float
            [rad]

        Returns
        -------
        numpy.ndarray, shape (O, O)
        """
        m = np.asarray(self.basis, dtype=float)
        c, s = np.cos(delta), np.sin(delta)
        rot = np.array([[c, -s], [s, c]])
        return np.eye(m.shape[0]) + m @ (rot - np.eye(2)) @ self._pinv

    @fill(step=STEP_SECTIONS)
    def step(self, dt, control=None):
        """Rotate by ``control * dt`` (``control``: the mean rate of change of the angle of attack over the step [rad/s]; None: no turn), then diffuse.

        {step}
        """
        f = self.matrix(0.0 if control is None else float(control) * dt)
        s = np.asarray(self.std_per_sqrt_s, dtype=float)
        c0 = np.asarray(self.intercept, dtype=float)
        return LinearStep(f, c0 - f @ c0, np.diag(s * s * dt))


@dataclass(frozen=True, eq=False)
class LinearDynamics:
    """``Lambda_{k+1} = A Lambda_k + b + w``, ``w ~ N(0, C)``, over a sample interval ``dt``.

    Parameters
    ----------
    matrix : numpy.ndarray, shape (O, O)
        ``A``.
    offset : numpy.ndarray, shape (O,)
        ``b``.
    cov : numpy.ndarray, shape (O, O)
        ``C`` (coefficient units squared).
    dt : float
        The interval the model was fitted at [s].
    """

    matrix: np.ndarray
    offset: np.ndarray
    cov: np.ndarray
    dt: float

    def __post_init__(self):
        a = np.asarray(self.matrix, dtype=float)
        o = a.shape[0]
        if a.shape != (o, o) or np.shape(self.offset) != (o,) or np.shape(self.cov) != (o, o):
            raise ConfigError(f"linear dynamics need A (O, O), b (O,) and C (O, O), got {a.shape}, {np.shape(self.offset)}, {np.shape(self.cov)}")
        if not self.dt > 0 or not np.all(np.isfinite(a)):
            raise ConfigError(f"linear dynamics need a positive interval and a finite matrix, got dt = {self.dt!r}")

    @classmethod
    def fit(cls, coefficients, dt, ridge=0.0):
        """Least squares on consecutive samples: ``[A b] = argmin sum_k |Lambda_{k+1} - A Lambda_k - b|^2``.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (T, O)
            Coefficients at times ``0, dt, 2 dt, ...`` (one trajectory).
        dt : float
            Their interval [s].
        ridge : float
            Tikhonov weight on ``A`` (0: plain least squares), relative to
            the data's second moment.

        Returns
        -------
        LinearDynamics
            ``C`` is the residuals' covariance (divided by T - 1 - (O + 1)).

        Raises
        ------
        ConfigError
            With fewer than O + 3 samples.
        """
        x = np.asarray(coefficients, dtype=float)
        if x.ndim != 2 or x.shape[0] < x.shape[1] + 3:
            raise ConfigError(f"fitting linear dynamics needs at least O + 3 samples of O coefficients, got shape {x.shape}")
        x0 = np.concatenate([x[:-1], np.ones((x.shape[0] - 1, 1))], axis=1)
        gram = x0.T @ x0
        reg = ridge * np.trace(gram[:-1, :-1]) / max(x.shape[1], 1)
        gram[np.arange(x.shape[1]), np.arange(x.shape[1])] += reg
        sol = np.linalg.solve(gram, x0.T @ x[1:])  # (O + 1, O)
        resid = x[1:] - x0 @ sol
        cov = resid.T @ resid / max(resid.shape[0] - x0.shape[1], 1)
        return cls(matrix=sol[:-1].T.copy(), offset=sol[-1].copy(), cov=0.5 * (cov + cov.T), dt=float(dt))

    @fill(step=STEP_SECTIONS)
    def step(self, dt, control=None):
        """The step over ``dt``: ``n = dt / self.dt`` applications of the model.

        For an integer ``n`` the step is exact (``A^n``, the accumulated
        offset and noise); otherwise ``A^n`` comes from the eigenvalues and
        the noise is ``C n`` (first order).

        ``control`` is ignored.

        {step}
        """
        n = dt / self.dt
        a, b, c = (np.asarray(v, dtype=float) for v in (self.matrix, self.offset, self.cov))
        o = a.shape[0]
        k = int(round(n))
        if abs(n - k) <= 1e-9 * max(1.0, n):
            f, off, cov = np.eye(o), np.zeros(o), np.zeros((o, o))
            for _ in range(k):
                f, off, cov = a @ f, a @ off + b, a @ cov @ a.T + c
            return LinearStep(f, off, cov)
        aug = np.eye(o + 1)
        aug[:o, :o], aug[:o, o] = a, b
        lam, vec = np.linalg.eig(aug)
        power = np.real(vec @ np.diag(lam.astype(complex) ** n) @ np.linalg.inv(vec))
        return LinearStep(power[:o, :o], power[:o, o], c * n)

    def to_arrays(self):
        """The arrays (and the interval) that the model file stores.

        Returns
        -------
        dict of numpy.ndarray
            ``matrix``, ``offset``, ``cov`` and ``dt`` (shape (1,)).
        """
        return {"matrix": np.asarray(self.matrix, float), "offset": np.asarray(self.offset, float), "cov": np.asarray(self.cov, float),
                "dt": np.array([float(self.dt)])}

    @classmethod
    def from_arrays(cls, arrays):
        """The model back from :meth:`to_arrays`.

        Parameters
        ----------
        arrays : dict of numpy.ndarray
            As :meth:`to_arrays` returns them.

        Returns
        -------
        LinearDynamics
        """
        return cls(matrix=arrays["matrix"], offset=arrays["offset"], cov=arrays["cov"], dt=float(np.ravel(arrays["dt"])[0]))
