"""lateralline: flow sensing for underwater robots from body pressure sensors.

POD reduced-order flow models, a pairwise pressure-difference measurement
model and a recursive Bayesian filter, after Dang (2018).  The stages, each
its own module: :mod:`geometry`, :mod:`potential`, :mod:`snapshots`,
:mod:`pod`, :mod:`sensors`, :mod:`estimation`, :mod:`study`; scenarios in
:mod:`scenario`, the chain in :mod:`pipeline`, figures in :mod:`plotting`; a
robot's trained model file in :mod:`model_file`, live estimation from it in
:mod:`estimator`.
"""

from .errors import ConfigError, GeometryError, LateralLineError, ModelFileError, StreamError
from .estimator import Estimator
from .geometry import ConformalBody, circle, joukowski_foil
from .pod import POD, percent_error, select_n_modes
from .scenario import Scenario, load_scenario
from .sensors import MeasurementModel, NoiseModel, SensorLayout
from .snapshots import FieldGrid, SnapshotSet, generate_library, parameter_grid

__version__ = "0.1.0"

__all__ = [
    "ConfigError", "GeometryError", "LateralLineError", "ModelFileError", "StreamError",
    "Estimator",
    "ConformalBody", "circle", "joukowski_foil",
    "POD", "percent_error", "select_n_modes",
    "Scenario", "load_scenario",
    "MeasurementModel", "NoiseModel", "SensorLayout",
    "FieldGrid", "SnapshotSet", "generate_library", "parameter_grid",
]
