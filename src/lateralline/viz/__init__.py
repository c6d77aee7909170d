"""Figures and the HTML report: free functions that draw result objects (matplotlib is imported only when one runs).

Every ``plot_*`` function returns a :class:`matplotlib.figure.Figure` and
takes ``axes=None`` (draw into given axes, or make a new figure).
"""

from .common import draw_body, panels
from .estimation import plot_alpha_tracking, plot_closed_loop, plot_estimated_fields, plot_estimation_timeseries
from .mapping import plot_cp, plot_mapping_comparison
from .performance import plot_cost_growth
from .placement import PLACEMENT_LABELS, plot_placement_errors, plot_placement_layout, plot_placement_maps
from .pod import plot_modes, plot_pod_convergence, plot_pod_error_maps
from .viscous import plot_viscous_gap

__all__ = [
    "draw_body", "panels",
    "plot_pod_error_maps", "plot_pod_convergence", "plot_modes",
    "plot_estimated_fields", "plot_estimation_timeseries", "plot_alpha_tracking", "plot_closed_loop",
    "plot_mapping_comparison", "plot_cp", "plot_cost_growth", "PLACEMENT_LABELS", "plot_placement_maps", "plot_placement_errors", "plot_placement_layout",
    "plot_viscous_gap",
]
