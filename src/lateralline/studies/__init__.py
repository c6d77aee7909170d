"""The studies: each a result type with ``summary()``, and a ``run_*`` function that takes a scenario.

The thesis' studies (:mod:`~lateralline.studies.pod`,
:mod:`~lateralline.studies.estimation`, :mod:`~lateralline.studies.mapping`,
:mod:`~lateralline.studies.placement`, :mod:`~lateralline.studies.closed_loop`)
and its published values (:mod:`~lateralline.studies.thesis`); beyond the
thesis, the estimator against viscous truth (:mod:`~lateralline.studies.viscous`).  The CLI
writes their results (:mod:`lateralline.io`) and :mod:`lateralline.viz`
draws them.
"""

from .closed_loop import ClosedLoopRun, ControlStudy, build_control, run_control_study, simulate_closed_loop
from .estimation import EstimationRun, EstimationStudy, rotation_of, run_estimation_study, simulate_estimation
from .mapping import MappingComparison, off_library_set, run_mapping_study
from .placement import PlacementStudy, run_placement_study
from .pod import PodStudy, run_pod_study
from .thesis import THESIS
from .truth import make_truth, truth_library
from .viscous import (
    GAP_ROWS,
    VISCOUS_BODIES,
    GapRun,
    ViscousStudy,
    leave_out_table,
    run_viscous_study,
    shipped_viscous_bodies,
)
from .viscous_model import build_cfd_model, held_out

__all__ = [
    "PodStudy", "run_pod_study",
    "EstimationRun", "EstimationStudy", "rotation_of", "run_estimation_study", "simulate_estimation",
    "MappingComparison", "off_library_set", "run_mapping_study",
    "PlacementStudy", "run_placement_study",
    "ClosedLoopRun", "ControlStudy", "build_control", "run_control_study", "simulate_closed_loop",
    "THESIS",
    "make_truth", "truth_library", "GAP_ROWS", "GapRun", "ViscousStudy", "leave_out_table", "run_viscous_study", "VISCOUS_BODIES", "shipped_viscous_bodies", "build_cfd_model", "held_out",
]
