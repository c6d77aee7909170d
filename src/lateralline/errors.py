"""Domain exceptions.

Every exception raised deliberately by lateralline subclasses both
:class:`LateralLineError` (so a caller can catch "anything this library
rejected") and the closest built-in (so ordinary ``except ValueError`` code
keeps working).
"""

from __future__ import annotations

__all__ = [
    "LateralLineError",
    "ConfigError",
    "GeometryError",
    "ModelFileError",
    "StreamError",
    "NotFittedError",
    "WorkerError",
    "RequiresFit",
]


class LateralLineError(Exception):
    """Base class of all errors raised on purpose by lateralline.

    Examples
    --------
    >>> import lateralline as ll
    >>> try:
    ...     ll.load_scenario("joukowski", ["body.chord_m=-1"])
    ... except ll.LateralLineError as exc:   # also a ValueError: ConfigError
    ...     print(type(exc).__name__, isinstance(exc, ValueError))
    ConfigError True
    """


class ConfigError(LateralLineError, ValueError):
    """A scenario or argument value is invalid (unknown key, bad range...)."""


class GeometryError(LateralLineError, ValueError):
    """A point or body is geometrically invalid (inside the body, off the surface...)."""


class ModelFileError(LateralLineError, ValueError):
    """A results or model file is missing, truncated or inconsistent."""


class StreamError(LateralLineError, ValueError):
    """A live pressure stream is malformed (unparsable line, time not increasing...)."""


class NotFittedError(LateralLineError, AttributeError):
    """A model's fitted attribute was asked for before ``fit`` (or loading) set it."""


class WorkerError(LateralLineError, RuntimeError):
    """A worker process (e.g. of ``lateralline reproduce``) ended without returning its results."""


class RequiresFit:
    """Mixin: asking for a fitted attribute (``name_``) before ``fit`` raises :class:`NotFittedError`, not AttributeError."""

    def __getattr__(self, name):
        if (name.endswith("_") or hasattr(type(self), name)) and not name.startswith("_"):  # a property that needs a fit
            raise NotFittedError(f"{type(self).__name__} is not fitted: call fit(...) first ({name} needs it)")
        raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
