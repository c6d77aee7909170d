"""Reading scenarios: built-in defaults, TOML files and ``--set`` overrides, and writing them as TOML.

Sources, later ones winning: the built-in defaults, the built-in scenario
(``circle``, ``joukowski``, ``naca0012``, ``fish``) or a TOML file, then
``section.key=value`` overrides.  Unknown sections or keys and values of the
wrong type are errors that name them.  What is read here is not yet
*resolved*: settings that derive from the body (the field grid, the
inertia) stay NaN until :func:`lateralline.offline.resolve_scenario` fills
them in (:func:`lateralline.load_scenario` does both).
"""

from __future__ import annotations

import difflib
import tomllib
from dataclasses import fields, replace
from pathlib import Path
from typing import get_type_hints

import tomli_w

from ..errors import ConfigError
from .sections import BUILTIN, LIST_ELEMENTS, SECTIONS, Scenario
from .validation import validate

__all__ = ["read_scenario", "parse_override", "scenario_to_toml", "scenario_from_toml"]


def _coerce(section, key, value, typ):
    where = f"{section}.{key}"
    if typ is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where} must be true or false, got {value!r}")
    if typ is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ConfigError(f"{where} must be an integer, got {value!r}")
    if typ is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(f"{where} must be a number, got {value!r}")
    if typ is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{where} must be a string, got {value!r}")
    if typ is list:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return [value]
        if isinstance(value, list):
            return value
        raise ConfigError(f"{where} must be a list, got {value!r}")
    return value



def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_list(section, key, values):
    kind = LIST_ELEMENTS.get((section, key))
    if kind == "number" and not all(_is_number(v) for v in values):
        raise ConfigError(f"{section}.{key} must be a list of numbers, got {values!r}")
    if kind == "pair" and not all(isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v) for v in values):
        raise ConfigError(f"{section}.{key} must be a list of [x, y] number pairs, got {values!r}")
    return values


def _suggest(name, options):
    close = difflib.get_close_matches(name, options, n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(sorted(options))})"


def _apply(scenario: Scenario, data: dict, origin: str):
    changes = {}
    for sec, values in data.items():
        if sec == "name":
            changes["name"] = str(values)
            continue
        if sec not in SECTIONS:
            raise ConfigError(f"unknown scenario section {sec!r} in {origin}{_suggest(sec, list(SECTIONS))}")
        if not isinstance(values, dict):
            raise ConfigError(f"scenario section {sec!r} in {origin} must be a table")
        cls = SECTIONS[sec]
        hints = get_type_hints(cls)
        names = [f.name for f in fields(cls)]
        current = changes.get(sec, getattr(scenario, sec))
        upd = {}
        for key, value in values.items():
            if key not in names:
                raise ConfigError(f"unknown scenario key {sec}.{key} in {origin}{_suggest(key, names)}")
            upd[key] = _coerce(sec, key, value, hints[key])
            if hints[key] is list:
                _check_list(sec, key, upd[key])
        changes[sec] = replace(current, **upd)
    return replace(scenario, **changes)


def parse_override(text):
    """Parse ``section.key=value`` (value in TOML syntax, bare words as strings).

    Parameters
    ----------
    text : str
        One override such as ``motion.speed_m_s=0.25`` or
        ``sensors.angles_deg=[160, 200]``; a value that is not valid TOML is
        taken as a plain string.

    Returns
    -------
    dict
        ``{section: {key: value}}``; section and key are not checked here.

    Raises
    ------
    ConfigError
        If ``text`` has no ``=`` or its key is not of the form ``section.key``.
    """
    if "=" not in text:
        raise ConfigError(f"override {text!r} must look like section.key=value")
    lhs, rhs = text.split("=", 1)
    parts = lhs.strip().split(".")
    if len(parts) != 2 or not all(parts):
        raise ConfigError(f"override key {lhs.strip()!r} must look like section.key")
    try:
        value = tomllib.loads(f"v = {rhs.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs.strip()
    return {parts[0]: {parts[1]: value}}


def read_scenario(source="joukowski", overrides=()):
    """Read and check a scenario, without resolving the settings derived from the body.

    Parameters
    ----------
    source : str or pathlib.Path
        A built-in scenario (:data:`~lateralline.scenario.BUILTIN`) or a path
        to a TOML file; file names inside it (``body.contour``,
        ``mapping.file``, ``library.file``, ``truth.file``) are taken relative to the file.
    overrides : sequence of str
        ``section.key=value`` strings, applied in order.

    Returns
    -------
    Scenario
        Checked by :func:`~lateralline.scenario.validate`; the field grid's
        extent and the inertia may still be NaN ("derive from the body"):
        :func:`lateralline.load_scenario` resolves them.

    Raises
    ------
    ConfigError
        If the source is neither a built-in nor a readable TOML file, or a
        setting is unknown, of the wrong type or out of range.
    """
    source = str(source)
    scenario = Scenario()
    if source in BUILTIN:
        scenario = _apply(replace(scenario, name=source), BUILTIN[source], f"built-in scenario {source!r}")
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError(f"scenario {source!r} is neither a built-in ({', '.join(BUILTIN)}) nor a file")
        try:
            data = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot parse scenario file {source!r}: {exc}") from None
        for sec, key in (("body", "contour"), ("mapping", "file"), ("library", "file"), ("truth", "file")):
            value = data.get(sec, {}).get(key) if isinstance(data.get(sec), dict) else None
            if isinstance(value, str) and value and (path.parent / value).exists():
                data[sec][key] = str((path.parent / value).resolve())  # relative to the scenario file
        scenario = _apply(replace(scenario, name=path.stem), data, repr(source))
    for text in overrides:
        scenario = _apply(scenario, parse_override(text), f"--set {text!r}")
    validate(scenario)
    return scenario


def scenario_to_toml(scenario: Scenario):
    """The scenario as TOML text (loadable by :func:`read_scenario`).

    Parameters
    ----------
    scenario : Scenario
        Any scenario.

    Returns
    -------
    str
        TOML text with a ``name`` key and one table per section.
    """
    data = scenario.to_dict()
    return tomli_w.dumps(data)


def scenario_from_toml(text, name="scenario", origin="scenario text"):
    """Read and check a scenario from TOML text (as written by :func:`scenario_to_toml`).

    Parameters
    ----------
    text : str
        TOML with the sections of :class:`Scenario`; a ``name`` key, if
        present, names the scenario.
    name : str
        Name used when the text has no ``name`` key.
    origin : str
        Where the text comes from, for error messages.

    Returns
    -------
    Scenario
        Checked as by :func:`read_scenario` (relative file names are not
        resolved: there is no directory to resolve them against).

    Raises
    ------
    ConfigError
        If the text is not valid TOML or holds an unknown or invalid setting.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"cannot parse {origin}: {exc}") from None
    scenario = _apply(Scenario(name=name), data, origin)
    validate(scenario)
    return scenario


