"""The water: potential flow past a body, snapshot libraries of it, and the true flow of a simulation."""

from .potential import (
    basis_fields,
    combine_basis,
    complex_velocity,
    gauge_pressure,
    pressure_coefficient,
    surface_complex_velocity,
)
from .snapshots import FieldGrid, SnapshotSet, default_field_grid, generate_library, parameter_grid
from .truth import SinusoidalRotation, TrueFlow
from .unsteady import FlowState, Harmonic, RigidMotion, Signal, UnsteadyResult
from .unsteady_solver import simulate_unsteady
from .unsteady_truth import UnsteadyTruth
from .viscous import ViscousTruth, along_wall, leave_out_errors, subset, wall_projection

__all__ = [
    "basis_fields", "combine_basis", "complex_velocity", "surface_complex_velocity", "gauge_pressure", "pressure_coefficient",
    "FieldGrid", "SnapshotSet", "default_field_grid", "generate_library", "parameter_grid",
    "TrueFlow", "SinusoidalRotation", "ViscousTruth", "along_wall", "leave_out_errors", "subset", "wall_projection",
    "FlowState", "Harmonic", "RigidMotion", "Signal", "UnsteadyResult", "simulate_unsteady", "UnsteadyTruth",
]
