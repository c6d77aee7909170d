"""Pressures to coefficients to (alpha, Q): recursive Bayesian filters, transition models, mappings, live estimation."""

from .base import Filter, FilterEstimate, Mapping, TransitionModel
from .grid import GridBayesFilter
from .interpolation import InterpolationMapping
from .live import MISFIT_PROBABILITY, Estimate, Estimator, LiveModel
from .model import OfflineModel
from .mapping import FittedMapping, check_representable, pod_fingerprint, rmse_report
from .mlp import MLPMapping
from .parameters import ParameterPosterior, ParameterSummary
from .transition import RandomWalk, Static

#: The mappings by ``mapping.kind`` (the names of :data:`lateralline.scenario.CHOICES`).
MAPPINGS = {"mlp": MLPMapping, "interpolation": InterpolationMapping}

__all__ = [
    "Filter", "FilterEstimate", "Mapping", "TransitionModel",
    "GridBayesFilter", "RandomWalk", "Static",
    "FittedMapping", "MLPMapping", "InterpolationMapping", "MAPPINGS", "check_representable", "pod_fingerprint", "rmse_report",
    "ParameterPosterior", "ParameterSummary",
    "Estimator", "Estimate", "LiveModel", "MISFIT_PROBABILITY", "OfflineModel",
]
