"""Scenario sections: every setting of a study, with its unit in its name and its default.

A scenario is a frozen :class:`Scenario` of section dataclasses.  Keys carry
their unit in their name (``chord_m``, ``alpha_min_deg``...).  The ``#:``
comment after each key is its documentation (it becomes the comment of the
key in :func:`~lateralline.scenario.scenario_template`).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from dataclasses import field as dc_field

__all__ = ["Scenario", "SECTIONS", "BUILTIN", "LIST_ELEMENTS", "CHOICES", "filter_kind"]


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
    kinematic_viscosity_m2_s: float = 1.0e-6  #: kinematic viscosity [m^2/s] (water at 20 C); used by the viscous (OpenFOAM) snapshots of `lateralline cfd`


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
    file: str = ""  #: snapshots to use instead of the potential-flow library: our .nc or any format `lateralline import` reads (relative to the scenario file)


@dataclass(frozen=True)
class TruthSection:
    """The true flow of the simulations (estimate, control): closed-form potential flow, or a viscous library."""

    file: str = ""  #: empty: the closed-form potential flow; else a viscous library (.npz of the CFD sweep, or our .nc) or a shipped one, "library:joukowski_viscous"
    reference: str = "potential"  #: "potential": interpolate the viscous correction to the body's potential flow between library cases; "none": the cases themselves
    include_unconverged: bool = False  #: also use the library cases flagged not converged (never by default)
    kind: str = "steady"  #: "steady": the closed-form potential flow (or truth.file's library); "unsteady_panel": the unsteady panel method with a free wake along the motion (docs/unsteady.md)
    panels: int = 160  #: panels of the unsteady panel truth
    steps_per_sample: int = 4  #: time steps of the unsteady panel truth per sensor sample
    pivot_fraction: float = 0.5  #: pitch axis of the unsteady panel truth on the chord line, fraction of the chord from the head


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
    method: str = "auto"  #: "auto" (the exact SVD for every built-in scenario), "svd", "snapshots", "randomized", "incremental" or "dask"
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
    """The recursive Bayesian filter over the POD coefficients."""

    kind: str = "auto"  #: "auto" (by the mode count: "grid" at 1-2 modes, "particle" at more), "grid" (dense, the thesis'), "moving_grid" (point mass following the posterior), "particle", "ukf", "ekf" or "kalman" (linear models)
    grid_points: int = 151  #: nodes per coefficient of the dense grid, and of the first update of the moving grid (4 modes: use ~31)
    margin: float = 0.10  #: grid extends this fraction of the library range beyond it
    diffusion: list = dc_field(default_factory=lambda: [0.002, 0.04])  #: random-walk std per sqrt(s), as a fraction of each coefficient's range; the last value repeats
    likelihood: str = "correlated"  #: "correlated" (exact) or "independent" (eq. 2.11)
    motion: str = "random_walk"  #: "random_walk", "rotation" (the robot's known turn rate rotates the coefficients; components POD) or "linear" (dynamics fitted from time-resolved coefficients)
    moving_points: int = 0  #: moving grid: nodes per coefficient; 0: 41, 25, 11, 7, 5 for 2, 3, 4, 5, 6+ modes
    sigma_factor: float = 5.0  #: moving grid: half-width in posterior standard deviations
    particles: int = 2000  #: particle filter: number of particles
    roughening: float = 0.2  #: particle filter: jitter after resampling, K in sd = K E N^(-1/O) (E: particle spread per coefficient)
    seed: int = 0  #: seeds the particle filter
    model: str = "quasi_steady"  #: measurement model: "quasi_steady" (the thesis' Bernoulli) or "unsteady" (body-rate input, added mass and Wagner lag states, identified from unsteady panel runs of unsteady_training; the rate is `control`, the gyro)
    unsteady_training: list = dc_field(default_factory=lambda: [[3.0, 0.07], [7.0, 0.14], [3.0, 0.28], [7.0, 0.55]])  #: filter.model = "unsteady": training pitch motions [amplitude deg, frequency Hz] about truth.pivot_fraction at motion.speed_m_s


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
    memory_limit_gb: float = 4.0  #: refuse settings whose predicted peak memory exceeds this [GB] (raise it for larger grids)
    time_limit_s: float = 3600.0  #: refuse settings whose predicted run time of one part exceeds this [s]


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


@dataclass(frozen=True)
class HealthSection:
    """Sensor fault detection, the robust likelihood and time gaps of the live estimator (docs/reliability.md)."""

    detect: bool = True  #: test every sensor each sample (leave-one-sensor-out, stuck readings) and flag faults in the health
    exclude: bool = True  #: leave a sensor found faulty out of the updates until its readings are consistent again
    window_s: float = 1.0  #: window of the per-sensor innovation statistics [s]
    false_alarm: float = 1e-6  #: probability that a healthy sensor is flagged in one window
    stuck_samples: int = 8  #: that many identical readings of a sensor mark it stuck
    residuals: str = "gaussian"  #: likelihood of the whitened residuals: "gaussian" or "student-t" (robust to outliers)
    student_dof: float = 4.0  #: degrees of freedom of the Student-t likelihood
    max_gap_s: float = 10.0  #: a gap between two samples longer than this resets the filter to its prior [s]
    mismatch_window_s: float = 5.0  #: window of the model-adequacy test (chi-square of the parity residuals) [s]
    mismatch_false_alarm: float = 1e-6  #: probability that a model that fits is flagged model-mismatch in one window
    on_mismatch: str = "widen"  #: on model-mismatch: "widen" the credible intervals by the residual excess, "withhold" them (NaN) or only "flag"
    rate_tolerance: float = 0.1  #: with a gyro (the known turn rate): relative error of the angle's slope against it flagged model-mismatch
    fault_memory_s: float = 5.0  #: memory of the per-sensor offset likelihood ratios (exponential forgetting) [s]


SECTIONS = {
    "body": BodySection,
    "fluid": FluidSection,
    "library": LibrarySection,
    "truth": TruthSection,
    "field": FieldSection,
    "pod": PodSection,
    "sensors": SensorsSection,
    "filter": FilterSection,
    "motion": MotionSection,
    "mapping": MappingSection,
    "control": ControlSection,
    "run": RunSection,
    "placement": PlacementSection,
    "health": HealthSection,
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
        Fluid density [kg/m^3] and kinematic viscosity [m^2/s].
    library : LibrarySection
        The snapshot library's flow conditions: speed range and step [m/s],
        angle-of-attack range and step [deg], spacing of the probe ring [deg].
    truth : TruthSection
        The true flow of the simulations: empty ``file`` for the closed-form
        potential flow, or a viscous library file (or ``library:NAME``), how
        to interpolate it, and whether non-converged cases may be used.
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
        The recursive filter: its kind, grid nodes per coefficient, grid
        margin, random-walk diffusion (fraction of each coefficient's range
        per sqrt(s)), likelihood, motion model, and the moving-grid and
        particle settings.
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
    health : HealthSection
        Live fault detection: tests, window [s], false-alarm probability,
        exclusion, robust likelihood and the longest time gap [s].

    Examples
    --------
    >>> import dataclasses
    >>> import lateralline as ll
    >>> sc = ll.Scenario()
    >>> print(sc.name, sc.fluid.density_kg_m3, "kg/m^3")
    joukowski 1000.0 kg/m^3
    >>> faster = dataclasses.replace(sc, motion=dataclasses.replace(sc.motion, duration_s=2.0))
    >>> print(faster.motion.duration_s, "s")
    2.0 s
    """

    name: str = "joukowski"
    body: BodySection = dc_field(default_factory=BodySection)
    fluid: FluidSection = dc_field(default_factory=FluidSection)
    library: LibrarySection = dc_field(default_factory=LibrarySection)
    truth: TruthSection = dc_field(default_factory=TruthSection)
    field: FieldSection = dc_field(default_factory=FieldSection)
    pod: PodSection = dc_field(default_factory=PodSection)
    sensors: SensorsSection = dc_field(default_factory=SensorsSection)
    filter: FilterSection = dc_field(default_factory=FilterSection)
    motion: MotionSection = dc_field(default_factory=MotionSection)
    mapping: MappingSection = dc_field(default_factory=MappingSection)
    control: ControlSection = dc_field(default_factory=ControlSection)
    run: RunSection = dc_field(default_factory=RunSection)
    placement: PlacementSection = dc_field(default_factory=PlacementSection)
    health: HealthSection = dc_field(default_factory=HealthSection)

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



#: Element type of list-valued keys: "number" or "pair" ([x, y] numbers).
LIST_ELEMENTS = {
    ("sensors", "angles_deg"): "number",
    ("sensors", "coordinates_m"): "pair",
    ("sensors", "arc_fractions"): "number",
    ("filter", "diffusion"): "number",
    ("filter", "unsteady_training"): "pair",
    ("placement", "weights"): "number",
}


#: The allowed values of every key that names a choice (one place: the stages' registries use these names).
CHOICES = {
    ("body", "kind"): ("circle", "joukowski", "contour"),
    ("pod", "formulation"): ("components", "speed", "joint"),
    ("pod", "method"): ("auto", "svd", "snapshots", "randomized", "incremental", "dask"),
    ("filter", "likelihood"): ("correlated", "independent"),
    ("filter", "kind"): ("auto", "grid", "moving_grid", "particle", "ukf", "ekf", "kalman"),
    ("filter", "motion"): ("random_walk", "rotation", "linear"),
    ("filter", "model"): ("quasi_steady", "unsteady"),
    ("mapping", "kind"): ("mlp", "interpolation"),
    ("truth", "reference"): ("potential", "none"),
    ("truth", "kind"): ("steady", "unsteady_panel"),
    ("placement", "criterion"): ("trace_inv", "min_eig", "cond"),
    ("health", "residuals"): ("gaussian", "student-t"),
    ("health", "on_mismatch"): ("widen", "withhold", "flag"),
}


def filter_kind(kind, n_modes):
    """The filter ``filter.kind`` names, with ``"auto"`` (the default) chosen by the model, and why.

    The one place the default filter is decided: the exact grid where it runs in real time (1 or 2 modes:
    151^2 nodes), else the particle filter, which at 4 modes measured Ē and α RMSE no worse than the dense
    41^4 grid at over 500 updates per second, where the UKF and EKF did not (docs/performance.md).  An
    explicit ``filter.kind`` always wins.

    Parameters
    ----------
    kind : str
        The setting (a key of ``CHOICES[("filter", "kind")]``).
    n_modes : int
        The number of POD modes the filter estimates.

    Returns
    -------
    kind : str
        The filter to build (never ``"auto"``).
    reason : str
        Empty for an explicit choice, else one phrase: why this filter.
    """
    if kind != "auto":
        return kind, ""
    if n_modes <= 2:
        return "grid", f"filter.kind not set: the exact grid at {n_modes} mode{'s' if n_modes > 1 else ''}"
    return "particle", f"filter.kind not set: the particle filter at {n_modes} modes (the grid is not real-time there)"
