"""The one range check of numbers given to the numerics (each stage's own physical checks call it)."""

from __future__ import annotations

import math

from .errors import ConfigError

__all__ = ["check_number"]


def check_number(name, value, *, positive=False, nonnegative=False):
    """A finite number, optionally positive or non-negative, as a float.

    Parameters
    ----------
    name : str
        What the value is, with its unit (``"inertia J [kg m^2]"``), for the message.
    value : float
        The value to check.
    positive, nonnegative : bool
        Also require ``value > 0`` or ``value >= 0``.

    Returns
    -------
    float
        ``float(value)``.

    Raises
    ------
    ConfigError
        ``"<name> must be a positive number, got <value>"`` (or non-negative,
        or finite) when the value fails.
    """
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not math.isfinite(v) or (positive and v <= 0) or (nonnegative and v < 0):
        need = "positive" if positive else "non-negative" if nonnegative else "finite"
        raise ConfigError(f"{name} must be a {need} number, got {value!r}")
    return v
