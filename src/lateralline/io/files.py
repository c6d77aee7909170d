"""The one atomic write: every file lateralline writes goes to a temporary sibling first and is renamed at the end."""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["atomic_write", "write_text"]


def atomic_write(path, writer):
    """Write ``path`` through ``writer(tmp_path)`` so that readers see the old file or the whole new one.

    The temporary file lies next to ``path`` (same directory, so the final
    ``os.replace`` is an atomic rename on the same file system) under a
    hidden name unique to this process; it is removed if ``writer`` fails.

    Parameters
    ----------
    path : str or pathlib.Path
        The file to (re)write.
    writer : callable
        Called once as ``writer(tmp)`` with a :class:`pathlib.Path` to write the
        whole content to.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.part")
    try:
        writer(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_text(path, text):
    """Write text (UTF-8) atomically with :func:`atomic_write`.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.
    text : str
        Its whole content.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    return atomic_write(path, lambda p: p.write_text(text, encoding="utf-8"))
