"""Pressure sensors on the body and the pairwise pressure-difference measurement.

Measurement (thesis eq. 2.5-2.8): each sensor reads the quasi-steady gauge
pressure plus Gaussian noise; the measurement vector holds all N(N-1)/2
differences ``p_i - p_j`` (i < j, sensors in counter-clockwise order).

The modules: :mod:`~lateralline.sensors.layout` (positions, pairs),
:mod:`~lateralline.sensors.noise` (Gaussian noise, whiteners),
:mod:`~lateralline.sensors.pressure` (the thesis' measurement) and
:mod:`~lateralline.sensors.linear` (measurement models for real, viscous
data, linear in the coefficients: velocity probes and pressure taps of a
joint (u, v, p) POD).  This package holds the :class:`MeasurementModel`
protocol and re-exports the rest.

Model prediction (eq. 2.9, 2.11): the velocity at a sensor is affine in the
POD coefficients ``Lambda``, so with ``L = [1, Lambda]``::

    p_i - p_j = rho/2 (|w_j|^2 - |w_i|^2) = L^T A_ij L,

a quadratic form evaluated exactly (:class:`PressureDifferences`, one
:class:`MeasurementModel`: what every filter uses of a measurement).  Without a
subtracted mean the forms are homogeneous, hence ``D(Lambda) = D(-Lambda)``.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

from .layout import SensorLayout, difference_matrix, pair_indices, reporting_sensors
from .linear import LinearSensors, PressureTaps, QuadraticTaps, VelocityProbes
from .noise import NoiseModel
from .pressure import PressureDifferences

__all__ = [
    "SensorLayout", "NoiseModel", "MeasurementModel", "PressureDifferences", "pair_indices", "difference_matrix",
    "reporting_sensors", "LinearSensors", "VelocityProbes", "PressureTaps", "QuadraticTaps",
]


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
