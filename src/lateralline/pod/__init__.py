"""Proper orthogonal decomposition of snapshot sets: the reduced-order model (:mod:`~lateralline.pod.model`) and the decompositions behind it (:mod:`~lateralline.pod.decompose`)."""

from .decompose import METHODS, decompose, thin_pod
from .model import CHANNELS, FORMULATIONS, POD, percent_error, select_n_modes

__all__ = ["CHANNELS", "FORMULATIONS", "POD", "percent_error", "select_n_modes", "METHODS", "decompose", "thin_pod"]
