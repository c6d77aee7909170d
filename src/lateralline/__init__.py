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
command-line library.  The offline stage once, then one filter step per
pressure sample; the four pressures are what the default foil's sensors
read in a 0.3 m/s stream at an angle of attack of 3 degrees (exact
potential flow, rounded to 0.1 Pa), and the estimate gives both back with
their 95 % credible intervals:

>>> import lateralline as ll
>>> sc = ll.load_scenario("joukowski")
>>> model = ll.build_model(sc)                 # the offline stage, once: library, POD, mapping (seconds)
>>> ll.save_model(model, "model.nc")
>>> est = ll.Estimator(ll.load_model("model.nc"))
>>> est.update(0.0, [-43.2, -8.2, 41.7, 19.1])    # time [s], the four gauge pressures [Pa]
Estimate(t=0 s, health='ok', alpha=2.90 deg [2.23, 4.16], speed=0.303 m/s [0.258, 0.335], 95% intervals, 2 coefficients)

The chapter-4 study of the thesis with that model, the robot rotating +-5 degrees in the stream for 5 s
(Table 4.2: about 1 %):

>>> study = ll.run_estimation_study(sc, model=model)
>>> print(f"median error of the estimated field {study.run.median_ebar():.2f} %")
median error of the estimated field 0.94 %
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
