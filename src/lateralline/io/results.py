"""Result objects as xarray Datasets (written as netCDF-4; no pickle)."""

from __future__ import annotations

__all__ = ["estimation_dataset", "control_dataset", "placement_dataset"]


def estimation_dataset(study):
    """An :class:`~lateralline.studies.EstimationStudy` as an :class:`xarray.Dataset`."""
    import xarray as xr

    run = study.run
    sc = study.scenario
    from ..scenario import scenario_to_toml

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
            "sensor_x": ("sensor", study.model.layout.z.real, {"units": "m"}),
            "sensor_y": ("sensor", study.model.layout.z.imag, {"units": "m"}),
            "sensor_theta": ("sensor", study.model.layout.theta, {"units": "rad"}),
            **_alpha_variables(run),
        },
        coords={"time": ("time", run.times, {"units": "s"}), **_alpha_coords(run)},
        attrs={"lateralline_kind": "EstimationRun", "scenario_toml": scenario_to_toml(sc)},
    )


def _alpha_variables(run):
    out = {}
    if run.alpha_est is not None:
        out["alpha_est"] = ("time", run.alpha_est, {"units": "rad", "long_name": "mapping of the MAP coefficients"})
        out["speed_est"] = ("time", run.speed_est, {"units": "m/s"})
    if run.alpha_density is not None:
        out["alpha_interval"] = (("time", "bound"), run.alpha_interval, {"units": "rad", "long_name": "credible interval"})
        out["alpha_density"] = (("time", "alpha_bin"), run.alpha_density, {"units": "1/rad", "long_name": "posterior density of alpha"})
    if run.speed_interval is not None:
        out["speed_interval"] = (("time", "bound"), run.speed_interval, {"units": "m/s"})
    return out


def _alpha_coords(run):
    if run.alpha_edges is None:
        return {}
    e = run.alpha_edges
    return {"alpha_bin": ("alpha_bin", 0.5 * (e[1:] + e[:-1]), {"units": "rad", "long_name": "bin centre"})}


def control_dataset(study):
    """A :class:`~lateralline.studies.ControlStudy` as an :class:`xarray.Dataset`."""
    import xarray as xr

    from ..scenario import scenario_to_toml

    run = study.run
    return xr.Dataset(
        {
            "alpha_true": ("time", run.alpha_true, {"units": "rad"}),
            "omega": ("time", run.omega, {"units": "rad/s"}),
            "torque": ("time", run.torque, {"units": "N m", "long_name": "control torque held to the next sample"}),
            "coeff_map": (("time", "mode"), run.coeff_map),
            "update_seconds": ("time", run.update_seconds, {"units": "s"}),
            **_alpha_variables(run),
        },
        coords={"time": ("time", run.times, {"units": "s"}), **_alpha_coords(run)},
        attrs={
            "lateralline_kind": "ClosedLoopRun", "scenario_toml": scenario_to_toml(study.scenario),
            "alpha_desired_rad": run.alpha_desired, "speed_m_s": run.speed, "pole_radius": study.pole_radius,
        },
    )


def placement_dataset(study):
    """A :class:`~lateralline.studies.PlacementStudy` as an :class:`xarray.Dataset`.

    Parameters
    ----------
    study : PlacementStudy
        Index maps (``<sweep>_<index>`` over ``gamma1, gamma2``), candidate
        angles (NaN-padded), their indices and the Monte Carlo errors.

    Returns
    -------
    xarray.Dataset
    """
    import numpy as np
    import xarray as xr

    from ..scenario import scenario_to_toml

    sweep = study.sweeps["nominal"]
    data = {
        f"{name}_{key}": (("gamma1", "gamma2"), values, {"long_name": f"{key} ({name}), lower is better"})
        for name, s in study.sweeps.items() for key, values in s.maps.items()
    }
    n = max(c.angles_deg.size for c in study.candidates)
    angles = np.full((len(study.candidates), n), np.nan)
    for i, c in enumerate(study.candidates):
        angles[i, : c.angles_deg.size] = c.angles_deg
    keys = list(study.candidates[0].indices)
    data["candidate_angles"] = (("candidate", "slot"), angles, {"units": "deg"})
    data["candidate_index"] = (("candidate", "index"), np.array([[c.indices[k] for k in keys] for c in study.candidates]))
    coords = {
        "gamma1": ("gamma1", sweep.gamma_deg, {"units": "deg"}), "gamma2": ("gamma2", sweep.gamma_deg, {"units": "deg"}),
        "candidate": ("candidate", [c.label for c in study.candidates]), "index": ("index", keys),
    }
    mc = study.monte_carlo
    if mc is not None:
        coords["seed"] = ("seed", mc.seeds)
        data["ebar"] = (("candidate", "seed"), mc.ebar, {"units": "%", "long_name": "median Ē over t >= 1 s"})
        data["alpha_rmse"] = (("candidate", "seed"), mc.alpha_rmse_deg, {"units": "deg"})
    return xr.Dataset(data, coords=coords, attrs={"lateralline_kind": "PlacementStudy", "scenario_toml": scenario_to_toml(study.scenario)})
