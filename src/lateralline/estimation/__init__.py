"""Pressures to coefficients to (alpha, Q): recursive Bayesian filters, transition models, mappings, live estimation."""

from .base import Filter, FilterEstimate, Mapping, PosteriorPoints, RecursiveFilter, TransitionModel
from .dynamics import KnownRotation, LinearDynamics
from .grid import GridBayesFilter
from .kalman import ExtendedKalmanFilter, KalmanFilter, UnscentedKalmanFilter
from .particle import ParticleFilter
from .pointmass import MovingGridFilter
from .registry import FILTERS
from .interpolation import InterpolationMapping
from .live import MISFIT_PROBABILITY, Estimate, Estimator, LiveModel
from .model import OfflineModel
from .calibration import SensorCalibration, calibrate
from .mapping import FittedMapping, check_representable, pod_fingerprint, rmse_report
from .mlp import MLPMapping
from .parameters import ParameterPosterior, ParameterSummary
from .transition import LinearStep, RandomWalk, Static

#: The mappings by ``mapping.kind`` (the names of :data:`lateralline.scenario.CHOICES`).
MAPPINGS = {"mlp": MLPMapping, "interpolation": InterpolationMapping}

__all__ = [
    "Filter", "FilterEstimate", "PosteriorPoints", "Mapping", "TransitionModel", "RecursiveFilter",
    "GridBayesFilter", "MovingGridFilter", "ParticleFilter", "KalmanFilter", "ExtendedKalmanFilter", "UnscentedKalmanFilter",
    "FILTERS", "LinearStep", "RandomWalk", "Static", "KnownRotation", "LinearDynamics",
    "FittedMapping", "MLPMapping", "InterpolationMapping", "MAPPINGS", "check_representable", "pod_fingerprint", "rmse_report",
    "ParameterPosterior", "ParameterSummary",
    "Estimator", "Estimate", "LiveModel", "MISFIT_PROBABILITY", "OfflineModel", "SensorCalibration", "calibrate",
]
