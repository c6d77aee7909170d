"""The commented scenario template of ``lateralline init``: every key, its meaning, unit and default."""

from __future__ import annotations

from dataclasses import fields

import tomli_w

from .sections import SECTIONS, Scenario

__all__ = ["scenario_template"]

_UNITS = (("_kg_m3", "kg/m^3"), ("_kg_m2", "kg m^2"), ("_m2_s", "m^2/s"), ("_m_s", "m/s"), ("_n_m", "N m"),
          ("_deg", "deg"), ("_hz", "Hz"), ("_pa", "Pa"), ("_m", "m"), ("_s", "s"))


def _key_comments(cls):
    """``{key: comment}`` from the ``#:`` comments of a section dataclass's source."""
    import ast
    import inspect

    lines = inspect.getsource(cls).splitlines()
    out = {}
    for node in ast.parse("\n".join(lines)).body[0].body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            line = lines[node.lineno - 1]
            out[node.target.id] = line.split("#:", 1)[1].strip() if "#:" in line else ""
    return out


def _literal(value):
    """One TOML value on one line."""
    if isinstance(value, list):
        return "[" + ", ".join(_literal(v) for v in value) + "]"
    return tomli_w.dumps({"v": value}).strip()[len("v = "):]


def scenario_template():
    """A commented scenario TOML with every key of every section at its default.

    Generated from the section dataclasses and their ``#:`` comments, so it
    lists exactly the keys :func:`load_scenario` accepts; loading it gives the
    default scenario (``joukowski``) under the file's name.

    Returns
    -------
    str
        TOML text: a header, then per section its description and, per key,
        a comment with its meaning, unit and default above ``key = default``.
    """
    out = [
        "# lateralline scenario: your robot, its operating envelope, sensors, noise and filter.",
        "# Every key is listed at its default; units are in the key names ([m], [deg], [m/s]...).",
        "# Offline stage:  lateralline build scenario.toml --out model.nc",
        "# Live stage:     lateralline track model.nc --input pressures.csv",
        "# Check the resolved values with: lateralline config show scenario.toml",
    ]
    defaults = Scenario()
    for sec, cls in SECTIONS.items():
        doc = (cls.__doc__ or "").strip().splitlines()[0]
        out += ["", f"# {doc}", f"[{sec}]"]
        comments = _key_comments(cls)
        for f in fields(cls):
            value = getattr(getattr(defaults, sec), f.name)
            literal = _literal(value)
            note = comments.get(f.name, "")
            unit = next((u for suffix, u in _UNITS if f.name.endswith(suffix)), None)
            if unit and f"[{unit}]" not in note:
                note = f"{note} [{unit}]".strip()
            out.append(f"# {note + '; ' if note else ''}default: {literal}")
            out.append(f"{f.name} = {literal}")
    return "\n".join(out) + "\n"
