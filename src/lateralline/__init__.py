"""lateralline: flow sensing for underwater robots from body pressure sensors.

POD reduced-order flow models, pressure-sensor measurement models and
recursive Bayesian filters, after Dang (2018).  The package's folders are
its stages, in the order the data flows (each imports only earlier ones;
the import-linter contracts of pyproject.toml check it):
``scenario`` (settings) -> ``bodies`` -> ``flow`` -> ``pod`` -> ``sensors`` ->
``estimation`` -> ``placement`` / ``control`` / ``testing`` -> ``io`` ->
``cfd`` -> ``offline`` -> ``studies`` -> ``viz`` -> ``cli``.

This module is the workflow API; its names are imported on first use, so
``import lateralline`` is instant and loads no file-format, plotting or
command-line library::

    import lateralline as ll
    sc = ll.load_scenario("joukowski", ["motion.duration_s=2"])
    study = ll.run_estimation_study(sc)          # the chapter-4 study
    model = ll.build_model(sc)                   # the offline stage, once
    ll.save_model(model, "model.nc")
    est = ll.Estimator(ll.load_model("model.nc"))
    estimate = est.update(0.0, [12.1, 13.0, 12.7, 11.9])   # time [s], pressures [Pa]
"""

from importlib import import_module

from .errors import ConfigError, GeometryError, LateralLineError, ModelFileError, NotFittedError, StreamError
from .version import __version__

#: public name -> module that defines it (imported on first access)
_API = {
    "load_scenario": "offline", "resolve_scenario": "offline", "build_model": "offline", "OfflineModel": "estimation",
    "save_model": "io", "load_model": "io", "save_snapshots": "io", "load_snapshots": "io", "read_snapshots": "io",
    "Estimator": "estimation", "Estimate": "estimation",
    "run_pod_study": "studies", "run_estimation_study": "studies", "run_mapping_study": "studies",
    "run_control_study": "studies", "run_placement_study": "studies", "run_viscous_study": "studies",
    "Scenario": "scenario", "make_body": "bodies", "POD": "pod", "SensorLayout": "sensors",
    "FieldGrid": "flow", "SnapshotSet": "flow", "generate_library": "flow",
}

__all__ = ["ConfigError", "GeometryError", "LateralLineError", "ModelFileError", "NotFittedError", "StreamError", "__version__", *_API]


def __getattr__(name):
    if name in _API:
        value = getattr(import_module(f".{_API[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'lateralline' has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_API))
