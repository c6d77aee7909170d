"""What the live views show, as plain data: the set-up of a robot's view, one frame per sample, the speed image.

The browser page (:mod:`lateralline.viz.live_view`) and the Foxglove
publisher (:mod:`lateralline.viz.live_foxglove`) show the same things, built
here without any server:

* :func:`view_setup`, sent once: the field grid and its fluid mask, the
  first O POD modes and the mean on the fluid points (so the page
  reconstructs the field of every sample itself from the O coefficients,
  eq. 2.3, instead of receiving P numbers per sample), the body outline,
  the sensor positions, the colour scale and the axis ranges;
* :func:`sample_frame`, per sample: time, alpha and Q with their credible
  intervals, the health flag and the N readings;
* :func:`speed_image`, the field as an RGB picture (Foxglove's image panel).

The colour map is viridis (matplotlib's 256-level table, :data:`VIRIDIS`,
interpolated linearly); the page uses the same table.
"""

from __future__ import annotations

import base64
import math

import numpy as np

from ..errors import ConfigError

__all__ = ["VIRIDIS", "colour_map", "field_channels", "parse_address", "sample_frame", "shown_pressures", "speed_field_of", "speed_image",
           "view_setup"]

#: matplotlib's viridis table (256 levels), RGB 0-255 as hexadecimal
_VIRIDIS_HEX = (
    "44015444025645045745055946075a46085c460a5d460b5e470d60470e61471063471164471365481467481668481769"
    "48186a481a6c481b6d481c6e481d6f481f70482071482173482374482475482576482677482878482979472a7a472c7a"
    "472d7b472e7c472f7d46307e46327e46337f463480453581453781453882443983443a83443b84433d84433e85423f85"
    "4240864241864142874144874045884046883f47883f48893e49893e4a893e4c8a3d4d8a3d4e8a3c4f8a3c508b3b518b"
    "3b528b3a538b3a548c39558c39568c38588c38598c375a8c375b8d365c8d365d8d355e8d355f8d34608d34618d33628d"
    "33638d32648e32658e31668e31678e31688e30698e306a8e2f6b8e2f6c8e2e6d8e2e6e8e2e6f8e2d708e2d718e2c718e"
    "2c728e2c738e2b748e2b758e2a768e2a778e2a788e29798e297a8e297b8e287c8e287d8e277e8e277f8e27808e26818e"
    "26828e26828e25838e25848e25858e24868e24878e23888e23898e238a8d228b8d228c8d228d8d218e8d218f8d21908d"
    "21918c20928c20928c20938c1f948c1f958b1f968b1f978b1f988b1f998a1f9a8a1e9b8a1e9c891e9d891f9e891f9f88"
    "1fa0881fa1881fa1871fa28720a38620a48621a58521a68522a78522a88423a98324aa8325ab8225ac8226ad8127ad81"
    "28ae8029af7f2ab07f2cb17e2db27d2eb37c2fb47c31b57b32b67a34b67935b77937b87838b9773aba763bbb753dbc74"
    "3fbc7340bd7242be7144bf7046c06f48c16e4ac16d4cc26c4ec36b50c46a52c56954c56856c66758c7655ac8645cc863"
    "5ec96260ca6063cb5f65cb5e67cc5c69cd5b6ccd5a6ece5870cf5773d05675d05477d1537ad1517cd2507fd34e81d34d"
    "84d44b86d54989d5488bd6468ed64590d74393d74195d84098d83e9bd93c9dd93ba0da39a2da37a5db36a8db34aadc32"
    "addc30b0dd2fb2dd2db5de2bb8de29bade28bddf26c0df25c2df23c5e021c8e020cae11fcde11dd0e11cd2e21bd5e21a"
    "d8e219dae319dde318dfe318e2e418e5e419e7e419eae51aece51befe51cf1e51df4e61ef6e620f8e621fbe723fde725"
)
#: viridis, shape (256, 3), RGB 0-255
VIRIDIS = np.frombuffer(bytes.fromhex(_VIRIDIS_HEX), np.uint8).reshape(-1, 3).astype(float)
#: the colour of the body and of points without a value (RGB 0-255)
BODY_RGB = (89, 89, 89)
#: channels per point of each POD formulation: (u, v), |u|, (u, v, p)
_CHANNELS = {"components": 2, "speed": 1, "joint": 3}


def parse_address(text, option, default_port):
    """``(host, port)`` of a ``HOST:PORT``, ``HOST``, ``:PORT`` or ``PORT`` option value.

    Parameters
    ----------
    text : str
        The value; an IPv6 host is written in brackets (``[::1]:8850``).
        An empty host is 127.0.0.1; port 0 lets the system choose one.
    option : str
        The option's name, for the message (``"--view"``).
    default_port : int
        Port when none is given.

    Returns
    -------
    host : str
    port : int

    Raises
    ------
    ConfigError
        If the port is not an integer from 0 to 65535.
    """
    text = str(text).strip()
    host, port = text, str(default_port)
    if text.startswith("["):
        end = text.find("]")
        if end < 0:
            raise ConfigError(f"{option} {text!r}: an IPv6 address needs its closing bracket, e.g. [::1]:{default_port}")
        host, rest = text[1:end], text[end + 1:]
        if rest:
            if not rest.startswith(":"):
                raise ConfigError(f"{option} {text!r}: expected [HOST]:PORT")
            port = rest[1:]
    elif text.count(":") == 1:
        host, port = text.split(":")
    elif text.isdigit():
        host, port = "", text
    if not port.isdigit() or not 0 <= int(port) <= 65535:
        raise ConfigError(f"{option} {text!r}: the port must be an integer from 0 to 65535, got {port!r}")
    return host or "127.0.0.1", int(port)


def field_channels(model):
    """Channels per fluid point of the model's field vectors (2 for ``components``, 1 ``speed``, 3 ``joint``)."""
    formulation = model.scenario.pod.formulation
    if formulation not in _CHANNELS:
        raise ConfigError(f"the live view knows the POD formulations {sorted(_CHANNELS)}, not {formulation!r}")
    return _CHANNELS[formulation]


def speed_field_of(model, coefficients):
    """Local flow speed on the field grid from POD coefficients (eq. 2.3), NaN inside the body.

    Parameters
    ----------
    model : OfflineModel
        Supplies ``field_mean`` (D,), ``field_modes`` (D, O), ``field_mask`` (ny, nx).
    coefficients : array_like, shape (..., O)
        POD coefficients, e.g. an estimate's MAP.

    Returns
    -------
    numpy.ndarray, shape (..., ny, nx)
        Speed [m/s]: ``|u|`` of the reconstructed velocity (the speed itself
        for the ``speed`` formulation; the pressure channel of ``joint``
        is not a speed and is left out).
    """
    c = np.asarray(coefficients, dtype=float)
    vec = model.field_mean + c @ model.field_modes.T
    n_points = int(np.count_nonzero(model.field_mask))
    speed = np.abs(vec[..., :n_points]) if field_channels(model) == 1 else np.hypot(vec[..., :n_points], vec[..., n_points:2 * n_points])
    out = np.full(c.shape[:-1] + model.field_mask.shape, np.nan)
    out[..., model.field_mask] = speed
    return out


def colour_map(values, vmax):
    """RGB colours of values through viridis on ``[0, vmax]``, the body colour where a value is NaN.

    Parameters
    ----------
    values : array_like, shape (...)
        Speeds [m/s] (any values; clipped to the scale).
    vmax : float
        Top of the scale [m/s], > 0.

    Returns
    -------
    numpy.ndarray of uint8, shape (..., 3)
    """
    v = np.asarray(values, dtype=float)
    s = np.clip(np.nan_to_num(v, nan=0.0) / vmax, 0.0, 1.0) * (len(VIRIDIS) - 1)
    k = np.minimum(s.astype(int), len(VIRIDIS) - 2)
    f = (s - k)[..., None]
    rgb = VIRIDIS[k] * (1 - f) + VIRIDIS[k + 1] * f
    rgb[np.isnan(v)] = BODY_RGB
    return np.rint(rgb).astype(np.uint8)


def speed_image(model, coefficients, vmax):
    """The reconstructed speed field as an RGB picture, +y up (row 0 is the top of the grid).

    Parameters
    ----------
    model : OfflineModel
    coefficients : array_like, shape (O,)
        POD coefficients.
    vmax : float
        Top of the colour scale [m/s].

    Returns
    -------
    numpy.ndarray of uint8, shape (ny, nx, 3)
    """
    speed = speed_field_of(model, coefficients)
    return colour_map(speed[::-1] if model.field_y[-1] > model.field_y[0] else speed, vmax)


def _b64(array, dtype):
    return base64.b64encode(np.ascontiguousarray(array, dtype=dtype).tobytes()).decode("ascii")


def _library_vmax(model):
    """Top of the colour scale [m/s]: the 99th percentile of the speeds of the library's reconstructed fields, rounded up.

    The percentile, not the maximum, so that the suction peak at a sharp
    leading edge does not darken the rest of the field; 0.5 m/s without a
    library.
    """
    c = np.asarray(model.library_coefficients, dtype=float)
    if c.size == 0:
        return 0.5
    speed = speed_field_of(model, c[:: max(1, len(c) // 64)])
    top = float(np.nanpercentile(speed, 99)) if np.isfinite(speed).any() else math.nan
    if not (math.isfinite(top) and top > 0):
        return 0.5
    step = 10.0 ** math.floor(math.log10(top)) / 2  # round up to a half-decade step: 0.45 -> 0.5, 0.72 -> 0.75
    return float(math.ceil(top / step - 1e-9) * step)


def _outline(model, body):
    """The closed body outline, complex (M,) [m]; empty if the scenario's body cannot be made (e.g. its contour file is gone)."""
    from ..bodies import make_body
    from ..errors import LateralLineError

    if body is None:
        body = model.body
    if body is None:
        try:
            body = make_body(model.scenario.body)
        except (LateralLineError, OSError, ValueError):
            return np.zeros(0, dtype=complex)  # the page still shows the body as the grid's solid points
    return np.asarray(body.outline(400), dtype=complex)


def view_setup(model, body=None):
    """The static part of a robot's live view, sent once (JSON-ready).

    Parameters
    ----------
    model : OfflineModel
        The model ``track`` runs (from a file or :func:`lateralline.build_model`).
    body : Body, optional
        Its body, for the outline; by default ``model.body`` or the body of
        the model's scenario.

    Returns
    -------
    dict
        ``scenario``, ``n_sensors``, ``sensor_xy_m`` (N, 2), ``outline_xy_m``
        (M, 2), closed (empty if the body cannot be made), ``field`` (``x_m`` (nx,), ``y_m`` (ny,), ``mask`` base64 of
        uint8 (ny, nx) row-major, ``n_points`` P, ``channels`` C, ``n_modes``
        O, ``modes`` base64 of float32 (D, O) row-major, ``mean`` base64 of
        float32 (D,), D = C P), ``speed_max_m_s`` (top of the colour scale),
        ``alpha_range_deg`` and ``speed_range_m_s`` (the library's flow
        conditions), ``credibility``, ``colours`` (the 256 RGB levels of the colour map).
    """
    outline = _outline(model, body)
    mask = np.asarray(model.field_mask, dtype=bool)
    modes = np.asarray(model.field_modes, dtype=float)
    alpha = np.degrees(np.asarray(model.library_alpha, dtype=float))
    speed = np.asarray(model.library_speed, dtype=float)
    return {
        "scenario": model.scenario.name,
        "n_sensors": int(model.layout.n_sensors),
        "sensor_xy_m": [[float(z.real), float(z.imag)] for z in model.layout.z],
        "outline_xy_m": np.column_stack([outline.real, outline.imag]).tolist(),
        "field": {
            "x_m": np.asarray(model.field_x, dtype=float).tolist(), "y_m": np.asarray(model.field_y, dtype=float).tolist(),
            "mask": _b64(mask, np.uint8), "n_points": int(mask.sum()), "channels": field_channels(model),
            "n_modes": int(modes.shape[1]), "modes": _b64(modes, "<f4"), "mean": _b64(model.field_mean, "<f4"),
        },
        "speed_max_m_s": _library_vmax(model),
        "alpha_range_deg": [float(alpha.min()), float(alpha.max())] if alpha.size else [-20.0, 20.0],
        "speed_range_m_s": [float(speed.min()), float(speed.max())] if speed.size else [0.0, 0.5],
        "credibility": float(model.credibility),
        "colours": VIRIDIS.astype(int).tolist(),
    }


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def shown_pressures(model, pressures):
    """The readings as the estimator uses them: after the tare of ``lateralline calibrate`` when the model has one.

    Parameters
    ----------
    model : OfflineModel
        Its ``calibration`` (if it has one) is applied.
    pressures : array_like, shape (N,)
        The readings as they came in [Pa], NaN missing.

    Returns
    -------
    numpy.ndarray, shape (N,)
        [Pa]; the readings themselves for a model without calibration.
    """
    p = np.asarray(pressures, dtype=float).ravel()
    calibration = getattr(model, "calibration", None)
    return p if calibration is None else np.asarray(calibration.apply(p), dtype=float)


def sample_frame(index, pressures, estimate):
    """One sample as the live views show it (JSON-ready; NaN becomes null).

    Parameters
    ----------
    index : int
        0-based number of the sample in the stream.
    pressures : array_like, shape (N,)
        The readings [Pa], NaN where missing.
    estimate : Estimate
        The estimator's result for them.

    Returns
    -------
    dict
        ``i``, ``t_s``, ``alpha_deg``, ``alpha_median_deg``,
        ``alpha_interval_deg`` (2,), ``speed_m_s``, ``speed_median_m_s``,
        ``speed_interval_m_s`` (2,), ``health``, ``faults`` (1-based sensor
        -> kind), ``coefficients`` (O,) (MAP), ``pressures_pa`` (N,).
    """
    e = estimate
    return {
        "i": int(index), "t_s": float(e.time),
        "alpha_deg": _finite(np.degrees(e.alpha)), "alpha_median_deg": _finite(np.degrees(e.alpha_median)),
        "alpha_interval_deg": [_finite(a) for a in np.degrees(e.alpha_interval)],
        "speed_m_s": _finite(e.speed), "speed_median_m_s": _finite(e.speed_median),
        "speed_interval_m_s": [_finite(s) for s in e.speed_interval],
        "health": e.health, "faults": {str(k + 1): v for k, v in sorted((e.faults or {}).items())},
        "coefficients": [_finite(c) for c in e.coefficients],
        "pressures_pa": [_finite(p) for p in np.asarray(pressures, dtype=float).ravel()],
    }
