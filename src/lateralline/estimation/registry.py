"""The filters by ``filter.kind`` (the names of :data:`lateralline.scenario.CHOICES`), each built from a scenario's settings.

Every entry has ``from_settings(model, lower, upper, n_points, transition,
section, branch=None)``; :meth:`lateralline.estimation.OfflineModel.make_filter`
is the one caller.
"""

from __future__ import annotations

import numpy as np

from .grid import GridBayesFilter
from .kalman import ExtendedKalmanFilter, KalmanFilter, UnscentedKalmanFilter
from .particle import ParticleFilter
from .pointmass import MovingGridFilter, default_moving_points

__all__ = ["FILTERS", "make_filter"]


def _grid(model, lower, upper, n_points, transition, section, branch, residuals):
    return GridBayesFilter(model, lower, upper, n_points, transition, residuals=residuals)


def _moving(model, lower, upper, n_points, transition, section, branch, residuals):
    n = section.moving_points or default_moving_points(model.n_modes)
    return MovingGridFilter(model, lower, upper, transition, n_points=n, init_points=int(np.max(n_points)),
                            sigma_factor=section.sigma_factor, residuals=residuals)


def _particle(model, lower, upper, n_points, transition, section, branch, residuals):
    return ParticleFilter(model, lower, upper, transition, np.random.default_rng(section.seed), n_particles=section.particles,
                          roughening=section.roughening, residuals=residuals)


def _gaussian(cls):
    def build(model, lower, upper, n_points, transition, section, branch, residuals):
        return cls(model, lower, upper, transition, branch=branch)  # Gaussian by construction: residuals unused
    return build


#: ``filter.kind`` -> builder ``(model, lower, upper, n_points, transition, section, branch, residuals) -> Filter``.
FILTERS = {
    "grid": _grid,
    "moving_grid": _moving,
    "particle": _particle,
    "ukf": _gaussian(UnscentedKalmanFilter),
    "ekf": _gaussian(ExtendedKalmanFilter),
    "kalman": _gaussian(KalmanFilter),
}


def make_filter(kind, model, lower, upper, n_points, transition, section, branch=None, residuals=None):
    """The filter of kind ``kind`` over the bounds, with the settings of a ``filter`` section.

    Parameters
    ----------
    kind : str
        A key of :data:`FILTERS`.
    model : MeasurementModel
        The measurement.
    lower, upper : numpy.ndarray, shape (O,)
        The library's coefficient bounds (with the grid margin).
    n_points : numpy.ndarray of int, shape (O,)
        Dense-grid nodes per coefficient (also the moving grid's first lattice).
    transition : TransitionModel
        Prior over one step.
    section : lateralline.scenario.sections.FilterSection
        Moving-grid and particle settings.
    branch : numpy.ndarray, shape (O,), optional
        The side of ``D(Lambda) = D(-Lambda)`` the library occupies (Gaussian filters).
    residuals : object, optional
        The likelihood of the whitened residuals (:mod:`~lateralline.estimation.health`;
        Gaussian by default; the Kalman filters are Gaussian by construction).

    Returns
    -------
    Filter
    """
    return FILTERS[kind](model, lower, upper, n_points, transition, section, branch, residuals)
