"""Checks of a scenario's settings that need neither the body nor the POD (those are made where they are built)."""

from __future__ import annotations

from .._docstrings import fill
from ..errors import ConfigError
from .bounds import SCENARIO_PARAMETER, check_bounds, check_relations
from .budget import check_budget
from .sections import CHOICES, PlacementSection, Scenario

__all__ = ["validate", "check_within_library", "check_in_range"]


@fill(scenario=SCENARIO_PARAMETER)
def validate(scenario: Scenario, parts=("library", "probes", "panels", "filter", "run")):
    """Check every setting that needs neither the body nor the POD: the one validation layer.

    ``lateralline config show`` and every command call it (through
    :func:`~lateralline.scenario.read_scenario`), so a scenario that one
    command refuses is refused by all and by ``config show``.  In order:
    the choices (:data:`~lateralline.scenario.CHOICES`), the physical bounds
    of every number (:data:`~lateralline.scenario.bounds.BOUNDS`), the
    relations between settings, the closed-loop and placement settings, and
    the predicted memory and time against the budget
    (:func:`~lateralline.scenario.budget.check_budget`).  What needs the body
    or the POD (sensors on the surface, modes that can represent alpha and
    Q) is checked where those are built, in :mod:`lateralline.offline`.

    Parameters
    ----------
    {scenario}
    parts : sequence of str
        The parts whose cost is checked (:func:`~lateralline.scenario.budget.estimate_cost`).

    Raises
    ------
    ConfigError
        Naming the first key whose value is non-finite, out of range, not
        one of its choices, in conflict with another, or too costly.
    """
    for (sec, key), options in CHOICES.items():
        value = getattr(getattr(scenario, sec), key)
        if value not in options:
            raise ConfigError(f"{sec}.{key} must be {_one_of(options)}, got {value!r}")
    c = scenario.control
    if c.inertia_kg_m2 == c.inertia_kg_m2 and not c.inertia_kg_m2 > 0:
        raise ConfigError(f"control.inertia_kg_m2 must be positive (or nan to derive it from the body), got {c.inertia_kg_m2!r}")
    check_bounds(scenario)
    check_relations(scenario)
    m = scenario.motion
    if m.duration_s * m.sample_rate_hz > 1e6:
        raise ConfigError(
            f"motion.duration_s x motion.sample_rate_hz = {m.duration_s * m.sample_rate_hz:.3g} samples; at most 1e6 are allowed"
        )
    _validate_placement(scenario.placement)
    check_budget(scenario, parts)


def _validate_placement(p: PlacementSection):
    checks = [
        (p.nominal_speed_m_s > 0, f"placement.nominal_speed_m_s must be positive, got {p.nominal_speed_m_s!r}"),
        (0 < p.epsilon_fraction <= 0.5, f"placement.epsilon_fraction must be in (0, 0.5], got {p.epsilon_fraction!r}"),
        (0 <= p.min_separation_deg < 90, f"placement.min_separation_deg must be in [0, 90), got {p.min_separation_deg!r}"),
        (0.05 <= p.angle_step_deg <= 30, f"placement.angle_step_deg must be in [0.05, 30], got {p.angle_step_deg!r}"),
        (0 <= p.gamma_min_deg < p.gamma_max_deg <= 180,
         f"placement needs 0 <= gamma_min_deg < gamma_max_deg <= 180, got {p.gamma_min_deg!r}, {p.gamma_max_deg!r}"),
        (p.arc_min_deg < p.arc_max_deg <= p.arc_min_deg + 360,
         f"placement needs arc_min_deg < arc_max_deg <= arc_min_deg + 360, got {p.arc_min_deg!r}, {p.arc_max_deg!r}"),
        (len(p.weights) == 3 and all(w >= 0 for w in p.weights),
         f"placement.weights must be three non-negative numbers l1, l2, l3, got {p.weights!r}"),
        (p.n_sensors >= 2, f"placement.n_sensors must be at least 2, got {p.n_sensors}"),
        (p.envelope_stride >= 1, f"placement.envelope_stride must be at least 1, got {p.envelope_stride}"),
        (p.mc_seeds >= 0 and p.mc_random >= 0,
         f"placement.mc_seeds and mc_random must be non-negative, got {p.mc_seeds}, {p.mc_random}"),
    ]
    for ok, message in checks:
        if not ok:
            raise ConfigError(message)




def _one_of(options):
    quoted = [repr(o) for o in options]
    return " or ".join(quoted) if len(quoted) <= 2 else ", ".join(quoted[:-1]) + " or " + quoted[-1]


def check_within_library(scenario: Scenario, speed, alpha_lo_deg, alpha_hi_deg, what):
    """Refuse flow conditions outside the library's (Q, alpha) range (the filter grid only covers the library).

    Parameters
    ----------
    scenario : Scenario
        Supplies the ``library`` range.
    speed : float
        Flow speed of the study [m/s].
    alpha_lo_deg, alpha_hi_deg : float
        Range of angles of attack the study visits [deg].
    what : str
        What visits the angles, for the message: a key such as
        ``"control.alpha0_deg"`` (a single angle) or ``"the motion"``.

    Raises
    ------
    ConfigError
        Naming the setting, its value and the library's range.
    """
    lib = scenario.library
    check_in_range(speed, alpha_lo_deg, alpha_hi_deg, what, (lib.speed_min_m_s, lib.speed_max_m_s), (lib.alpha_min_deg, lib.alpha_max_deg))


def check_in_range(speed, alpha_lo_deg, alpha_hi_deg, what, speed_range, alpha_range_deg, source="the library range",
                   speed_hint="widen library.speed_min_m_s/speed_max_m_s", alpha_hint="widen library.alpha_min_deg/alpha_max_deg"):
    """Refuse flow conditions outside a (Q, alpha) range: THE range check (of the model's library, of a truth library).

    Parameters
    ----------
    speed : float
        Flow speed of the study [m/s].
    alpha_lo_deg, alpha_hi_deg : float
        Range of angles of attack the study visits [deg].
    what : str
        What visits the angles, for the message.
    speed_range : tuple of float
        (lowest, highest) speed covered [m/s].
    alpha_range_deg : tuple of float
        (lowest, highest) angle covered at that speed [deg].
    source : str
        What covers the range, for the message.
    speed_hint, alpha_hint : str
        What to do about it, for the message.

    Raises
    ------
    ConfigError
        Naming the setting, its value and the range.
    """
    (q_lo, q_hi), (a_lo, a_hi) = speed_range, alpha_range_deg
    if not q_lo - 1e-12 <= speed <= q_hi + 1e-12:
        raise ConfigError(f"motion.speed_m_s = {speed} m/s is outside {source} [{q_lo:g}, {q_hi:g}] m/s: {speed_hint}")
    if alpha_lo_deg < a_lo - 1e-9 or alpha_hi_deg > a_hi + 1e-9:
        where = (f"{what} = {alpha_lo_deg:g} deg is" if alpha_lo_deg == alpha_hi_deg
                 else f"{what} sweeps alpha over [{alpha_lo_deg:g}, {alpha_hi_deg:g}] deg,")
        raise ConfigError(f"{where} outside {source} [{a_lo:g}, {a_hi:g}] deg: {alpha_hint}")
