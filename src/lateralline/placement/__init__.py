"""Where to put the sensors: empirical observability Gramians, symmetric sweeps and the free optimiser (thesis sec. 3.3)."""

from .gramian import (
    COSTS,
    SurfaceSensitivity,
    circular_distance_deg,
    empirical_gramian,
    gramian_measures,
    measure_costs,
    output_gramians,
    placement_costs,
    separation_ok,
    surface_sensitivity,
    thesis_gramians,
    thesis_indices,
)
from .linear import linear_sensitivity
from .search import PlacementOptimum, feasible_combinations, optimise_placement
from .sweep import PlacementSweep, sweep_symmetric, symmetric_placements

__all__ = [
    "COSTS", "SurfaceSensitivity", "circular_distance_deg", "empirical_gramian", "gramian_measures", "measure_costs",
    "output_gramians", "placement_costs", "separation_ok", "surface_sensitivity", "thesis_gramians", "thesis_indices",
    "linear_sensitivity",
    "PlacementOptimum", "feasible_combinations", "optimise_placement",
    "PlacementSweep", "sweep_symmetric", "symmetric_placements",
]
