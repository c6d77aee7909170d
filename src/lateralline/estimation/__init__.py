"""Pressures to coefficients to (alpha, Q): recursive Bayesian filters, transition models, mappings, live estimation."""

from .base import Filter, FilterEstimate, Mapping, PosteriorPoints, RecursiveFilter, TransitionModel
from .calibration import SensorCalibration, calibrate
from .dynamics import KnownRotation, LinearDynamics
from .frequency import FrequencyTracker, RateAugmentedDynamics
from .grid import GridBayesFilter
from .interpolation import InterpolationMapping
from .kalman import ExtendedKalmanFilter, KalmanFilter, UnscentedKalmanFilter
from .live import MISFIT_PROBABILITY, Estimate, Estimator, Health, LiveModel
from .mapping import FittedMapping, check_representable, pod_fingerprint, rmse_report
from .mlp import MLPMapping
from .model import OfflineModel
from .parameters import ParameterPosterior, ParameterSummary
from .particle import ParticleFilter
from .pointmass import MovingGridFilter
from .registry import FILTERS
from .runner import run_filter
from .transition import LinearStep, RandomWalk, Static

#: The mappings by ``mapping.kind`` (the names of :data:`lateralline.scenario.CHOICES`).
MAPPINGS = {"mlp": MLPMapping, "interpolation": InterpolationMapping}

__all__ = [
    "Filter", "FilterEstimate", "PosteriorPoints", "Mapping", "TransitionModel", "RecursiveFilter",
    "GridBayesFilter", "MovingGridFilter", "ParticleFilter", "KalmanFilter", "ExtendedKalmanFilter", "UnscentedKalmanFilter",
    "FILTERS", "run_filter", "LinearStep", "RandomWalk", "Static", "KnownRotation", "LinearDynamics",
    "FrequencyTracker", "RateAugmentedDynamics",
    "FittedMapping", "MLPMapping", "InterpolationMapping", "MAPPINGS", "check_representable", "pod_fingerprint", "rmse_report",
    "ParameterPosterior", "ParameterSummary",
    "Estimator", "Estimate", "Health", "LiveModel", "MISFIT_PROBABILITY", "OfflineModel", "SensorCalibration", "calibrate",
]
