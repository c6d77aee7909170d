"""Docstring texts that several functions share, written once and filled in where each function is defined.

Where the same concept recurs (the time step of every ``predict`` and
``step``, the shared sections of every snapshot reader), its numpydoc text is
a module constant next to the code it describes, and each docstring names it
on a line of its own, ``{name}``, that :func:`fill` replaces when the module
is imported (:func:`append` adds it at the end); ``help()``, Sphinx and
tests/test_docstrings.py see the full text.
"""

from __future__ import annotations

import inspect
import re

__all__ = ["fill", "append"]

_PLACEHOLDER = re.compile(r"^([ \t]*)\{(\w+)\}[ \t]*$", re.MULTILINE)


def _indented(lines, indent):
    return "\n".join(indent + line if line else "" for line in lines)


def fill(**parts):
    """Decorator that puts shared texts into the docstring of a function or class.

    Every line of the docstring that holds only ``{name}`` is replaced by the
    text ``parts[name]``, each of its lines indented as the placeholder is.  A
    placeholder without a text, or a text without a placeholder, raises (a
    typo would otherwise leave a placeholder in the documentation).  Without
    docstrings (``python -OO``) the object is returned as it is.

    Parameters
    ----------
    **parts : str
        The texts by placeholder name; common leading white space is removed
        (:func:`inspect.cleandoc`), so they may be written indented.

    Returns
    -------
    callable
        The decorator: it fills in ``obj.__doc__`` and returns ``obj``.

    Raises
    ------
    KeyError
        On a placeholder that names no text.
    ValueError
        If a text is not used by the docstring.
    """
    texts = {name: inspect.cleandoc(text) for name, text in parts.items()}

    def decorate(obj):
        doc = obj.__doc__
        if doc is None:
            return obj
        used = set()

        def put(match):
            indent, name = match.groups()
            if name not in texts:
                raise KeyError(f"{obj.__qualname__}: no text for the docstring placeholder {{{name}}}")
            used.add(name)
            return _indented(texts[name].splitlines(), indent)

        obj.__doc__ = _PLACEHOLDER.sub(put, doc)
        unused = sorted(set(texts) - used)
        if unused:
            raise ValueError(f"{obj.__qualname__}: its docstring has no placeholder for {unused}")
        return obj

    return decorate


def append(text):
    """Decorator that ends the docstring of a function or class with a shared text (sections after its own).

    Parameters
    ----------
    text : str
        The sections; common leading white space is removed, and each line
        is indented as the docstring's body.

    Returns
    -------
    callable
        The decorator: it extends ``obj.__doc__`` and returns ``obj``.
    """
    lines = inspect.cleandoc(text).splitlines()

    def decorate(obj):
        doc = obj.__doc__
        if doc is None:
            return obj
        body = [line for line in doc.expandtabs().splitlines()[1:] if line.strip()]
        indent = " " * min((len(line) - len(line.lstrip()) for line in body), default=0)
        obj.__doc__ = doc.rstrip() + "\n\n" + _indented(lines, indent) + "\n" + indent
        return obj

    return decorate
