"""The physical bounds of every numeric setting, in one table, and the rules that relate two settings.

Every number a scenario holds is checked here, before anything is computed,
by :func:`~lateralline.scenario.validate` (which ``lateralline config show``
and every command call).  A value outside its bounds is refused with one
line that names the key, the allowed range with its unit, the value given
and, where it is not obvious, why (``BOUNDS[key].why``).  The bounds are
wide: they exclude what no robot, fluid or flow can be (a density of 0, an
angle of attack of 500 deg, sensors 1e-7 deg apart), not unusual choices.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass

from .._docstrings import append
from ..errors import ConfigError

__all__ = ["Bound", "BOUNDS", "MIN_SENSOR_SEPARATION_DEG", "check_bounds", "check_relations"]

#: The parameter of every check of a scenario's settings.
SCENARIO_PARAMETER = """
scenario : Scenario
    Read but not necessarily resolved.
"""


def _checks_scenario(raises):
    """The docstring's sections of a check of a scenario (its one parameter, and when it raises ConfigError)."""
    return append(f"Parameters\n----------\n{inspect.cleandoc(SCENARIO_PARAMETER)}\n\nRaises\n------\nConfigError\n    {raises}")

#: Smallest polar-angle distance between two sensors [deg]; closer sensors read the same pressure.
MIN_SENSOR_SEPARATION_DEG = 0.05


@dataclass(frozen=True)
class Bound:
    """The allowed range of one numeric key.

    Parameters
    ----------
    lo, hi : float
        Bounds (``-inf``/``inf`` for none).
    lo_open, hi_open : bool
        Exclude the bound itself.
    unit : str
        Unit shown in the message (``"m/s"``).
    why : str
        Why the range is what it is, appended to the message ("" if obvious).
    noun : str
        What the value is (``"speed"``), for the message ("a positive speed ...").
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""
    why: str = ""
    noun: str = "number"

    def holds(self, v):
        """True when ``v`` is finite and within the bounds."""
        if not (isinstance(v, (int, float)) and not isinstance(v, bool)) or not math.isfinite(v):
            return False
        lo_ok = v > self.lo if self.lo_open else v >= self.lo
        hi_ok = v < self.hi if self.hi_open else v <= self.hi
        return lo_ok and hi_ok

    def describe(self):
        """``"a positive speed up to 100 m/s"``, ``"a number in [0, 1)"``..."""
        u = f" {self.unit}" if self.unit else ""
        if self.lo == 0 and self.lo_open and math.isinf(self.hi):
            return f"a positive {self.noun}"
        if self.lo == 0 and self.lo_open:
            return f"a positive {self.noun} up to {self.hi:g}{u}"
        if self.lo == 0 and math.isinf(self.hi):
            return f"a non-negative {self.noun}"
        if math.isinf(self.hi):
            return f"{_a(self.noun)} {self.noun} of at least {self.lo:g}{u}"
        return f"{_a(self.noun)} {self.noun} in {'(' if self.lo_open else '['}{self.lo:g}, {self.hi:g}{')' if self.hi_open else ']'}{u}"


def _a(noun):
    return "an" if noun[0] in "aeiou" else "a"


_POS = dict(lo=0.0, lo_open=True)
_ANGLE = "angles beyond +-180 deg repeat the same flows"

#: ``(section, key) -> Bound`` for every numeric setting (list elements are checked one by one).
BOUNDS = {
    ("body", "chord_m"): Bound(**_POS, hi=100.0, unit="m", noun="length", why="a robot between micrometres and 100 m"),
    ("body", "thickness_m"): Bound(**_POS, hi=100.0, unit="m", noun="length"),
    ("body", "diameter_m"): Bound(**_POS, hi=100.0, unit="m", noun="length"),
    ("body", "circulation_m2_s"): Bound(-1e3, 1e3, unit="m^2/s", noun="circulation"),
    ("body", "n_panels"): Bound(8, 20000, noun="number of panels"),
    ("fluid", "density_kg_m3"): Bound(0.01, 25000.0, unit="kg/m^3", noun="density",
                                      why="from a rarefied gas to denser than mercury; the pressures scale with it"),
    ("fluid", "kinematic_viscosity_m2_s"): Bound(1e-8, 1e-2, unit="m^2/s", noun="kinematic viscosity",
                                                 why="from liquid metals to heavy oils (water: 1e-6)"),
    ("library", "speed_min_m_s"): Bound(**_POS, hi=100.0, unit="m/s", noun="speed"),
    ("library", "speed_max_m_s"): Bound(**_POS, hi=100.0, unit="m/s", noun="speed"),
    ("library", "speed_step_m_s"): Bound(**_POS, hi=100.0, unit="m/s", noun="speed step"),
    ("library", "alpha_min_deg"): Bound(-180.0, 180.0, unit="deg", noun="angle", why=_ANGLE),
    ("library", "alpha_max_deg"): Bound(-180.0, 180.0, unit="deg", noun="angle", why=_ANGLE),
    ("library", "alpha_step_deg"): Bound(**_POS, hi=180.0, unit="deg", noun="angle step"),
    ("library", "probe_step_deg"): Bound(0.01, 30.0, unit="deg", noun="angle step",
                                         why="the probe ring interpolates the modes at the sensors; finer than 0.01 deg adds nothing"),
    ("field", "nx"): Bound(2, math.inf, noun="number of points"),
    ("field", "ny"): Bound(2, math.inf, noun="number of points"),
    ("pod", "n_modes"): Bound(1, 50, noun="number of modes"),
    ("pod", "max_modes_report"): Bound(1, math.inf, noun="number of modes"),
    ("sensors", "angles_deg"): Bound(-720.0, 720.0, unit="deg", noun="angle"),
    ("sensors", "arc_fractions"): Bound(0.0, 1.0, hi_open=True, noun="fraction"),
    ("sensors", "noise_fraction"): Bound(**_POS, hi=10.0, noun="fraction", why="of the dynamic pressure rho Q^2 / 2"),
    ("sensors", "noise_pa"): Bound(0.0, 1e7, unit="Pa", noun="pressure", why="0 uses sensors.noise_fraction"),
    ("filter", "grid_points"): Bound(3, math.inf, noun="number of nodes"),
    ("filter", "margin"): Bound(0.0, 10.0, noun="fraction", why="of the library's coefficient range"),
    ("filter", "diffusion"): Bound(0.0, 10.0, noun="fraction",
                                   why="of the coefficient range per sqrt(s); beyond 10 the prior forgets each sample at once"),
    ("filter", "moving_points"): Bound(0, 1001, noun="number of nodes", why="0 chooses by the mode count; otherwise at least 3"),
    ("filter", "sigma_factor"): Bound(0.5, 50.0, noun="number of standard deviations"),
    ("filter", "particles"): Bound(10, 1e8, noun="number of particles"),
    ("filter", "roughening"): Bound(0.0, 10.0, noun="factor"),
    ("filter", "seed"): Bound(0, math.inf, noun="seed"),
    ("truth", "panels"): Bound(16, 5000, noun="number of panels"),
    ("truth", "steps_per_sample"): Bound(1, 1000, noun="number of steps"),
    ("truth", "pivot_fraction"): Bound(-2.0, 3.0, noun="fraction", why="of the chord from the head, on the chord line"),
    ("motion", "speed_m_s"): Bound(**_POS, hi=100.0, unit="m/s", noun="speed"),
    ("motion", "amplitude_deg"): Bound(-180.0, 180.0, unit="deg", noun="angle"),
    ("motion", "frequency_hz"): Bound(0.0, 1e4, unit="Hz", noun="frequency"),
    ("motion", "offset_deg"): Bound(-180.0, 180.0, unit="deg", noun="angle"),
    ("motion", "duration_s"): Bound(0.0, math.inf, noun="duration"),
    ("motion", "sample_rate_hz"): Bound(**_POS, hi=1e5, unit="Hz", noun="sample rate"),
    ("mapping", "hidden"): Bound(1, math.inf, noun="number of units"),
    ("mapping", "restarts"): Bound(1, math.inf, noun="number"),
    ("mapping", "max_epochs"): Bound(1, math.inf, noun="number"),
    ("mapping", "patience"): Bound(1, math.inf, noun="number"),
    ("mapping", "validation_fraction"): Bound(0.0, 0.9, lo_open=True, hi_open=True, noun="fraction",
                                              why="early stopping needs held-out samples"),
    ("mapping", "test_fraction"): Bound(0.0, 0.9, hi_open=True, noun="fraction"),
    ("mapping", "seed"): Bound(0, math.inf, noun="integer"),
    ("mapping", "compare_hidden"): Bound(1, 1000, noun="number of units"),
    ("mapping", "test_points"): Bound(1, math.inf, noun="number"),
    ("mapping", "alpha_bin_deg"): Bound(**_POS, hi=90.0, unit="deg", noun="angle"),
    ("mapping", "credibility"): Bound(0.0, 1.0, lo_open=True, hi_open=True, noun="probability"),
    ("control", "span_m"): Bound(**_POS, hi=100.0, unit="m", noun="length"),
    ("control", "duration_s"): Bound(**_POS, noun="duration"),
    ("control", "tolerance_deg"): Bound(**_POS, hi=180.0, unit="deg", noun="angle"),
    ("control", "torque_limit_n_m"): Bound(0.0, math.inf, noun="torque", why="0 for no limit"),
    ("run", "seed"): Bound(0, math.inf, noun="integer"),
    ("health", "window_s"): Bound(**_POS, hi=3600.0, unit="s", noun="time"),
    ("health", "false_alarm"): Bound(0.0, 0.5, lo_open=True, noun="probability"),
    ("health", "stuck_samples"): Bound(3, 1e6, noun="number of samples"),
    ("health", "student_dof"): Bound(0.5, 1e6, noun="number", why="Student-t degrees of freedom"),
    ("health", "max_gap_s"): Bound(**_POS, unit="s", noun="time", hi=1e9),
    ("health", "mismatch_window_s"): Bound(**_POS, hi=3600.0, unit="s", noun="time"),
    ("health", "mismatch_false_alarm"): Bound(0.0, 0.5, lo_open=True, noun="probability"),
    ("health", "rate_tolerance"): Bound(**_POS, hi=10.0, noun="fraction"),
    ("health", "fault_memory_s"): Bound(**_POS, hi=3600.0, unit="s", noun="time"),
    ("run", "memory_limit_gb"): Bound(**_POS, noun="size"),
    ("run", "time_limit_s"): Bound(**_POS, noun="time"),
}

#: Keys whose NaN means "derive from the body" (skipped when NaN).
DERIVED = {("field", "x_min_m"), ("field", "x_max_m"), ("field", "y_min_m"), ("field", "y_max_m"), ("control", "inertia_kg_m2")}


def _fail(sec, key, bound, value):
    why = f" ({bound.why})" if bound.why else ""
    need = bound.describe()
    if bound.noun in ("integer",) and bound.lo == 0:
        need = "a non-negative integer"
    raise ConfigError(f"{sec}.{key} must be {need}, got {value!r}{why}")


@_checks_scenario("Naming the key, its allowed range and unit, the value and why.")
def check_bounds(scenario):
    """Refuse the first numeric setting that is non-finite or outside :data:`BOUNDS`."""
    import dataclasses

    for sec_field in dataclasses.fields(scenario):
        section = getattr(scenario, sec_field.name)
        if not dataclasses.is_dataclass(section):
            continue
        for f in dataclasses.fields(section):
            key = (sec_field.name, f.name)
            value = getattr(section, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                if key in DERIVED and value != value:
                    continue
                raise ConfigError(f"{key[0]}.{key[1]} must be a finite number, got {value!r}")
            bound = BOUNDS.get(key)
            if bound is None:
                continue
            for v in value if isinstance(value, list) else [value]:
                if not bound.holds(v):
                    _fail(*key, bound, v if not isinstance(value, list) else value)


def _circular_gap(a, b):
    return abs((a - b + 180.0) % 360.0 - 180.0)


@_checks_scenario("Naming both keys and why they conflict.")
def check_relations(scenario):
    """Refuse settings that are each in bounds but contradict one another."""
    b, lib, s, f, mp = scenario.body, scenario.library, scenario.sensors, scenario.field, scenario.mapping
    if scenario.filter.moving_points in (1, 2):
        raise ConfigError(f"filter.moving_points must be 0 (chosen by the mode count) or at least 3, got {scenario.filter.moving_points}")
    if lib.speed_max_m_s < lib.speed_min_m_s:
        raise ConfigError(f"library.speed_max_m_s ({lib.speed_max_m_s}) is below library.speed_min_m_s ({lib.speed_min_m_s})")
    if lib.alpha_max_deg < lib.alpha_min_deg:
        raise ConfigError(f"library.alpha_max_deg ({lib.alpha_max_deg}) is below alpha_min_deg ({lib.alpha_min_deg})")
    if lib.alpha_max_deg - lib.alpha_min_deg >= 360.0:
        raise ConfigError(f"library.alpha_min_deg .. alpha_max_deg spans {lib.alpha_max_deg - lib.alpha_min_deg:g} deg: "
                          "a range of 360 deg or more holds the same flow twice, so alpha cannot be told apart")
    if b.kind == "joukowski" and not b.thickness_m < 0.5 * b.chord_m:
        raise ConfigError(f"body.thickness_m ({b.thickness_m:g} m) must be less than half of body.chord_m ({b.chord_m:g} m)")
    if b.kind == "circle":
        limit = 4.0 * math.pi * lib.speed_max_m_s * 0.5 * b.diameter_m
        if abs(b.circulation_m2_s) > limit:
            raise ConfigError(
                f"body.circulation_m2_s = {b.circulation_m2_s:g} m^2/s exceeds 4 pi Q a = {limit:.3g} m^2/s "
                f"(Q = library.speed_max_m_s, a = body.diameter_m / 2): the stagnation points would leave the body"
            )
    for lo, hi in (("x_min_m", "x_max_m"), ("y_min_m", "y_max_m")):
        vlo, vhi = getattr(f, lo), getattr(f, hi)
        if vlo == vlo and vhi == vhi and not vhi > vlo:
            raise ConfigError(f"field.{hi} ({vhi:g} m) must exceed field.{lo} ({vlo:g} m)")
    if s.coordinates_m:
        source, values = "coordinates_m", s.coordinates_m
    elif s.arc_fractions:
        source, values = "arc_fractions", s.arc_fractions
    else:
        source, values = "angles_deg", s.angles_deg
    if len(values) < 2:
        raise ConfigError(f"sensors.{source} must give at least two sensors (a pressure difference needs two), got {values!r}")
    if source == "angles_deg":
        for i in range(len(values)):
            for j in range(i):
                gap = _circular_gap(values[i], values[j])
                if gap < MIN_SENSOR_SEPARATION_DEG:
                    what = "at the same polar angle" if gap < 1e-9 else f"only {gap:.3g} deg apart"
                    raise ConfigError(
                        f"sensors {j + 1} and {i + 1} are {what} ({values[j]:g} and {values[i]:g} deg; "
                        f"sensors.angles_deg must be at least {MIN_SENSOR_SEPARATION_DEG:g} deg apart)"
                    )
    if scenario.truth.kind == "unsteady_panel" and scenario.truth.file:
        raise ConfigError(f"truth.kind = 'unsteady_panel' computes its own flow: leave truth.file empty (got {scenario.truth.file!r})")
    if s.noise_pa == 0 and scenario.motion.speed_m_s <= 0:
        raise ConfigError("sensors.noise_fraction needs a positive motion.speed_m_s (the noise is a fraction of rho Q^2 / 2)")
    if mp.validation_fraction + mp.test_fraction >= 0.9:
        raise ConfigError(
            f"mapping.validation_fraction + mapping.test_fraction = {mp.validation_fraction + mp.test_fraction:g} "
            "must leave at least 10 % of the library for training"
        )
    if not mp.compare_hidden or not all(isinstance(h, int) and not isinstance(h, bool) for h in mp.compare_hidden):
        raise ConfigError(f"mapping.compare_hidden must be a non-empty list of positive integers, got {mp.compare_hidden!r}")
