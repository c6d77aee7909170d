"""Recursive Bayesian estimation of POD coefficients."""

from .grid import Estimate, GridBayesFilter
from .motion import DiffusionMotion, StaticMotion

__all__ = ["Estimate", "GridBayesFilter", "DiffusionMotion", "StaticMotion"]
