"""The filter classes by ``filter.kind`` (the names of :data:`lateralline.scenario.CHOICES`), each built from a scenario's settings.

Every class has the same ``from_settings(model, lower, upper, n_points,
transition, section, branch=None, residuals=None)``;
:meth:`lateralline.estimation.OfflineModel.make_filter` is the one caller, and
``lateralline.testing.check_filter`` runs the conformance checks on each.
"""

from __future__ import annotations

from .grid import GridBayesFilter
from .kalman import ExtendedKalmanFilter, KalmanFilter, UnscentedKalmanFilter
from .particle import ParticleFilter
from .pointmass import MovingGridFilter

__all__ = ["FILTERS", "make_filter"]

#: ``filter.kind`` -> filter class (its ``from_settings`` builds it from a ``filter`` section).
FILTERS = {
    "grid": GridBayesFilter,
    "moving_grid": MovingGridFilter,
    "particle": ParticleFilter,
    "ukf": UnscentedKalmanFilter,
    "ekf": ExtendedKalmanFilter,
    "kalman": KalmanFilter,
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
    return FILTERS[kind].from_settings(model, lower, upper, n_points, transition, section, branch, residuals)
