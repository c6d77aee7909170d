"""Gaussian filters over POD coefficients: the Kalman filter, the (iterated) extended and the unscented Kalman filter.

All three keep a mean and a covariance, predict exactly through the linear-
Gaussian transition (``m = F m + b``, ``P = F P F^T + C``) and weigh the
measurement in whitened form ``y = W z`` (the model's whitener ``W`` for
the outputs that reported, so missing readings need no special case), with
unit noise.  They differ in the update:

* :class:`KalmanFilter`: one linearisation at the prior mean, exact when
  the measurement model is affine (checked when it is built);
* :class:`ExtendedKalmanFilter`: Gauss-Newton iterations of the
  linearisation at the updated mean (the iterated EKF), with the model's
  analytic Jacobian (the pressure differences are quadratic forms);
* :class:`UnscentedKalmanFilter`: the scaled unscented transform (2O + 1
  sigma points).

The pressure differences cannot tell ``Lambda`` from ``-Lambda`` when no
mean was subtracted (``D(Lambda) = D(-Lambda)``); given ``branch``, a unit
vector along the library's coefficients, the mean is reflected back when it
crosses to the other side.  Their posterior points (for the (alpha, Q)
summary) are a fixed set of 512 standard-normal points with exactly zero
mean and unit covariance, scaled by the covariance's Cholesky factor.
"""

from __future__ import annotations

import numpy as np

from .._docstrings import fill
from ..errors import ConfigError
from ..sensors import MeasurementModel
from .base import FROM_SETTINGS_SECTIONS, PosteriorPoints, RecursiveFilter
from .grid import check_bounds

__all__ = ["KalmanFilter", "ExtendedKalmanFilter", "UnscentedKalmanFilter", "standard_points"]

_POINTS = {}


def standard_points(o, n=512):
    """``n`` fixed points in O dimensions with sample mean exactly 0 and sample covariance exactly I.

    Parameters
    ----------
    o : int
        Dimension O.
    n : int
        Number of points (even).

    Returns
    -------
    numpy.ndarray, shape (n, O)
        Antithetic normal draws (seed 0), whitened by their own sample covariance.
    """
    if (o, n) not in _POINTS:
        half = np.random.default_rng(0).standard_normal((n // 2, o))
        u = np.concatenate([half, -half])
        cov = u.T @ u / u.shape[0]
        _POINTS[(o, n)] = u @ np.linalg.inv(np.linalg.cholesky(cov)).T
    return _POINTS[(o, n)]


def _sqrt_psd(p):
    """A square root ``L`` with ``L L^T = p`` for a symmetric positive semi-definite ``p``."""
    try:
        return np.linalg.cholesky(p)
    except np.linalg.LinAlgError:
        lam, vec = np.linalg.eigh(0.5 * (p + p.T))
        return vec * np.sqrt(np.maximum(lam, 0.0))


class _Gaussian(RecursiveFilter):
    """Mean, covariance, prediction, branch, estimate and posterior points shared by the Gaussian filters.

    Each filter implements ``_gaussian_update(w, yw)``: the mean and covariance after the whitened measurement ``yw = W z``.
    """

    def __init__(self, model: MeasurementModel, lower, upper, transition, branch=None):
        super().__init__(model, transition)
        self.lower_, self.upper_ = check_bounds(model, lower, upper)
        self.branch = None if branch is None else np.asarray(branch, dtype=float) / np.linalg.norm(branch)
        self.reset()

    @classmethod
    @fill(sections=FROM_SETTINGS_SECTIONS)
    def from_settings(cls, model, lower, upper, n_points, transition, section, branch=None, residuals=None):
        """The Gaussian filter over the bounds' moments on the library's ``branch`` (Gaussian by construction: ``residuals`` unused).

        {sections}
        """
        return cls(model, lower, upper, transition, branch=branch)

    def reset(self, prior=None):
        """Start again from ``prior = (mean, cov)``, or the uniform density over the bounds' moments.

        Parameters
        ----------
        prior : tuple of numpy.ndarray, optional
            Mean (O,) and covariance (O, O).
        """
        o = self.model.n_modes
        if prior is None:
            mean = 0.5 * (self.lower_ + self.upper_)
            cov = np.diag((self.upper_ - self.lower_) ** 2 / 12.0)
        else:
            mean, cov = (np.asarray(a, dtype=float) for a in prior)
            if mean.shape != (o,) or cov.shape != (o, o) or np.any(np.linalg.eigvalsh(0.5 * (cov + cov.T)) < 0):
                raise ConfigError(f"a Gaussian prior needs a mean of shape ({o},) and a positive semi-definite {o} x {o} covariance")
        self.mean_, self.cov_ = mean.copy(), 0.5 * (cov + cov.T)
        self.misfit_, self.dof_ = float("nan"), 0
        self._points = None

    def _propagate(self, step):
        """``m = F m + b``, ``P = F P F^T + C`` through ``step``."""
        f = step.matrix
        self.mean_ = f @ self.mean_ + step.offset
        p = f @ self.cov_ @ f.T + step.cov
        self.cov_ = 0.5 * (p + p.T)
        self._points = None

    def _assimilate(self, w, yw, available):
        """The filter's Gaussian update, the mean reflected onto ``branch``; returns the misfit at the mean."""
        self._gaussian_update(w, yw)
        if self.branch is not None and self.branch @ self.mean_ < 0:
            self.mean_ = -self.mean_
        r = w @ self.model.predict(self.mean_) - yw
        self._points = None
        return float(r @ r)

    @staticmethod
    def _gain_update(mean, cov, hw, innovation):
        """Kalman update with a whitened (unit-noise) linear measurement ``hw``; Joseph form."""
        s = hw @ cov @ hw.T + np.eye(hw.shape[0])
        gain = np.linalg.solve(s, hw @ cov).T
        ikh = np.eye(cov.shape[0]) - gain @ hw
        p = ikh @ cov @ ikh.T + gain @ gain.T
        return mean + gain @ innovation, 0.5 * (p + p.T)

    def _summary(self):
        """The mean (also the MAP of a Gaussian) and the covariance; on the boundary: the mean outside the bounds."""
        m = self.mean_.copy()
        out = bool(np.any(m < self.lower_) or np.any(m > self.upper_))
        return m, m.copy(), m.copy(), self.cov_.copy(), out

    def posterior_points(self):
        """512 fixed standard-normal points scaled by the covariance, equal weights, point masses.

        Returns
        -------
        PosteriorPoints
        """
        if self._points is None:
            u = standard_points(self.mean_.size)
            self._points = PosteriorPoints(self.mean_ + u @ _sqrt_psd(self.cov_).T, np.full(u.shape[0], 1.0 / u.shape[0]))
        return self._points


class KalmanFilter(_Gaussian):
    """The Kalman filter: exact for an affine measurement model (a linear pressure-tap or velocity-probe model).

    It uses only the model's ``predict``, ``jacobian`` and ``whitener``:
    ``z = predict(m) + jacobian(m) (Lambda - m)`` holds exactly for an
    affine model, which is checked at three points of the bounds when the
    filter is built.

    Parameters
    ----------
    model : MeasurementModel
        Affine in the coefficients.
    lower, upper : array_like, shape (O,)
        Bounds of the library's coefficients: the default prior is the
        uniform density over them (its mean and covariance).
    transition : TransitionModel
        Prior over one step.
    branch : array_like, shape (O,), optional
        Keep the mean on the side ``branch . Lambda > 0`` (for models with
        ``D(Lambda) = D(-Lambda)``).

    Raises
    ------
    ConfigError
        If the model is not affine over the bounds.
    """

    def __init__(self, model: MeasurementModel, lower, upper, transition, branch=None):
        super().__init__(model, lower, upper, transition, branch)
        lo, hi = self.lower_, self.upper_
        c = 0.5 * (lo + hi)
        z0, jac = model.predict(c), model.jacobian(c)
        for x in (lo, hi, lo + np.array([0.25, 0.75] * lo.size)[: lo.size] * (hi - lo)):
            pred = model.predict(x)
            if np.abs(pred - z0 - jac @ (x - c)).max() > 1e-9 * max(1.0, np.abs(pred).max()):
                raise ConfigError("filter.kind = 'kalman' needs a measurement model linear in the coefficients; "
                                  "the pressure differences are quadratic: use 'ekf', 'ukf', 'particle' or a grid")

    def _gaussian_update(self, w, yw):
        hw = w @ self.model.jacobian(self.mean_)
        innovation = yw - w @ self.model.predict(self.mean_)
        self.mean_, self.cov_ = self._gain_update(self.mean_, self.cov_, hw, innovation)


class ExtendedKalmanFilter(_Gaussian):
    """The iterated extended Kalman filter, with the measurement's analytic Jacobian.

    Each update takes Gauss-Newton steps on the posterior mode of the
    linearised problem (Bell & Cathey 1993): relinearise at the latest
    iterate until the step is below 1e-9 of the prior's standard deviation
    or ``iterations`` are done (one iteration is the plain EKF).

    Parameters
    ----------
    model : MeasurementModel
        Any differentiable measurement model (``jacobian``).
    lower, upper : array_like, shape (O,)
        Bounds of the library's coefficients (the default prior).
    transition : TransitionModel
        Prior over one step.
    branch : array_like, shape (O,), optional
        Keep the mean on the side ``branch . Lambda > 0``.
    iterations : int
        Largest number of linearisations per update.
    """

    def __init__(self, model: MeasurementModel, lower, upper, transition, branch=None, iterations=10):
        if iterations < 1:
            raise ConfigError(f"the EKF needs at least one iteration, got {iterations}")
        self.iterations = int(iterations)
        super().__init__(model, lower, upper, transition, branch)

    def _gaussian_update(self, w, yw):
        m0, p0 = self.mean_, self.cov_
        x = m0.copy()
        tol = 1e-9 * np.sqrt(np.diag(p0)).max()
        for _ in range(self.iterations):
            hw = w @ self.model.jacobian(x)
            innovation = yw - w @ self.model.predict(x) - hw @ (m0 - x)
            new, p = self._gain_update(m0, p0, hw, innovation)
            done = np.abs(new - x).max() <= tol
            x = new
            if done:
                break
        self.mean_, self.cov_ = x, p


class UnscentedKalmanFilter(_Gaussian):
    """The unscented Kalman filter (scaled sigma points, Wan & van der Merwe 2000).

    Parameters
    ----------
    model : MeasurementModel
        Any measurement model (only ``predict`` and ``whitener``).
    lower, upper : array_like, shape (O,)
        Bounds of the library's coefficients (the default prior).
    transition : TransitionModel
        Prior over one step (linear: predicted exactly).
    branch : array_like, shape (O,), optional
        Keep the mean on the side ``branch . Lambda > 0``.
    alpha, beta, kappa : float
        Sigma-point spread, prior-knowledge and secondary scaling
        (defaults 1, 2 and ``3 - O`` floored at 0: for O <= 3 the sigma
        points match the fourth moments of a Gaussian).
    """

    def __init__(self, model: MeasurementModel, lower, upper, transition, branch=None, alpha=1.0, beta=2.0, kappa=None):
        o = model.n_modes
        kappa = max(3.0 - o, 0.0) if kappa is None else float(kappa)
        lam = alpha**2 * (o + kappa) - o
        if not o + lam > 0:
            raise ConfigError(f"unscented transform needs alpha^2 (O + kappa) > 0, got alpha={alpha!r}, kappa={kappa!r}")
        self.scale = o + lam
        self.wm = np.full(2 * o + 1, 0.5 / self.scale)
        self.wc = self.wm.copy()
        self.wm[0] = lam / self.scale
        self.wc[0] = lam / self.scale + 1.0 - alpha**2 + beta
        super().__init__(model, lower, upper, transition, branch)

    def sigma_points(self, mean, cov):
        """The 2O + 1 sigma points of ``(mean, cov)``, shape (2O + 1, O): the mean, then +- the scaled Cholesky columns.

        Parameters
        ----------
        mean : numpy.ndarray, shape (O,)
        cov : numpy.ndarray, shape (O, O)

        Returns
        -------
        numpy.ndarray, shape (2O + 1, O)
        """
        root = _sqrt_psd(self.scale * cov).T  # rows: scaled square-root columns
        return np.concatenate([mean[None, :], mean + root, mean - root])

    def _gaussian_update(self, w, yw):
        x = self.sigma_points(self.mean_, self.cov_)
        y = self.model.predict(x) @ w.T  # (2O+1, R)
        ybar = self.wm @ y
        dy, dx = y - ybar, x - self.mean_
        s = (dy * self.wc[:, None]).T @ dy + np.eye(w.shape[0])
        pxy = (dx * self.wc[:, None]).T @ dy
        gain = np.linalg.solve(s, pxy.T).T
        p = self.cov_ - gain @ s @ gain.T
        self.mean_ = self.mean_ + gain @ (yw - ybar)
        self.cov_ = 0.5 * (p + p.T)
