"""Conformance checks for recursive filters: what every filter of :data:`lateralline.estimation.FILTERS` must satisfy.

:func:`check_filter` builds a filter class by its ``from_settings`` on a
linear-Gaussian problem (two coefficients, four linear sensors with Gaussian
noise, a random walk) and checks that

* ``reset`` is repeatable: two runs over the same measurements after a reset
  give the same estimates (a filter that draws random numbers keeps its
  generator in ``rng``; the checks seed it the same before each run);
* a missing measurement (None, or every output NaN) skips the update: the
  posterior is the prior, with no degrees of freedom and a NaN misfit;
* a prediction over ``dt = 0`` changes nothing;
* the posterior's weights are non-negative and sum to one;
* the posterior mean and standard deviations equal, within ``tolerance``
  posterior standard deviations, those of the Kalman filter written out here
  in information form from a flat prior (the exact posterior of a linear-
  Gaussian model), sample by sample.

A new filter is tested by one line: ``check_filter(MyFilter)``.
"""

from __future__ import annotations

import numpy as np

from .estimation import RandomWalk, run_filter
from .scenario.sections import FilterSection
from .sensors import LinearSensors

__all__ = ["check_filter", "linear_gaussian_problem", "reference_kalman"]


def linear_gaussian_problem(n_samples=12, dt=0.1, seed=0):
    """A two-coefficient linear-Gaussian tracking problem: sensors, random walk, a true path and its noisy readings.

    Parameters
    ----------
    n_samples : int
        Number of samples T.
    dt : float
        Sample interval [s].
    seed : int
        Seeds the sensor rows, the true path and the noise.

    Returns
    -------
    dict
        ``model`` (a :class:`~lateralline.sensors.LinearSensors` of 4 readings),
        ``transition`` (a :class:`~lateralline.estimation.RandomWalk`),
        ``lower``, ``upper`` (O,) the coefficient bounds, ``readings`` (T, 4),
        ``truth`` (T, O), ``dt`` [s].
    """
    rng = np.random.default_rng(seed)
    rows = np.column_stack([rng.normal(size=4), rng.normal(size=(4, 2))])
    sigma = 0.2
    std = np.array([0.4, 0.3])
    truth = np.cumsum(np.vstack([[0.3, -0.2], std * np.sqrt(dt) * rng.normal(size=(n_samples - 1, 2))]), axis=0)
    readings = truth @ rows[:, 1:].T + rows[:, 0] + sigma * rng.normal(size=(n_samples, 4))
    return {
        "model": LinearSensors(rows, sigma),
        "transition": RandomWalk(std),
        "lower": np.full(2, -3.0),
        "upper": np.full(2, 3.0),
        "readings": readings,
        "truth": truth,
        "dt": float(dt),
    }


def reference_kalman(rows, sigma, std, readings, dt):
    """The exact posterior of a linear-Gaussian random walk from a flat prior: the Kalman filter in information form.

    Parameters
    ----------
    rows : numpy.ndarray, shape (N, 1 + O)
        ``reading = rows @ [1, c]``.
    sigma : numpy.ndarray, shape (N,)
        Noise standard deviation of each reading.
    std : numpy.ndarray, shape (O,)
        Random-walk standard deviation per sqrt(s).
    readings : numpy.ndarray, shape (T, N)
        The readings.
    dt : float
        Sample interval [s].

    Returns
    -------
    mean : numpy.ndarray, shape (T, O)
    cov : numpy.ndarray, shape (T, O, O)
    """
    h, offset = rows[:, 1:], rows[:, 0]
    rinv = np.diag(1.0 / np.asarray(sigma, float) ** 2)
    info, vec, m = np.zeros((h.shape[1],) * 2), np.zeros(h.shape[1]), None  # flat prior: no information
    means, covs = [], []
    for k, r in enumerate(readings):
        if k:  # predict: P <- P + Q dt, in covariance form
            p = np.linalg.inv(info) + np.diag(np.asarray(std) ** 2 * dt)
            info, vec = np.linalg.inv(p), np.linalg.solve(p, m)
        info = info + h.T @ rinv @ h
        vec = vec + h.T @ rinv @ (r - offset)
        m = np.linalg.solve(info, vec)
        means.append(m)
        covs.append(np.linalg.inv(info))
    return np.array(means), np.array(covs)


def _record(filt, est):
    w = filt.posterior_points().weights
    return {"mean": est.mean, "cov": est.cov, "weight_sum": w.sum(), "weight_min": w.min()}


def _same(a, b, what, name):
    for key in a:
        if not np.allclose(a[key], b[key], rtol=1e-9, atol=1e-12, equal_nan=True):
            raise AssertionError(f"{name}: {what} changed {key}")


def check_filter(cls, section=None, n_points=151, tolerance=0.2, seed=0):
    """Run the conformance checks on one filter class; raise AssertionError naming the first check that fails.

    Parameters
    ----------
    cls : type
        A filter class with ``from_settings`` (a value of :data:`lateralline.estimation.FILTERS`).
    section : lateralline.scenario.sections.FilterSection, optional
        Its settings (the defaults if None).
    n_points : int
        Dense-grid nodes per coefficient (and the moving grid's first lattice).
    tolerance : float
        Largest difference from the reference Kalman filter, in posterior
        standard deviations (means) and relative (standard deviations).
    seed : int
        Seeds the problem and the generator of a filter that draws random numbers.

    Returns
    -------
    dict of str to float
        What was measured: ``mean_error_sd`` and ``sd_error`` (largest over the
        samples after the third), ``weight_sum_error``.

    Raises
    ------
    AssertionError
        If a check fails (the message names the class and the check).
    """
    name = cls.__name__
    prob = linear_gaussian_problem(seed=seed)
    model, transition, dt = prob["model"], prob["transition"], prob["dt"]
    filt = cls.from_settings(
        model,
        prob["lower"],
        prob["upper"],
        np.full(2, n_points),
        transition,
        section or FilterSection(),
        branch=None,
        residuals=None,
    )
    z = [model.observe(r) for r in prob["readings"]]

    def run():
        if hasattr(filt, "rng"):
            filt.rng = np.random.default_rng(seed)
        return run_filter(filt, z, dt, record=_record)

    first, second = run(), run()
    _same(first, second, "a second run after reset", name)

    prior = _record(filt, filt.estimate())
    for missing in (None, np.full(model.n_outputs, np.nan)):
        est = filt.update(missing)
        if est.dof != 0 or not np.isnan(est.misfit):
            raise AssertionError(f"{name}: a missing measurement reported dof {est.dof}, misfit {est.misfit}")
        _same(prior, _record(filt, est), "a missing measurement", name)
    filt.predict(0.0)
    _same(prior, _record(filt, filt.estimate()), "a prediction over dt = 0", name)

    weight_error = float(np.max(np.abs(first["weight_sum"] - 1.0)))
    if weight_error > 1e-9 or np.min(first["weight_min"]) < 0:
        raise AssertionError(
            f"{name}: posterior weights sum to 1 within {weight_error:.2g}, smallest {np.min(first['weight_min'])}"
        )

    mean, cov = reference_kalman(model.rows, model.sigma, transition.std_per_sqrt_s, prob["readings"], dt)
    sd = np.sqrt(np.diagonal(cov, axis1=1, axis2=2))[3:]
    mean_error = float(np.max(np.abs(first["mean"][3:] - mean[3:]) / sd))
    sd_error = float(np.max(np.abs(np.sqrt(np.diagonal(first["cov"], axis1=1, axis2=2))[3:] / sd - 1.0)))
    if mean_error > tolerance or sd_error > tolerance:
        raise AssertionError(
            f"{name}: differs from the Kalman filter by {mean_error:.3f} sd in the mean and "
            f"{100 * sd_error:.1f} % in the standard deviations (tolerance {tolerance})"
        )
    return {"mean_error_sd": mean_error, "sd_error": sd_error, "weight_sum_error": weight_error}
