"""What is pluggable in the estimation stage, as structural protocols, and what a filter reports.

A filter (:class:`Filter`) assimilates one vector of pairwise pressure
differences at a time and describes its posterior by weighted points
(:class:`PosteriorPoints`: grid nodes, moving nodes, particles or a
Gaussian's fixed quadrature points); a transition model
(:class:`TransitionModel`) is its prior over one time step, in the linear-
Gaussian form ``Lambda' = F Lambda + b + w`` (:class:`LinearStep`); a mapping
(:class:`Mapping`) turns POD coefficients into the flow parameters (alpha, Q).  Implementations satisfy
the protocols by their methods; nothing inherits from them, and no stage
branches on the type of the object it is given.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import ConfigError

__all__ = ["FilterEstimate", "PosteriorPoints", "Filter", "TransitionModel", "Mapping", "whitened_measurement", "check_step"]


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


@runtime_checkable
class Filter(Protocol):
    """A recursive Bayesian filter over O POD coefficients."""

    def reset(self, prior=None):
        """Start again from ``prior`` (the filter's own default if None)."""

    def predict(self, dt, control=None):
        """Propagate the posterior over one step.

        Parameters
        ----------
        dt : float
            Time step [s], non-negative.
        control : object, optional
            The transition model's known input over the step (e.g. a turn rate [rad/s]).
        """

    def update(self, z) -> FilterEstimate:
        """Assimilate pairwise differences ``z`` [Pa] (shape (K,), NaN missing; None skips the update)."""

    def estimate(self) -> FilterEstimate:
        """The current posterior's summary."""

    def posterior_points(self) -> PosteriorPoints:
        """The current posterior as weighted points."""


@runtime_checkable
class TransitionModel(Protocol):
    """The prior of the coefficients over one step, ``Pr(Lambda(t) | Lambda(t - dt))`` (eq. 2.12).

    Every transition model is linear-Gaussian over a step: ``Lambda(t) =
    F Lambda(t - dt) + b + w``, ``w ~ N(0, C)``; grid filters propagate
    densities with :meth:`LinearStep.propagate
    <lateralline.estimation.transition.LinearStep.propagate>`, Gaussian and
    particle filters use ``F``, ``b`` and ``C`` directly.
    """

    def step(self, dt, control=None):
        """The step over ``dt`` seconds.

        Parameters
        ----------
        dt : float
            Time step [s], non-negative.
        control : float or numpy.ndarray, optional
            The known input over the step (e.g. the robot's turn rate
            [rad/s] for :class:`~lateralline.estimation.KnownRotation`);
            models without an input ignore it.

        Returns
        -------
        lateralline.estimation.transition.LinearStep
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

    def fit(self, coefficients, alpha, speed, progress=None):
        """Train on a library; returns ``self``.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (M, O)
            POD coefficients of the library snapshots.
        alpha : numpy.ndarray, shape (M,)
            Their angles of attack [rad].
        speed : numpy.ndarray, shape (M,)
            Their flow speeds [m/s].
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
