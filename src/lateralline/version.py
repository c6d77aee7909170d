"""The version of lateralline, in one place: the git tag, through setuptools-scm.

Building or installing the package (``pip install .``, ``python -m build``)
writes ``_version.py`` from the latest tag (``v0.2.0`` gives ``0.2.0``;
commits after it ``0.2.1.devN+gHASH``; no git metadata: the fallback of
``[tool.setuptools_scm]`` in pyproject.toml).  A source tree used without
installing (``PYTHONPATH=src``) has no ``_version.py``: then the version
is that of the installed distribution, or ``0+unknown``.
"""

__all__ = ["__version__"]

try:
    from ._version import __version__
except ImportError:  # a source tree that was never built
    from importlib.metadata import PackageNotFoundError, version

    try:
        __version__ = version("lateralline")
    except PackageNotFoundError:
        __version__ = "0+unknown"
