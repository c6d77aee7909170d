"""Scenarios: every setting of a study, from built-in defaults, TOML files and overrides.

A scenario is a frozen :class:`Scenario` of section dataclasses.  Keys carry
their unit in their name (``chord_m``, ``alpha_min_deg``...).  Sources, later
ones winning: the built-in defaults, the built-in scenario (``circle`` or
``joukowski``) or a TOML file, then ``--set section.key=value`` overrides.
Unknown sections or keys and values of the wrong type are errors that name
them.
"""

from __future__ import annotations

import dataclasses
import difflib
import tomllib
from dataclasses import dataclass, fields, replace
from dataclasses import field as dc_field
from pathlib import Path
from typing import get_type_hints

import tomli_w

from .errors import ConfigError

__all__ = ["Scenario", "load_scenario", "BUILTIN", "parse_override", "scenario_to_toml", "scenario_from_toml", "scenario_template"]


@dataclass(frozen=True)
class BodySection:
    """The robot body."""

    kind: str = "joukowski"  #: "circle", "joukowski" or "contour" (panel method)
    chord_m: float = 0.192  #: foil chord [m]; for "contour", the body's length in x
    thickness_m: float = 0.038  #: foil maximum thickness [m]
    diameter_m: float = 0.058  #: circle diameter [m]
    circulation_m2_s: float = 0.0  #: circle circulation, clockwise positive [m^2/s]
    contour: str = ""  #: for kind = "contour": file (relative to the scenario file), NACA code, circle, joukowski, fish
    n_panels: int = 200  #: for kind = "contour": number of panels


@dataclass(frozen=True)
class FluidSection:
    """The fluid."""

    density_kg_m3: float = 1000.0  #: density [kg/m^3]


@dataclass(frozen=True)
class LibrarySection:
    """The snapshot library's grid of flow conditions."""

    speed_min_m_s: float = 0.2  #: slowest free-stream speed of the operating envelope [m/s]
    speed_max_m_s: float = 0.4  #: fastest free-stream speed [m/s]
    speed_step_m_s: float = 0.02  #: speed spacing of the library [m/s]
    alpha_min_deg: float = -20.0  #: smallest angle of attack of the envelope [deg]
    alpha_max_deg: float = 20.0  #: largest angle of attack [deg]
    alpha_step_deg: float = 2.0  #: angle spacing of the library [deg]
    probe_step_deg: float = 1.0  #: spacing of the ring of surface probes [deg]


@dataclass(frozen=True)
class FieldSection:
    """The regular grid of field points (NaN: derived from the body size)."""

    x_min_m: float = float("nan")  #: grid extent in the body frame [m]; nan: -L (foil) or -2D (circle)
    x_max_m: float = float("nan")  #: [m]; nan: L or 2D
    y_min_m: float = float("nan")  #: [m]; nan: -L/2 or -D
    y_max_m: float = float("nan")  #: [m]; nan: L/2 or D
    nx: int = 141  #: grid points along x
    ny: int = 71  #: grid points along y


@dataclass(frozen=True)
class PodSection:
    """The reduced-order model."""

    formulation: str = "components"  #: "components" (u, v) or "speed" (|u|)
    n_modes: int = 2  #: POD coefficients estimated by the filter (components: 2 are exact for potential flow)
    subtract_mean: bool = False  #: subtract the library mean before the POD (the thesis does not)
    method: str = "svd"  #: "svd" or "snapshots"
    max_modes_report: int = 6  #: mode counts reported by `lateralline pod`


@dataclass(frozen=True)
class SensorsSection:
    """Pressure sensors and their noise."""

    angles_deg: list = dc_field(default_factory=lambda: [160.0, 170.0, 190.0, 200.0])  #: sensor positions: circle-plane polar angle (180 = head, 0 = tail), on a contour body 360 x arc fraction
    coordinates_m: list = dc_field(default_factory=list)  #: [[x, y], ...]; overrides angles_deg if given
    arc_fractions: list = dc_field(default_factory=list)  #: arc-length fractions from the tail, counter-clockwise; overrides angles_deg if given
    noise_fraction: float = 0.10  #: sigma = fraction * rho Q^2 / 2 per sensor
    noise_pa: float = 0.0  #: absolute sigma [Pa]; used instead of noise_fraction if > 0


@dataclass(frozen=True)
class FilterSection:
    """The grid Bayesian filter."""

    grid_points: int = 151  #: nodes per coefficient (4 modes: use ~31)
    margin: float = 0.10  #: grid extends this fraction of the library range beyond it
    diffusion: list = dc_field(default_factory=lambda: [0.002, 0.04])  #: random-walk std per sqrt(s), as a fraction of each coefficient's range; the last value repeats
    likelihood: str = "correlated"  #: "correlated" (exact) or "independent" (eq. 2.11)


@dataclass(frozen=True)
class MotionSection:
    """The simulated rotation of chapter 4."""

    speed_m_s: float = 0.3  #: free-stream speed [m/s]; also sets the noise when sensors.noise_fraction is used
    amplitude_deg: float = 5.0  #: rotation amplitude [deg]
    frequency_hz: float = 0.2  #: rotation frequency [Hz]
    offset_deg: float = 0.0  #: mean angle of attack [deg]
    duration_s: float = 10.0  #: simulated time [s]
    sample_rate_hz: float = 20.0  #: sensor sample rate [Hz]


@dataclass(frozen=True)
class MappingSection:
    """Coefficients -> (alpha, Q) mapping (thesis section 3.2)."""

    kind: str = "mlp"  #: "mlp" (the thesis' network) or "interpolation" (exact inverse of the library)
    file: str = ""  #: a mapping saved by `lateralline mapping --out` to use instead of training one; checked against the POD
    hidden: int = 10  #: hidden tanh units
    restarts: int = 5  #: random initialisations, best validation error kept
    max_epochs: int = 500  #: Levenberg-Marquardt epochs per restart
    patience: int = 6  #: early stopping: epochs without validation improvement
    validation_fraction: float = 0.15  #: share of the library held out for early stopping
    test_fraction: float = 0.15  #: share of the library held out for the test error
    seed: int = 0  #: seeds the split and initial weights
    compare_hidden: list = dc_field(default_factory=lambda: [2, 5, 10, 20])  #: sizes compared by `lateralline mapping`
    test_points: int = 400  #: random off-library flow conditions for the generalisation error
    alpha_bin_deg: float = 0.25  #: bin width of the posterior density of alpha [deg]
    credibility: float = 0.95  #: probability inside the reported credible intervals


@dataclass(frozen=True)
class ControlSection:
    """Closed-loop angle-of-attack regulation (thesis ch. 5); samples at motion.sample_rate_hz, Q = motion.speed_m_s."""

    inertia_kg_m2: float = float("nan")  #: J incl. added inertia; NaN: from the body section and span_m
    span_m: float = 0.10  #: robot height normal to the flow plane, for the derived J [m]
    moment_coeff: float = 1.0  #: C_p of eq. 5.2 [N m s^2/(m^2 rad)]
    damping: float = 1.0  #: K_p of eq. 5.2 [N m s/rad]
    kp: float = 1.0  #: K_1 [N m/rad]
    ki: float = 0.02  #: K_2 [N m/(rad s)]
    kd: float = 0.0  #: K_3 [N m s/rad]
    torque_limit_n_m: float = 0.0  #: largest |T_c| [N m]; 0: no limit
    alpha0_deg: float = 5.0  #: initial angle of attack [deg]
    alpha_desired_deg: float = 0.0  #: set point [deg]
    duration_s: float = 20.0  #: simulated time [s]
    tolerance_deg: float = 0.5  #: band reported as settled [deg]
    settle_after_s: float = 7.0  #: the loop must stay within tolerance_deg from this time on


@dataclass(frozen=True)
class RunSection:
    """Reproducibility."""

    seed: int = 0  #: seeds the simulated sensor noise


@dataclass(frozen=True)
class PlacementSection:
    """Sensor placement by empirical observability (thesis sec. 3.3; `lateralline place-sensors`)."""

    nominal_speed_m_s: float = 0.3  #: operating point of the Gramian (thesis: 0.3 m/s, 0 deg)
    nominal_alpha_deg: float = 0.0
    epsilon_fraction: float = 0.01  #: perturbation of each POD coefficient, fraction of its library range
    min_separation_deg: float = 3.0  #: sensor size: smallest polar-angle distance between sensors [deg]
    angle_step_deg: float = 1.0  #: grid of candidate polar angles [deg]
    gamma_min_deg: float = 90.0  #: symmetric sweep: angles of the sensors on one side (mirrored to 360 - gamma)
    gamma_max_deg: float = 180.0
    weights: list = dc_field(default_factory=lambda: [1.0, 1.0, 1.0])  #: l1, l2, l3 of I_c (eq. 3.7)
    n_sensors: int = 4  #: sensors placed by the general optimiser (any layout, not only symmetric)
    arc_min_deg: float = 90.0  #: general optimiser: candidate polar angles from arc_min to arc_max [deg]
    arc_max_deg: float = 270.0
    criterion: str = "trace_inv"  #: general optimiser: "trace_inv", "min_eig" or "cond" of the output Gramian
    envelope_stride: int = 1  #: envelope average over every n-th library flow condition
    mc_seeds: int = 5  #: Monte Carlo estimation runs per candidate placement (0: no Monte Carlo)
    mc_random: int = 3  #: random symmetric placements added to the candidates


SECTIONS = {
    "body": BodySection,
    "fluid": FluidSection,
    "library": LibrarySection,
    "field": FieldSection,
    "pod": PodSection,
    "sensors": SensorsSection,
    "filter": FilterSection,
    "motion": MotionSection,
    "mapping": MappingSection,
    "control": ControlSection,
    "run": RunSection,
    "placement": PlacementSection,
}


@dataclass(frozen=True)
class Scenario:
    """All settings of a study.

    Parameters
    ----------
    name : str
        Scenario name shown in reports: the built-in scenario's name or the
        stem of the TOML file.
    body : BodySection
        The robot body: ``kind`` (``"circle"``, ``"joukowski"`` or
        ``"contour"``), foil chord and thickness [m], circle diameter [m] and
        circulation [m^2/s]; for ``"contour"`` the contour (file, NACA code or
        built-in name) and number of panels.
    fluid : FluidSection
        Fluid density [kg/m^3].
    library : LibrarySection
        The snapshot library's flow conditions: speed range and step [m/s],
        angle-of-attack range and step [deg], spacing of the probe ring [deg].
    field : FieldSection
        The regular field grid: extent [m] (NaN until derived from the body
        size by :func:`load_scenario`) and point counts.
    pod : PodSection
        The reduced-order model: formulation, number of modes, mean
        subtraction, decomposition method and mode counts reported.
    sensors : SensorsSection
        Sensor positions (polar angles [deg], arc-length fractions or
        coordinates [m]) and noise
        (fraction of the free-stream dynamic pressure, or absolute [Pa]).
    filter : FilterSection
        The grid Bayesian filter: nodes per coefficient, grid margin,
        random-walk diffusion (fraction of each coefficient's range per
        sqrt(s)) and likelihood.
    motion : MotionSection
        The simulated rotation: free-stream speed [m/s], amplitude and offset
        [deg], frequency [Hz], duration [s] and sample rate [Hz].
    mapping : MappingSection
        The coefficients -> (alpha, Q) mapping: kind, network size and
        training settings, sizes compared, posterior binning.
    control : ControlSection
        Closed-loop regulation: inertia [kg m^2] (or span [m] to derive it),
        C_p, K_p, PID gains, torque limit [N m], initial and desired alpha
        [deg], duration [s], tolerance [deg].
    run : RunSection
        Reproducibility: the random seed.
    placement : PlacementSection
        Sensor placement: operating point, perturbation, sensor size [deg],
        angle grids [deg], index weights, optimiser and Monte Carlo settings.
    """

    name: str = "joukowski"
    body: BodySection = dc_field(default_factory=BodySection)
    fluid: FluidSection = dc_field(default_factory=FluidSection)
    library: LibrarySection = dc_field(default_factory=LibrarySection)
    field: FieldSection = dc_field(default_factory=FieldSection)
    pod: PodSection = dc_field(default_factory=PodSection)
    sensors: SensorsSection = dc_field(default_factory=SensorsSection)
    filter: FilterSection = dc_field(default_factory=FilterSection)
    motion: MotionSection = dc_field(default_factory=MotionSection)
    mapping: MappingSection = dc_field(default_factory=MappingSection)
    control: ControlSection = dc_field(default_factory=ControlSection)
    run: RunSection = dc_field(default_factory=RunSection)
    placement: PlacementSection = dc_field(default_factory=PlacementSection)

    def to_dict(self):
        """Nested plain dict (TOML-ready)."""
        return {"name": self.name, **{s: dataclasses.asdict(getattr(self, s)) for s in SECTIONS}}


BUILTIN = {
    "joukowski": {"body": {"kind": "joukowski"}},
    "circle": {"body": {"kind": "circle"}},
    # sensors by arc-length fraction, 3 and 6 mm of arc either side of the head (0.5), as near
    # the leading edge as the Joukowski robot's polar angles 160-200 deg put them
    "naca0012": {"body": {"kind": "contour", "contour": "NACA0012"}, "sensors": {"arc_fractions": [0.485, 0.4925, 0.5075, 0.515]}},
    "fish": {"body": {"kind": "contour", "contour": "fish"}, "sensors": {"arc_fractions": [0.485, 0.4925, 0.5075, 0.515]}},
}


def _coerce(section, key, value, typ):
    where = f"{section}.{key}"
    if typ is bool:
        if isinstance(value, bool):
            return value
        raise ConfigError(f"{where} must be true or false, got {value!r}")
    if typ is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise ConfigError(f"{where} must be an integer, got {value!r}")
    if typ is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        raise ConfigError(f"{where} must be a number, got {value!r}")
    if typ is str:
        if isinstance(value, str):
            return value
        raise ConfigError(f"{where} must be a string, got {value!r}")
    if typ is list:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return [value]
        if isinstance(value, list):
            return value
        raise ConfigError(f"{where} must be a list, got {value!r}")
    return value


#: Element type of list-valued keys: "number" or "pair" ([x, y] numbers).
LIST_ELEMENTS = {
    ("sensors", "angles_deg"): "number",
    ("sensors", "coordinates_m"): "pair",
    ("sensors", "arc_fractions"): "number",
    ("filter", "diffusion"): "number",
    ("placement", "weights"): "number",
}


def _is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _check_list(section, key, values):
    kind = LIST_ELEMENTS.get((section, key))
    if kind == "number" and not all(_is_number(v) for v in values):
        raise ConfigError(f"{section}.{key} must be a list of numbers, got {values!r}")
    if kind == "pair" and not all(isinstance(v, list) and len(v) == 2 and all(_is_number(x) for x in v) for v in values):
        raise ConfigError(f"{section}.{key} must be a list of [x, y] number pairs, got {values!r}")
    return values


def _suggest(name, options):
    close = difflib.get_close_matches(name, options, n=1)
    return f" (did you mean {close[0]!r}?)" if close else f" (known: {', '.join(sorted(options))})"


def _apply(scenario: Scenario, data: dict, origin: str):
    changes = {}
    for sec, values in data.items():
        if sec == "name":
            changes["name"] = str(values)
            continue
        if sec not in SECTIONS:
            raise ConfigError(f"unknown scenario section {sec!r} in {origin}{_suggest(sec, list(SECTIONS))}")
        if not isinstance(values, dict):
            raise ConfigError(f"scenario section {sec!r} in {origin} must be a table")
        cls = SECTIONS[sec]
        hints = get_type_hints(cls)
        names = [f.name for f in fields(cls)]
        current = changes.get(sec, getattr(scenario, sec))
        upd = {}
        for key, value in values.items():
            if key not in names:
                raise ConfigError(f"unknown scenario key {sec}.{key} in {origin}{_suggest(key, names)}")
            upd[key] = _coerce(sec, key, value, hints[key])
            if hints[key] is list:
                _check_list(sec, key, upd[key])
        changes[sec] = replace(current, **upd)
    return replace(scenario, **changes)


def parse_override(text):
    """Parse ``section.key=value`` (value in TOML syntax, bare words as strings).

    Parameters
    ----------
    text : str
        One override such as ``motion.speed_m_s=0.25`` or
        ``sensors.angles_deg=[160, 200]``; a value that is not valid TOML is
        taken as a plain string.

    Returns
    -------
    dict
        ``{section: {key: value}}``; section and key are not checked here.

    Raises
    ------
    ConfigError
        If ``text`` has no ``=`` or its key is not of the form ``section.key``.
    """
    if "=" not in text:
        raise ConfigError(f"override {text!r} must look like section.key=value")
    lhs, rhs = text.split("=", 1)
    parts = lhs.strip().split(".")
    if len(parts) != 2 or not all(parts):
        raise ConfigError(f"override key {lhs.strip()!r} must look like section.key")
    try:
        value = tomllib.loads(f"v = {rhs.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        value = rhs.strip()
    return {parts[0]: {parts[1]: value}}


def load_scenario(source="joukowski", overrides=()):
    """Resolve a scenario.

    Parameters
    ----------
    source : str or pathlib.Path
        ``"circle"``, ``"joukowski"`` or a path to a TOML file.
    overrides : sequence of str
        ``section.key=value`` strings, applied in order.

    Returns
    -------
    Scenario
        With every derived default (the field grid) filled in.
    """
    source = str(source)
    scenario = Scenario()
    if source in BUILTIN:
        scenario = _apply(replace(scenario, name=source), BUILTIN[source], f"built-in scenario {source!r}")
    else:
        path = Path(source)
        if not path.is_file():
            raise ConfigError(f"scenario {source!r} is neither a built-in ({', '.join(BUILTIN)}) nor a file")
        try:
            data = tomllib.loads(path.read_text())
        except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
            raise ConfigError(f"cannot parse scenario file {source!r}: {exc}") from None
        for sec, key in (("body", "contour"), ("mapping", "file")):
            value = data.get(sec, {}).get(key) if isinstance(data.get(sec), dict) else None
            if isinstance(value, str) and value and (path.parent / value).is_file():
                data[sec][key] = str((path.parent / value).resolve())  # relative to the scenario file
        scenario = _apply(replace(scenario, name=path.stem), data, repr(source))
    for text in overrides:
        scenario = _apply(scenario, parse_override(text), f"--set {text!r}")
    return _resolve(scenario)


def _validate(scenario: Scenario):
    """Checks that do not need the body or the POD (those are made where they are built)."""
    import math

    for sec in SECTIONS:
        if sec == "field":
            continue  # NaN there means "derive from the body"
        for key, value in dataclasses.asdict(getattr(scenario, sec)).items():
            if (sec, key) == ("control", "inertia_kg_m2") and value != value:
                continue  # NaN: derive from the body
            if isinstance(value, float) and not math.isfinite(value):
                raise ConfigError(f"{sec}.{key} must be a finite number, got {value!r}")
    if scenario.run.seed < 0:
        raise ConfigError(f"run.seed must be a non-negative integer, got {scenario.run.seed}")
    c = scenario.control
    if c.inertia_kg_m2 == c.inertia_kg_m2 and not c.inertia_kg_m2 > 0:
        raise ConfigError(f"control.inertia_kg_m2 must be positive (or nan to derive it from the body), got {c.inertia_kg_m2!r}")
    for key in ("span_m", "duration_s", "tolerance_deg"):
        if not getattr(c, key) > 0:
            raise ConfigError(f"control.{key} must be positive, got {getattr(c, key)!r}")
    if c.torque_limit_n_m < 0:
        raise ConfigError(f"control.torque_limit_n_m must be positive, or 0 for no limit, got {c.torque_limit_n_m!r}")
    mp = scenario.mapping
    if mp.kind not in ("mlp", "interpolation"):
        raise ConfigError(f"mapping.kind must be 'mlp' or 'interpolation', got {mp.kind!r}")
    for key in ("hidden", "restarts", "max_epochs", "patience", "test_points"):
        if getattr(mp, key) < 1:
            raise ConfigError(f"mapping.{key} must be at least 1, got {getattr(mp, key)!r}")
    if mp.seed < 0:
        raise ConfigError(f"mapping.seed must be a non-negative integer, got {mp.seed}")
    if any(not (isinstance(h, int) and not isinstance(h, bool) and h >= 1) for h in mp.compare_hidden) or not mp.compare_hidden:
        raise ConfigError(f"mapping.compare_hidden must be a non-empty list of positive integers, got {mp.compare_hidden!r}")
    if not mp.alpha_bin_deg > 0 or not 0 < mp.credibility < 1:
        raise ConfigError(
            f"mapping.alpha_bin_deg must be positive and mapping.credibility in (0, 1), got {mp.alpha_bin_deg!r}, {mp.credibility!r}"
        )
    if scenario.pod.max_modes_report < 1:
        raise ConfigError(f"pod.max_modes_report must be at least 1, got {scenario.pod.max_modes_report}")
    if scenario.sensors.noise_pa < 0:
        raise ConfigError(f"sensors.noise_pa must be non-negative, got {scenario.sensors.noise_pa!r}")
    m = scenario.motion
    if m.duration_s * m.sample_rate_hz > 1e6:
        raise ConfigError(
            f"motion.duration_s x motion.sample_rate_hz = {m.duration_s * m.sample_rate_hz:.3g} samples; at most 1e6 are allowed"
        )
    _validate_placement(scenario.placement)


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
        (p.criterion in ("trace_inv", "min_eig", "cond"),
         f"placement.criterion must be 'trace_inv', 'min_eig' or 'cond', got {p.criterion!r}"),
        (p.envelope_stride >= 1, f"placement.envelope_stride must be at least 1, got {p.envelope_stride}"),
        (p.mc_seeds >= 0 and p.mc_random >= 0,
         f"placement.mc_seeds and mc_random must be non-negative, got {p.mc_seeds}, {p.mc_random}"),
    ]
    for ok, message in checks:
        if not ok:
            raise ConfigError(message)


def _resolve(scenario: Scenario):
    _validate(scenario)
    from .pipeline import build_body
    from .snapshots import default_field_grid

    f = scenario.field
    c = scenario.control
    derive_field = any(v != v for v in (f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m))  # NaN: derive
    derive_inertia = c.inertia_kg_m2 != c.inertia_kg_m2
    body = build_body(scenario) if derive_field or derive_inertia else None
    if derive_field:
        g = default_field_grid(body, f.nx, f.ny)
        f = replace(
            f,
            x_min_m=g.x_min if f.x_min_m != f.x_min_m else f.x_min_m,
            x_max_m=g.x_max if f.x_max_m != f.x_max_m else f.x_max_m,
            y_min_m=g.y_min if f.y_min_m != f.y_min_m else f.y_min_m,
            y_max_m=g.y_max if f.y_max_m != f.y_max_m else f.y_max_m,
        )
        scenario = replace(scenario, field=f)
    if derive_inertia:
        from .control import foil_inertia

        body_j, added_j = foil_inertia(body.outline(2000), c.span_m, fluid_density=scenario.fluid.density_kg_m3,
                                       body_density=scenario.fluid.density_kg_m3)
        scenario = replace(scenario, control=replace(c, inertia_kg_m2=round(body_j + added_j, 12)))
    return scenario


def scenario_to_toml(scenario: Scenario):
    """The scenario as TOML text (loadable by :func:`load_scenario`)."""
    data = scenario.to_dict()
    return tomli_w.dumps(data)


def scenario_from_toml(text, name="scenario", origin="scenario text"):
    """Resolve a scenario from TOML text (as written by :func:`scenario_to_toml`).

    Parameters
    ----------
    text : str
        TOML with the sections of :class:`Scenario`; a ``name`` key, if
        present, names the scenario.
    name : str
        Name used when the text has no ``name`` key.
    origin : str
        Where the text comes from, for error messages.

    Returns
    -------
    Scenario
        Resolved as by :func:`load_scenario` (relative file names are not
        resolved: there is no directory to resolve them against).

    Raises
    ------
    ConfigError
        If the text is not valid TOML or holds an unknown or invalid setting.
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"cannot parse {origin}: {exc}") from None
    return _resolve(_apply(Scenario(name=name), data, origin))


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
