"""The model file: one robot's :class:`~lateralline.estimation.OfflineModel` in one netCDF-4 file.

:func:`save_model` writes what the live stage needs of an offline model
(built by :func:`lateralline.build_model`) as netCDF-4 (HDF5, through
xarray/h5netcdf) and :func:`load_model` reads it back, checked.

The file holds plain float64 arrays and string/number attributes only; it is
read with xarray and the scenario text with :mod:`tomllib`, so loading never
unpickles or evaluates anything.  Attributes: the format name and version,
the lateralline version that wrote it, the creation time, the resolved
scenario as TOML, and SHA-256 checksums (one per array, one for the scenario
text, one for the other attributes) so that a file edited by hand is refused
with the name of what changed.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np

from ..errors import ConfigError, LateralLineError, ModelFileError
from ..estimation import MAPPINGS, LinearDynamics, OfflineModel, SensorCalibration
from ..scenario import Scenario, scenario_from_toml, scenario_to_toml
from ..sensors import NoiseModel, PressureDifferences, SensorLayout
from .files import write_netcdf

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "OFFLINE_SECTIONS", "save_model", "load_model", "is_model_file"]

FORMAT_NAME = "lateralline-model"
FORMAT_VERSION = 1
#: sections that the offline stage reads; a model is "from another scenario" if one of them differs
OFFLINE_SECTIONS = ("body", "fluid", "library", "field", "pod", "sensors", "filter", "mapping")

# name -> dimensions of every array of the format (mapping arrays come on top, prefixed "mapping_")
_VARIABLES = {
    "sensor_theta": ("sensor",),
    "sensor_x": ("sensor",),
    "sensor_y": ("sensor",),
    "sensor_modes": ("sensor", "channel", "term"),
    "measurement_forms": ("pair", "term", "term2"),
    "noise_sigma": ("sensor",),
    "filter_lower": ("mode",),
    "filter_upper": ("mode",),
    "filter_points": ("mode",),
    "filter_diffusion": ("mode",),
    "alpha_edges": ("alpha_edge",),
    "speed_edges": ("speed_edge",),
    "field_x": ("x",),
    "field_y": ("y",),
    "field_mask": ("y", "x"),
    "field_modes": ("vector", "mode"),
    "field_mean": ("vector",),
    "singular_values": ("rank",),
    "library_coefficients": ("snapshot", "mode"),
    "library_alpha": ("snapshot",),
    "library_speed": ("snapshot",),
}


#: the arrays of a calibrated model (``lateralline calibrate``), one value per sensor
_CALIBRATION = ("offset_pa", "sigma_pa", "hydrostatic_pa", "depth_m")


# ---------------------------------------------------------------- writing
def _arrays(model: OfflineModel):
    derived = {
        "sensor_theta": model.layout.theta, "sensor_x": model.layout.z.real, "sensor_y": model.layout.z.imag,
        "sensor_modes": model.measurement.sensor_modes_, "measurement_forms": model.measurement.forms_,
        "noise_sigma": model.noise.sigma,
    }
    out = {name: derived[name] if name in derived else getattr(model, name) for name in _VARIABLES}
    return {name: np.ascontiguousarray(value, dtype=np.float64) for name, value in out.items()}


def _digest(*parts):
    h = hashlib.sha256()
    for part in parts:
        h.update(part if isinstance(part, bytes) else str(part).encode())
        h.update(b"\0")
    return h.hexdigest()


def _array_digest(name, values):
    values = np.ascontiguousarray(values, dtype="<f8")
    return _digest(name, values.shape, values.tobytes())


def _attrs_digest(attrs):
    def canonical(v):
        if isinstance(v, (str, np.str_)):
            return f"s:{v}"
        if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
            return f"i:{int(v)}"
        if isinstance(v, (float, np.floating)):
            return f"f:{float(v)!r}"
        return f"?:{type(v).__name__}"

    skip = ("sha256_attrs", "sha256_scenario", "scenario_toml")
    return _digest(*(f"{k}={canonical(v)}" for k, v in sorted(attrs.items()) if k not in skip))


def save_model(model: OfflineModel, path):
    """Write a model to one netCDF-4 file, atomically.

    Parameters
    ----------
    model : OfflineModel
        From :func:`lateralline.build_model` or :func:`load_model`.
    path : str or pathlib.Path
        The model file, conventionally ``*.nc``.
    """
    import xarray as xr

    arrays = _arrays(model)
    data = {name: (_VARIABLES[name], arr, {"sha256": _array_digest(name, arr)}) for name, arr in arrays.items()}
    if model.dynamics is not None:  # fitted linear dynamics (filter.motion = "linear"), prefixed "dynamics_"
        for name, arr in model.dynamics.to_arrays().items():
            arr = np.ascontiguousarray(arr, dtype=np.float64)
            key = f"dynamics_{name}"
            data[key] = (tuple(f"{key}_{i}" for i in range(arr.ndim)), arr, {"sha256": _array_digest(key, arr)})
    calibration = getattr(model, "calibration", None)
    cal_attrs = {}
    if calibration is not None:  # lateralline calibrate: per-sensor arrays prefixed "calibration_"
        for name in _CALIBRATION:
            arr = np.ascontiguousarray(getattr(calibration, name), dtype=np.float64)
            key = f"calibration_{name}"
            data[key] = (("sensor",), arr, {"sha256": _array_digest(key, arr)})
        cal_attrs = {"calibration_samples": int(calibration.samples), "calibration_source": str(calibration.source)}
    mapping_arrays, mapping_attrs = model.mapping.to_arrays()
    for name, arr in mapping_arrays.items():
        arr = np.ascontiguousarray(arr, dtype=np.float64)
        key = f"mapping_{name}"
        data[key] = (tuple(f"{key}_{i}" for i in range(arr.ndim)), arr, {"sha256": _array_digest(key, arr)})
    text = scenario_to_toml(model.scenario)
    attrs = {
        "format": FORMAT_NAME, "format_version": FORMAT_VERSION, "lateralline_version": model.version,
        "created": model.created, "scenario_name": model.scenario.name, "formulation": model.scenario.pod.formulation,
        "n_modes": int(model.n_modes), "n_sensors": int(model.n_sensors), "density_kg_m3": float(model.measurement.density),
        "correlated_noise": int(bool(model.measurement.correlated)), "credibility": float(model.credibility),
        "mapping_kind": model.mapping.kind, "circulation_m2_s": float(model.circulation),
        **{f"mapping_attr_{k}": v for k, v in mapping_attrs.items()}, **cal_attrs,
    }
    attrs["sha256_attrs"] = _attrs_digest(attrs)
    attrs["scenario_toml"] = text
    attrs["sha256_scenario"] = _digest("scenario", text)
    write_netcdf(path, xr.Dataset(data, attrs=attrs))


# ---------------------------------------------------------------- reading
def is_model_file(path):
    """True if ``path`` is an HDF5 file with the model format's name (a file ``build`` may replace).

    Parameters
    ----------
    path : str or pathlib.Path
        Any path.

    Returns
    -------
    bool
    """
    import h5py

    try:
        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("format")
    except Exception:  # not HDF5, unreadable, damaged
        return False
    return (fmt.decode() if isinstance(fmt, bytes) else str(fmt)) == FORMAT_NAME


def _open(path):
    import xarray as xr

    where = repr(str(path))
    if Path(path).is_dir():
        raise ModelFileError(f"model file {where} is a directory, not a model file (give the file `lateralline build --out` wrote)")
    if not Path(path).is_file():
        raise ModelFileError(f"model file {where} does not exist")
    try:
        with xr.open_dataset(path, engine="h5netcdf", decode_cf=False, decode_times=False) as ds:
            return ds.load()
    except Exception as exc:  # h5py/h5netcdf raise OSError, ValueError, KeyError... on damaged files
        reason = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise ModelFileError(f"model file {where} cannot be read as netCDF/HDF5 (truncated or not a model file?): {reason}") from None


def _check_header(ds, where):
    fmt = ds.attrs.get("format")
    if fmt != FORMAT_NAME:
        raise ModelFileError(f"{where} is not a lateralline model file (format attribute {fmt!r}, expected {FORMAT_NAME!r})")
    version = ds.attrs.get("format_version")
    version = version.item() if isinstance(version, np.generic) else version
    if not isinstance(version, int) or version != FORMAT_VERSION:
        raise ModelFileError(
            f"{where} has model format version {version!r}; this lateralline reads version {FORMAT_VERSION}: rebuild it with lateralline build"
        )
    for key in ("scenario_toml", "sha256_scenario", "sha256_attrs", "n_modes", "n_sensors", "formulation", "mapping_kind",
                "density_kg_m3", "correlated_noise", "credibility"):
        if key not in ds.attrs:
            raise ModelFileError(f"{where} lacks the attribute {key!r} (truncated or edited by hand?)")


def _check_arrays(ds, where):
    """Every array present, float64, with the format's dimensions; checksums match."""
    mapping_vars = [n for n in ds.data_vars if n.startswith(("mapping_", "dynamics_"))]
    cal = [f"calibration_{n}" for n in _CALIBRATION]
    if any(n in ds.data_vars for n in cal):  # a calibrated model holds all of them
        mapping_vars += cal
    for name in list(_VARIABLES) + mapping_vars:
        if name not in ds.data_vars:
            raise ModelFileError(f"{where} lacks the array {name!r} (truncated or edited by hand?)")
        var = ds[name]
        if var.dtype != np.float64:
            raise ModelFileError(f"{where}: array {name!r} has dtype {var.dtype}, expected float64")
        dims = _VARIABLES.get(name, ("sensor",) if name in cal else None)
        if dims is not None and var.dims != dims:
            raise ModelFileError(f"{where}: array {name!r} has dimensions {var.dims}, expected {dims}")
        if _array_digest(name, var.values) != var.attrs.get("sha256"):
            raise ModelFileError(
                f"{where}: array {name!r} does not match its checksum: the file was changed after lateralline build wrote it"
            )
        if not np.all(np.isfinite(var.values)):
            raise ModelFileError(f"{where}: array {name!r} holds non-finite values")
    extra = sorted(set(ds.data_vars) - set(_VARIABLES) - set(mapping_vars))
    if extra:
        raise ModelFileError(f"{where} holds arrays that a model file does not have: {', '.join(extra)}")
    if _attrs_digest(ds.attrs) != ds.attrs["sha256_attrs"]:
        raise ModelFileError(f"{where}: its attributes do not match their checksum: the file was changed after lateralline build wrote it")
    if _digest("scenario", ds.attrs["scenario_toml"]) != ds.attrs["sha256_scenario"]:
        raise ModelFileError(f"{where}: the stored scenario does not match its checksum: the file was changed after lateralline build wrote it")


def _check_sizes(ds, where, sc: Scenario):
    size = dict(ds.sizes)
    o, n = int(ds.attrs["n_modes"]), int(ds.attrs["n_sensors"])
    channels = 1 if ds.attrs["formulation"] == "speed" else 2
    mask = ds["field_mask"].values
    checks = [
        (size["mode"] == o, f"the filter arrays have {size['mode']} modes, the attribute n_modes is {o}"),
        (size["term"] == size["term2"] == o + 1, f"the measurement forms are {size['term']} x {size['term2']}, expected {o + 1} for {o} modes"),
        (size["sensor"] == n, f"the sensor arrays have {size['sensor']} sensors, the attribute n_sensors is {n}"),
        (size["pair"] == n * (n - 1) // 2, f"{size['pair']} measurement forms for {n} sensors (expected {n * (n - 1) // 2} pairs)"),
        (size["channel"] == channels, f"{size['channel']} velocity channels for the {ds.attrs['formulation']!r} formulation"),
        (np.all((mask == 0) | (mask == 1)), "field_mask holds values other than 0 and 1"),
        (size["vector"] == channels * int(mask.sum()), f"field modes of length {size['vector']} for {int(mask.sum())} fluid points"),
        (size["rank"] >= o, f"{size['rank']} singular values for {o} modes"),
        (sc.pod.n_modes == o, f"the stored scenario has pod.n_modes = {sc.pod.n_modes}, the arrays {o} modes"),
        (sc.pod.formulation == ds.attrs["formulation"], f"the stored scenario has pod.formulation = {sc.pod.formulation!r}, the file {ds.attrs['formulation']!r}"),
        (ds.attrs["mapping_kind"] in MAPPINGS, f"unknown mapping kind {ds.attrs['mapping_kind']!r}"),
    ]
    pts = ds["filter_points"].values
    checks.append((np.all(pts == np.round(pts)) and np.all(pts >= 3), f"filter_points {pts.tolist()} are not integers >= 3"))
    checks.append((np.all(ds["filter_upper"].values > ds["filter_lower"].values), "filter_upper does not exceed filter_lower"))
    for ok, message in checks:
        if not ok:
            raise ModelFileError(f"{where} is inconsistent: {message}")


def _differences(stored: Scenario, expected: Scenario):
    diffs = []
    for sec in OFFLINE_SECTIONS:
        a, b = getattr(stored, sec), getattr(expected, sec)
        for key in a.__dataclass_fields__:
            if sec == "mapping" and key == "file":
                continue
            va, vb = getattr(a, key), getattr(b, key)
            if va != vb and not (isinstance(va, float) and isinstance(vb, float) and np.isclose(va, vb, rtol=1e-12, atol=0)):
                diffs.append(f"{sec}.{key} = {va!r} in the model, {vb!r} in {expected.name!r}")
    if expected.sensors.noise_pa <= 0 and stored.motion.speed_m_s != expected.motion.speed_m_s:
        # the noise is a fraction of the dynamic pressure at this speed
        diffs.append(f"motion.speed_m_s = {stored.motion.speed_m_s!r} in the model, {expected.motion.speed_m_s!r} in {expected.name!r}")
    return diffs


def load_model(path, expected: Scenario | None = None) -> OfflineModel:
    """Read and check a model file; never executes anything from it.

    Checks, in order: the file is readable netCDF/HDF5; its format name and
    version; every array is present, float64, with the format's dimensions,
    finite and matching its SHA-256 checksum; the scenario text and the
    attributes match theirs; the sizes agree with each other (modes,
    sensors, pairs, channels, fluid points) and with the stored scenario;
    the measurement forms equal those recomputed from the stored modes; and,
    if ``expected`` is given, that the model was built from it.

    Parameters
    ----------
    path : str or pathlib.Path
        A file written by :func:`save_model` (``lateralline build``).
    expected : Scenario, optional
        The scenario the model must have been built from: every key of the
        offline sections (:data:`OFFLINE_SECTIONS`) must agree.

    Returns
    -------
    OfflineModel
        Without ``body``, ``snapshots`` and ``pod`` (not stored).

    Raises
    ------
    ModelFileError
        Naming the first problem found.
    """
    where = f"model file {str(path)!r}"
    ds = _open(path)
    _check_header(ds, where)
    _check_arrays(ds, where)
    try:
        sc = scenario_from_toml(str(ds.attrs["scenario_toml"]), name=str(ds.attrs.get("scenario_name", "model")), origin=f"the scenario stored in {where}")
    except ConfigError as exc:
        raise ModelFileError(f"{where}: {exc}") from None
    _check_sizes(ds, where, sc)
    v = {name: np.asarray(ds[name].values, dtype=float) for name in ds.data_vars}
    try:
        layout = SensorLayout(theta=v["sensor_theta"], z=v["sensor_x"] + 1j * v["sensor_y"])
        noise = NoiseModel(v["noise_sigma"])
        measurement = PressureDifferences.from_sensor_modes(
            v["sensor_modes"], layout, noise, float(ds.attrs["density_kg_m3"]), sc.pod.formulation, bool(ds.attrs["correlated_noise"]),
        )
        prefix = "mapping_attr_"
        dyn = {k[len("dynamics_"):]: a for k, a in v.items() if k.startswith("dynamics_")}
        dynamics = LinearDynamics.from_arrays(dyn) if dyn else None
        mapping = MAPPINGS[ds.attrs["mapping_kind"]].from_arrays(
            {k[len("mapping_"):]: a for k, a in v.items() if k.startswith("mapping_")},
            {k[len(prefix):]: a for k, a in ds.attrs.items() if k.startswith(prefix)},
        )
    except (KeyError, LateralLineError) as exc:
        raise ModelFileError(f"{where} is inconsistent: {exc}") from None
    forms = v["measurement_forms"]
    if not np.allclose(measurement.forms_, forms, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(forms).max())):
        raise ModelFileError(f"{where} is inconsistent: the measurement forms differ from those of the stored sensor modes")
    if mapping.n_inputs_ != sc.pod.n_modes:
        raise ModelFileError(f"{where} is inconsistent: the mapping takes {mapping.n_inputs_} coefficients, the model has {sc.pod.n_modes}")
    if expected is not None:
        diffs = _differences(sc, expected)
        if diffs:
            more = f" (and {len(diffs) - 3} more)" if len(diffs) > 3 else ""
            raise ModelFileError(f"{where} was built from a different scenario: {'; '.join(diffs[:3])}{more}")
    return OfflineModel(
        scenario=sc, layout=layout, measurement=measurement, noise=noise,
        filter_lower=v["filter_lower"], filter_upper=v["filter_upper"], filter_points=v["filter_points"].astype(int),
        filter_diffusion=v["filter_diffusion"], mapping=mapping,
        alpha_edges=v["alpha_edges"], speed_edges=v["speed_edges"], credibility=float(ds.attrs["credibility"]),
        field_x=v["field_x"], field_y=v["field_y"], field_mask=v["field_mask"].astype(bool), field_modes=v["field_modes"],
        field_mean=v["field_mean"], singular_values=v["singular_values"], library_coefficients=v["library_coefficients"],
        library_alpha=v["library_alpha"], library_speed=v["library_speed"],
        circulation=float(ds.attrs.get("circulation_m2_s", 0.0)), dynamics=dynamics,
        version=str(ds.attrs.get("lateralline_version", "")), created=str(ds.attrs.get("created", "")),
        calibration=_calibration(ds, v),
    )


def _calibration(ds, v):
    """The stored :class:`SensorCalibration`, or None for a model not calibrated."""
    if "calibration_offset_pa" not in v:
        return None
    return SensorCalibration(**{n: v[f"calibration_{n}"] for n in _CALIBRATION},
                             samples=int(ds.attrs.get("calibration_samples", 0)), source=str(ds.attrs.get("calibration_source", "")))
