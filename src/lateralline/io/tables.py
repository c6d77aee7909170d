"""PIV vector files: one CSV/TSV/whitespace table per snapshot, columns x, y, u, v and optionally p.

Headers as PIV software writes them are understood: the column name is the
first word, case-insensitive (``x``, ``y``, ``u``, ``v``, ``p``; also
``vx``/``vy``, ``ux``/``uy``, ``pressure``), and a unit in brackets or
parentheses after it converts to SI (``x [mm]``, ``u (mm/s)``, ``p [kPa]``).
Other names are given with ``columns={"x": "X-position", ...}``.  Lines
starting with ``#`` or ``%`` before the header are comments.  The points are
scattered (the vector positions) and must be the same in every file of a
set.  A missing value (NaN, or an empty cell) is refused naming the file and
its line: mask or fill it before import.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np

from ..errors import ModelFileError
from .checked import snapshot_set

__all__ = ["UNITS", "read_vector_file"]

#: SI factors of the units a header may carry.
UNITS = {"m": 1.0, "mm": 1e-3, "cm": 1e-2, "px": None, "m/s": 1.0, "mm/s": 1e-3, "cm/s": 1e-2, "pa": 1.0, "kpa": 1e3, "": 1.0}
_ALIASES = {"vx": "u", "ux": "u", "vy": "v", "uy": "v", "pressure": "p", "u_x": "u", "u_y": "v"}


def _parse_header(cells):
    out = {}
    for i, cell in enumerate(cells):
        m = re.match(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*(?:[\[(]\s*([^\])]*)\s*[\])])?", cell)
        if not m:
            continue
        name = m.group(1).lower()
        out.setdefault(_ALIASES.get(name, name), (i, (m.group(2) or "").strip().lower(), cell.strip()))
    return out


def _split(line, delimiter):
    return line.split(delimiter) if delimiter else line.split()


def read_vector_file(path, extra=None, columns=None, delimiter=None):
    """One snapshot from a PIV vector table.

    Parameters
    ----------
    path : str or pathlib.Path
        The table (``.csv``, ``.tsv``, ``.txt``, ``.dat``).
    extra : dict, optional
        Flow parameters of the snapshot (``speed``, ``alpha``, ``times``, shape (1,)),
        from :class:`~lateralline.io.readers.FileParameters`.
    columns : dict, optional
        Our name (``x``, ``y``, ``u``, ``v``, ``p``) -> the file's header name.
    delimiter : str, optional
        Column separator; recognised (tab, comma, semicolon or white space) if None.

    Returns
    -------
    SnapshotSet
        One snapshot at scattered points, with ``p`` if the file has it.

    Raises
    ------
    ModelFileError
        A missing column (the message lists the columns found), a unit it
        does not know, a cell that is not a number, or a missing value.
    """
    path = Path(path)
    where = str(path)
    try:
        text = path.read_text(encoding="utf-8-sig", errors="strict")
    except UnicodeDecodeError:
        raise ModelFileError(f"{where}: not a text table") from None
    lines = text.splitlines()
    start = next((i for i, ln in enumerate(lines) if ln.strip() and not ln.lstrip().startswith(("#", "%"))), None)
    if start is None:
        raise ModelFileError(f"{where}: empty table")
    head = lines[start]
    if delimiter is None:
        delimiter = next((d for d in ("\t", ",", ";") if d in head), None)
    header = _parse_header(_split(head, delimiter))
    found = ", ".join(cell for _, _, cell in header.values()) or "none"
    columns = dict(columns or {})
    if columns:
        by_cell = {cell.lower(): v for v in header.values() for cell in [v[2]]}
        for ours, theirs in columns.items():
            if theirs.lower() not in by_cell:
                raise ModelFileError(f"{where}: no column {theirs!r} (for {ours}); columns found: {found}")
            header[ours] = by_cell[theirs.lower()]
    for need in ("x", "y", "u", "v"):
        if need not in header:
            raise ModelFileError(f"{where}: no column {columns.get(need, need)!r}; columns found: {found}")
    body = "\n".join(lines[start + 1 :])
    try:
        table = np.loadtxt(io.StringIO(body), delimiter=delimiter, ndmin=2, dtype=float)
    except ValueError as exc:
        raise ModelFileError(f"{where}: {exc}") from None
    if table.shape[0] == 0:
        raise ModelFileError(f"{where}: no data rows")
    ncol = len(_split(head, delimiter))
    if table.shape[1] != ncol:
        raise ModelFileError(f"{where}: {table.shape[1]} columns of data under a header of {ncol}")
    values = {}
    for name in ("x", "y", "u", "v", "p"):
        if name not in header:
            continue
        col, unit, cell = header[name]
        factor = UNITS.get(unit)
        if factor is None:
            raise ModelFileError(f"{where}: column {cell!r} has unit {unit!r}; known units: {', '.join(k for k, f in UNITS.items() if k and f)}")
        values[name] = table[:, col] * factor
        bad = np.flatnonzero(~np.isfinite(values[name]))
        if bad.size:
            raise ModelFileError(f"{where}: {bad.size} missing (NaN) values in column {cell!r}, first on data line {bad[0] + 1}")
    extra = dict(extra or {})
    return snapshot_set(
        where, field_points=values["x"] + 1j * values["y"], u=values["u"][None], v=values["v"][None],
        p=values["p"][None] if "p" in values else None, attrs={"source": f"PIV vector files ({path.suffix})"}, **extra,
    )
