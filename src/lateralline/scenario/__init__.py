"""Scenarios: every setting of a study, from built-in defaults, TOML files and overrides (settings only).

:func:`read_scenario` reads and checks one; the settings that derive from the
body (field grid, inertia) are filled in later by
:func:`lateralline.offline.resolve_scenario`, since this package imports no
later stage.  :func:`lateralline.load_scenario` does both.
"""

from .loading import parse_override, read_scenario, scenario_from_toml, scenario_to_toml
from .sections import BUILTIN, CHOICES, LIST_ELEMENTS, SECTIONS, Scenario, filter_kind
from .template import scenario_template
from .validation import check_in_range, check_within_library, validate

__all__ = [
    "Scenario", "SECTIONS", "BUILTIN", "CHOICES", "LIST_ELEMENTS", "filter_kind",
    "read_scenario", "parse_override", "scenario_to_toml", "scenario_from_toml",
    "scenario_template", "validate", "check_within_library", "check_in_range",
]
