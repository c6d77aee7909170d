"""What is pluggable in the estimation stage, as structural protocols, and what a filter reports.

A filter (:class:`Filter`) assimilates one vector of pairwise pressure
differences at a time and describes its posterior by weighted points
(:class:`PosteriorPoints`: grid nodes, moving nodes, particles or a
Gaussian's fixed quadrature points); a transition model
(:class:`TransitionModel`) is its prior over one time step, in the linear-
Gaussian form ``Lambda' = F Lambda + b + w`` (:class:`LinearStep`); a mapping
(:class:`Mapping`) turns POD coefficients into the flow parameters (alpha, Q).  Implementations satisfy
the protocols by their methods; nothing inherits from them, and no stage
branches on the type of the object it is given.  The built-in filters share
one implementation of the per-sample steps, :class:`RecursiveFilter`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from .._docstrings import fill
from ..errors import ConfigError

__all__ = ["FilterEstimate", "PosteriorPoints", "Filter", "RecursiveFilter", "TransitionModel", "Mapping", "whitened_measurement",
           "check_step"]


@dataclass(frozen=True, eq=False)
class FilterEstimate:
    """Point estimates, spread and consistency of a filter's posterior at one instant.

    Parameters
    ----------
    map : numpy.ndarray, shape (O,)
        Maximum a posteriori coefficients (the thesis' estimate).
    map_node : numpy.ndarray, shape (O,)
        For a grid filter the node with the largest posterior (else ``map``).
    mean : numpy.ndarray, shape (O,)
        Posterior mean.
    cov : numpy.ndarray, shape (O, O)
        Posterior covariance.
    misfit : float
        Smallest chi-square of the whitened residual of the last assimilated
        measurement over the filter's hypotheses; about ``dof`` when the model
        explains the readings, NaN when the last update had no data.
    dof : int
        Independent pressure differences in the last measurement (0 without data).
    on_boundary : bool
        The MAP lies on the boundary of the filter's domain (the flow is
        probably outside the library).
    """

    map: np.ndarray
    map_node: np.ndarray
    mean: np.ndarray
    cov: np.ndarray
    misfit: float = float("nan")
    dof: int = 0
    on_boundary: bool = False


@dataclass(frozen=True, eq=False)
class PosteriorPoints:
    """A filter's posterior as weighted points in coefficient space (what the (alpha, Q) summary reads).

    Parameters
    ----------
    points : numpy.ndarray, shape (P, O)
        Grid nodes, moving-grid nodes, particles or a Gaussian's fixed
        quadrature points.  A filter whose points do not move returns the
        *same* array object every time (the summary then evaluates the
        mapping once); points that move come in a new array.
    weights : numpy.ndarray, shape (P,)
        Probabilities (non-negative, summing to one).
    cell : numpy.ndarray, shape (O, O) or None
        Half-edge vectors (columns) of the cell around each point: each
        point's probability is spread over the cell ``point + cell @ u``,
        ``u`` in [-1, 1]^O; None for point masses (particles, quadrature).
    """

    points: np.ndarray
    weights: np.ndarray
    cell: np.ndarray | None = None


def check_step(dt):
    """Refuse a negative or non-finite time step ``dt`` [s] (every filter's ``predict``)."""
    if not dt >= 0:
        raise ConfigError(f"time step must be non-negative, got {dt!r} s")


def whitened_measurement(model, z, cache=None):
    """The whitener of the outputs that reported, and the whitened measurement (every filter's ``update``).

    Parameters
    ----------
    model : MeasurementModel
        Gives ``n_outputs`` and ``whitener``.
    z : numpy.ndarray, shape (K,) or None
        The model's outputs; NaN entries are missing.
    cache : dict, optional
        The filter's own memo of whiteners by the pattern of missing outputs.

    Returns
    -------
    tuple of numpy.ndarray or None
        ``(W (R, K), W z (R,))``, or None when there is nothing to
        assimilate (``z`` is None or every output is missing).

    Raises
    ------
    ConfigError
        If ``z`` does not have K entries.
    """
    if z is None:
        return None
    z = np.asarray(z, dtype=float)
    if z.shape != (model.n_outputs,):
        raise ConfigError(f"measurement must have {model.n_outputs} outputs, got shape {z.shape}")
    ok = np.isfinite(z)
    key = ok.tobytes()
    w = None if cache is None else cache.get(key)
    if w is None:
        w = model.whitener(ok)
        if cache is not None:
            cache[key] = w
    return (w, w @ np.where(ok, z, 0.0)) if w.shape[0] else None


#: The parameters of every filter's ``predict`` and every transition model's ``step``.
STEP_PARAMETERS = """
Parameters
----------
dt : float
    Time step [s], non-negative.
control : object, optional
    The known input over the step (e.g. the robot's turn rate [rad/s] for
    :class:`~lateralline.estimation.KnownRotation`); transition models
    without an input ignore it.
"""

#: The sections of every transition model's ``step``.
STEP_SECTIONS = STEP_PARAMETERS + """
Returns
-------
LinearStep
    ``F``, ``b`` and ``C`` over the step
    (:class:`~lateralline.estimation.transition.LinearStep`).
"""

#: The sections of every filter's ``update``.
UPDATE_SECTIONS = """
Parameters
----------
z : numpy.ndarray, shape (K,) or None
    The measurement model's outputs (``model.observe`` of one sample's
    readings, e.g. the pairwise pressure differences [Pa]); NaN entries are
    missing.  None (or all missing) skips the update, leaving the posterior
    equal to the prior.

Returns
-------
FilterEstimate
    The posterior's summary after the update (:meth:`estimate`).
"""

#: The sections of every filter's ``from_settings`` (:data:`lateralline.estimation.FILTERS`).
FROM_SETTINGS_SECTIONS = """
Parameters
----------
model : MeasurementModel
    The measurement.
lower, upper : numpy.ndarray, shape (O,)
    The library's coefficient bounds (with the grid margin).
n_points : numpy.ndarray of int, shape (O,)
    Dense-grid nodes per coefficient (also the moving grid's first lattice).
transition : TransitionModel
    Prior over one step.
section : lateralline.scenario.sections.FilterSection
    The scenario's ``filter`` settings (moving-grid and particle settings).
branch : numpy.ndarray, shape (O,), optional
    The side of ``D(Lambda) = D(-Lambda)`` the library occupies (Gaussian filters).
residuals : object, optional
    The likelihood of the whitened residuals (:mod:`~lateralline.estimation.health`;
    Gaussian by default; the Kalman filters are Gaussian by construction).

Returns
-------
Filter
    The filter, at its prior.
"""


#: The parameters of every mapping's ``fit`` but ``progress``: the library it is trained on.
LIBRARY_PARAMETERS = """
Parameters
----------
coefficients : numpy.ndarray, shape (M, O)
    POD coefficients of the library snapshots.
alpha : numpy.ndarray, shape (M,)
    Their angles of attack [rad].
speed : numpy.ndarray, shape (M,)
    Their flow speeds [m/s].
"""


@runtime_checkable
class Filter(Protocol):
    """A recursive Bayesian filter over O POD coefficients."""

    def reset(self, prior=None):
        """Start again from ``prior`` (the filter's own default if None)."""

    @fill(parameters=STEP_PARAMETERS)
    def predict(self, dt, control=None):
        """Propagate the posterior over one step through the transition model (eq. 2.12).

        {parameters}
        """

    @fill(sections=UPDATE_SECTIONS)
    def update(self, z) -> FilterEstimate:
        """Assimilate one measurement vector: multiply the prior by its likelihood (eq. 2.10-2.11).

        {sections}
        """

    def estimate(self) -> FilterEstimate:
        """The current posterior's summary."""

    def posterior_points(self) -> PosteriorPoints:
        """The current posterior as weighted points."""


class RecursiveFilter:
    """What the built-in filters share: :meth:`predict`, :meth:`update` and :meth:`estimate`, written once.

    A subclass sets ``model`` (its :class:`~lateralline.sensors.MeasurementModel`)
    and ``transition`` (its :class:`TransitionModel`) by calling
    ``RecursiveFilter.__init__`` and implements, besides ``reset`` and
    ``posterior_points`` of the :class:`Filter` protocol:

    * ``_propagate(step)``: the prediction through one
      :class:`~lateralline.estimation.transition.LinearStep`;
    * ``_assimilate(w, zw, available)``: the update by the whitener ``w``
      (R, K) of the outputs that reported (``available``, shape (K,)) and the
      whitened measurement ``zw`` (R,); it returns the misfit, the smallest
      chi-square of the whitened residual over the filter's hypotheses;
    * ``_summary()``: ``(map, map_node, mean, cov, on_boundary)`` of the
      current posterior (:class:`FilterEstimate`).

    New filters need not inherit from it: :class:`Filter` is the contract.

    Parameters
    ----------
    model : MeasurementModel
        Predicts the outputs of coefficients and whitens their residuals.
    transition : TransitionModel
        Prior over one step.

    Attributes
    ----------
    misfit_ : float
        The misfit of the last update (NaN if it had no data).
    dof_ : int
        Independent outputs of the last update (rows of the model's whitener; 0 without data).
    """

    def __init__(self, model, transition):
        self.model = model
        self.transition = transition
        self._whiteners = {}

    @fill(parameters=STEP_PARAMETERS)
    def predict(self, dt, control=None):
        """Propagate the posterior over the transition model's step over ``dt`` (:meth:`Filter.predict`).

        {parameters}

        Returns
        -------
        numpy.ndarray or None
            What the filter's propagation returns: the dense grid's prior
            density (:class:`~lateralline.estimation.GridBayesFilter`), None
            for the others.
        """
        check_step(dt)
        return self._propagate(self.transition.step(dt, control))

    @fill(sections=UPDATE_SECTIONS)
    def update(self, z):
        """Whiten ``z`` (:func:`whitened_measurement`), assimilate it and record its misfit and dof (:meth:`Filter.update`).

        {sections}
        """
        self.misfit_, self.dof_ = float("nan"), 0
        data = whitened_measurement(self.model, z, self._whiteners)
        if data is not None:
            w, zw = data
            self.misfit_ = self._assimilate(w, zw, np.isfinite(z))
            self.dof_ = int(w.shape[0])
        return self.estimate()

    def estimate(self):
        """MAP, mean, covariance and the last update's misfit of the current posterior.

        Returns
        -------
        FilterEstimate
            ``on_boundary`` is True when the MAP lies on the edge of the
            filter's domain: the edge of a fixed grid, outside the library's
            bounds for the others.
        """
        map_, node, mean, cov, edge = self._summary()
        return FilterEstimate(map=map_, map_node=node, mean=mean, cov=cov, misfit=self.misfit_, dof=self.dof_, on_boundary=edge)


@runtime_checkable
class TransitionModel(Protocol):
    """The prior of the coefficients over one step, ``Pr(Lambda(t) | Lambda(t - dt))`` (eq. 2.12).

    Every transition model is linear-Gaussian over a step: ``Lambda(t) =
    F Lambda(t - dt) + b + w``, ``w ~ N(0, C)``; grid filters propagate
    densities with :meth:`LinearStep.propagate
    <lateralline.estimation.transition.LinearStep.propagate>`, Gaussian and
    particle filters use ``F``, ``b`` and ``C`` directly.
    """

    @fill(step=STEP_SECTIONS)
    def step(self, dt, control=None):
        """The step over ``dt`` seconds.

        {step}
        """


@runtime_checkable
class Mapping(Protocol):
    """POD coefficients to flow parameters, fitted on a library; stored as plain arrays.

    Attributes
    ----------
    kind : str
        The registry name (:data:`lateralline.estimation.MAPPINGS`).
    n_inputs_ : int
        Number of coefficients O it takes (after ``fit``).
    """

    kind: str

    @classmethod
    def from_settings(cls, section, hidden=None):
        """An unfitted mapping for a scenario's ``mapping`` section.

        Parameters
        ----------
        section : lateralline.scenario.sections.MappingSection
            The training settings.
        hidden : int, optional
            Replaces ``section.hidden`` (networks only).

        Returns
        -------
        Mapping
        """

    @fill(library=LIBRARY_PARAMETERS)
    def fit(self, coefficients, alpha, speed, progress=None):
        """Train on a library; returns ``self``.

        {library}
        progress : callable, optional
            ``progress(k, n)`` during training.

        Returns
        -------
        Mapping
        """

    def predict(self, coefficients):
        """``(alpha [rad], speed [m/s])`` of coefficients of shape (..., O), each shape (...)."""

    def to_arrays(self):
        """``(arrays, attrs)``: float arrays and number/string attributes that :meth:`from_arrays` restores."""

    @classmethod
    def from_arrays(cls, arrays, attrs):
        """The fitted mapping back from :meth:`to_arrays`.

        Parameters
        ----------
        arrays : dict of numpy.ndarray
            As :meth:`to_arrays` returns them.
        attrs : dict
            As :meth:`to_arrays` returns them.

        Returns
        -------
        Mapping
        """
