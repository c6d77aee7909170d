"""The ``lateralline`` command: a thin typer app over the workflow API (``lateralline --help``)."""

# the order of these imports is the order of the commands in --help: ruff must not sort them
# isort: off
from .app import app, config_app, main
from . import studies  # noqa: E402,F401  (registers the study commands, in the order --help lists them)
from . import live  # noqa: E402,F401  (then the live-stage commands)
from . import wake  # noqa: E402,F401  (then the wake study)
from . import data  # noqa: E402,F401  (then lateralline import)
from . import cfd  # noqa: E402,F401  (then lateralline cfd)
# isort: on

__all__ = ["app", "config_app", "main"]
