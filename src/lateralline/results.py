"""Result objects as xarray Datasets (written as netCDF-4; no pickle)."""

from __future__ import annotations

__all__ = ["estimation_dataset"]


def estimation_dataset(study):
    """An :class:`~lateralline.pipeline.EstimationStudy` as an :class:`xarray.Dataset`."""
    import xarray as xr

    run = study.run
    sc = study.scenario
    from .scenario import scenario_to_toml

    return xr.Dataset(
        {
            "alpha_true": ("time", run.alpha_true, {"units": "rad"}),
            "speed_true": ("time", run.speed_true, {"units": "m/s"}),
            "pressure": (("time", "sensor"), run.pressures, {"units": "Pa", "long_name": "noisy gauge pressure"}),
            "pressure_difference": (("time", "pair"), run.measurements, {"units": "Pa"}),
            "coeff_true": (("time", "mode"), run.coeff_true, {"long_name": "projection of the true field"}),
            "coeff_map": (("time", "mode"), run.coeff_map),
            "coeff_mean": (("time", "mode"), run.coeff_mean),
            "coeff_cov": (("time", "mode", "mode2"), run.coeff_cov),
            "ebar": ("time", run.ebar, {"units": "%"}),
            "ebar_projection": ("time", run.ebar_projection, {"units": "%"}),
            "update_seconds": ("time", run.update_seconds, {"units": "s"}),
            "sensor_x": ("sensor", study.layout.z.real, {"units": "m"}),
            "sensor_y": ("sensor", study.layout.z.imag, {"units": "m"}),
            "sensor_theta": ("sensor", study.layout.theta, {"units": "rad"}),
        },
        coords={"time": ("time", run.times, {"units": "s"})},
        attrs={"lateralline_kind": "EstimationRun", "scenario_toml": scenario_to_toml(sc)},
    )
