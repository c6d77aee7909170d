"""Writing OpenFOAM dictionaries explicitly from Python values.

Every dictionary of a case is written out in full (no ``#include``,
``#codeStream`` or coded function objects: OpenFOAM refuses code compilation
when run as root). Python values map to OpenFOAM syntax as follows:

- ``dict``: a ``{ ... }`` sub-dictionary (insertion order kept);
- ``tuple``: a space-separated list in parentheses, ``(1 0 0)``;
- ``list``: one entry per line in parentheses (lists of vectors, patches...);
- ``bool``: ``true``/``false``; numbers with full precision (``repr``);
- ``str``: written verbatim (a word, ``uniform (0 0 0)``, a quoted regex...);
- :class:`Raw`: verbatim text, e.g. a ``nonuniform List<vector>`` block.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..io.files import write_text

__all__ = ["Raw", "format_value", "format_dict", "write_foam_dict", "nonuniform_field"]


class Raw(str):
    """Text written verbatim as the value of an entry."""


def _num(v):
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    f = float(v)
    if not np.isfinite(f):
        raise ValueError(f"non-finite value {f!r} in an OpenFOAM dictionary")
    return repr(f)


def format_value(v, indent=0):
    """OpenFOAM text of one value.

    Parameters
    ----------
    v : object
        ``dict``, ``tuple``, ``list``, number, ``bool`` or ``str``.
    indent : int
        Indentation level (4 spaces each) of the enclosing entry.

    Returns
    -------
    str
        The text (without the terminating semicolon).
    """
    pad = "    " * indent
    if isinstance(v, dict):
        return "\n" + pad + "{\n" + format_dict(v, indent + 1) + pad + "}"
    if isinstance(v, tuple):
        return "(" + " ".join(format_value(x, indent) for x in v) + ")"
    if isinstance(v, list):
        inner = "".join(pad + "    " + format_value(x, indent + 1).lstrip("\n") + "\n" for x in v)
        return "\n" + pad + "(\n" + inner + pad + ")"
    if isinstance(v, str):
        return str(v)
    if isinstance(v, np.ndarray):
        return format_value(tuple(v.tolist()), indent)
    return _num(v)


def format_dict(d, indent=0):
    """Entries of a dictionary, one per line.

    Parameters
    ----------
    d : dict
        Keys (str) to values (see :func:`format_value`).
    indent : int
        Indentation level.

    Returns
    -------
    str
        ``key value;`` lines (sub-dictionaries without a semicolon).
    """
    pad = "    " * indent
    out = []
    for k, v in d.items():
        if isinstance(v, dict):
            out.append(f"{pad}{k}{format_value(v, indent)}\n")
        else:
            out.append(f"{pad}{k:<15} {format_value(v, indent)};\n")
    return "".join(out)


def write_foam_dict(path, obj_name, entries, cls="dictionary", location=None):
    """Write an OpenFOAM dictionary file with its ``FoamFile`` header, atomically.

    Parameters
    ----------
    path : str or Path
        Destination (parent directories are created).
    obj_name : str
        ``object`` entry of the header (usually the file name).
    entries : dict
        The content (see :func:`format_value`).
    cls : str
        ``class`` entry (``dictionary``, ``volVectorField``...).
    location : str, optional
        ``location`` entry (``"system"``, ``"0"``...).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    head = {"version": 2.0, "format": "ascii", "class": cls}
    if location is not None:
        head["location"] = f'"{location}"'
    head["object"] = obj_name
    text = ("// written by lateralline.cfd\nFoamFile\n{\n" + format_dict(head, 1) + "}\n\n" + format_dict(entries)
            + "\n// end\n")
    write_text(path, text)


def nonuniform_field(values):
    """A ``nonuniform List<scalar|vector>`` value for an internal field.

    Parameters
    ----------
    values : ndarray, shape (N,) or (N, 3)
        Cell values (scalars or 3-vectors).

    Returns
    -------
    Raw
        The text of the value.
    """
    a = np.asarray(values, dtype=float)
    if not np.all(np.isfinite(a)):
        raise ValueError("non-finite values in a nonuniform field")
    if a.ndim == 1:
        body = "\n".join(f"{x:.9g}" for x in a)
        return Raw(f"nonuniform List<scalar>\n{len(a)}\n(\n{body}\n)")
    body = "\n".join(f"({x:.9g} {y:.9g} {z:.9g})" for x, y, z in a)
    return Raw(f"nonuniform List<vector>\n{len(a)}\n(\n{body}\n)")
