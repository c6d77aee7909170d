"""From a :class:`~lateralline.scenario.Scenario` to the objects of each stage, and the studies.

Each ``build_*`` function does one stage; :func:`run_pod_study` and
:func:`run_estimation_study` chain them and return result objects that the
CLI writes and :mod:`lateralline.plotting` draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .errors import ConfigError, ModelFileError
from .estimation import DiffusionMotion, GridBayesFilter
from .estimation.parameters import ParameterPosterior
from .geometry import ConformalBody, circle, joukowski_foil
from .mapping import InterpolationMapping, MLPMapping, load_mapping
from .pod import POD
from .scenario import Scenario
from .sensors import MeasurementModel, NoiseModel, SensorLayout
from .snapshots import FieldGrid, SnapshotSet, generate_library, parameter_grid
from .study import EstimationRun, SinusoidalMotion, simulate_estimation

__all__ = [
    "build_body", "build_grid", "build_layout", "build_library", "build_pod", "build_noise",
    "build_filter", "build_mapping", "build_parameter_posterior", "parameter_bins", "build_reduced_model", "OfflineStage", "build_offline", "PodStudy", "EstimationStudy", "run_pod_study", "run_estimation_study",
]


def build_body(sc: Scenario) -> ConformalBody:
    """The body of the scenario: a :class:`ConformalBody`, or a :class:`~lateralline.panel.PanelBody` for ``kind = "contour"``."""
    b = sc.body
    if b.kind == "joukowski":
        return joukowski_foil(b.chord_m, b.thickness_m)
    if b.kind == "circle":
        return circle(b.diameter_m)
    if b.kind == "contour":
        from .panel import panel_body

        if not b.contour:
            raise ConfigError("body.kind = 'contour' needs body.contour (a coordinate file, a NACA code such as NACA0012, or circle, joukowski, fish)")
        return panel_body(b.contour, b.n_panels, chord=b.chord_m)
    raise ConfigError(f"body.kind must be 'circle', 'joukowski' or 'contour', got {b.kind!r}")


def build_grid(sc: Scenario) -> FieldGrid:
    """The field grid of the scenario."""
    f = sc.field
    return FieldGrid(f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m, f.nx, f.ny)


def build_layout(sc: Scenario, body: ConformalBody) -> SensorLayout:
    """Sensors by coordinates if given, else by polar angle.

    Parameters
    ----------
    sc : Scenario
        Uses ``sensors.coordinates_m`` (``[[x, y], ...]`` [m] on the surface)
        if non-empty, else ``sensors.arc_fractions`` if non-empty, else
        ``sensors.angles_deg`` (surface parameter [deg]: circle-plane polar
        angle, or 360 x arc-length fraction on a panel body).
    body : ConformalBody
        The body the sensors sit on.

    Returns
    -------
    SensorLayout

    Raises
    ------
    ConfigError
        If fewer than two sensors are given.
    GeometryError
        If a sensor given by coordinates is not on the body surface.
    """
    if sc.sensors.coordinates_m:
        return SensorLayout.from_coordinates(body, sc.sensors.coordinates_m)
    if sc.sensors.arc_fractions:
        return SensorLayout.from_arc_fractions(body, sc.sensors.arc_fractions)
    return SensorLayout.from_angles(body, sc.sensors.angles_deg)


def build_library(sc: Scenario, body: ConformalBody, layout: SensorLayout) -> SnapshotSet:
    """Potential-flow snapshot library with probes at the sensors and on a ring.

    Parameters
    ----------
    sc : Scenario
        Uses the ``library`` section (flow conditions, probe-ring spacing
        [deg]), the ``field`` section (field grid [m]) and, for a body without
        a trailing edge, ``body.circulation_m2_s`` [m^2/s].
    body : ConformalBody
    layout : SensorLayout
        Its sensor angles are the first probes, so the POD modes are exact at
        the sensors.

    Returns
    -------
    SnapshotSet
        One snapshot per flow condition of :func:`parameter_grid`; probes at
        the N sensors followed by a ring every ``library.probe_step_deg``
        degrees from polar angle 0.

    Raises
    ------
    ConfigError
        If the library settings are invalid.
    """
    lib = sc.library
    speed, alpha = parameter_grid(
        lib.speed_min_m_s, lib.speed_max_m_s, lib.speed_step_m_s, lib.alpha_min_deg, lib.alpha_max_deg, lib.alpha_step_deg
    )
    if not lib.probe_step_deg > 0:
        raise ConfigError(f"library.probe_step_deg must be positive, got {lib.probe_step_deg!r}")
    ring = np.radians(np.arange(0.0, 360.0 - 1e-9, lib.probe_step_deg))
    probes = np.concatenate([layout.theta, ring])
    circ = sc.body.circulation_m2_s if not body.kutta else 0.0
    return generate_library(body, build_grid(sc), speed, alpha, probes, circulation=circ)


def build_pod(sc: Scenario, snapshots: SnapshotSet, formulation=None) -> POD:
    """Fitted POD model (``formulation`` overrides the scenario's).

    Parameters
    ----------
    sc : Scenario
        Uses the ``pod`` section (formulation, ``subtract_mean``, method) and
        checks ``pod.n_modes`` against the modes available.
    snapshots : SnapshotSet
        The training library.
    formulation : {"components", "speed"}, optional
        Replaces ``sc.pod.formulation`` when given.

    Returns
    -------
    POD
        The fitted model.

    Raises
    ------
    ConfigError
        If ``pod.n_modes`` is not between 1 and the number of modes computed.
    """
    pod = POD(formulation or sc.pod.formulation, subtract_mean=sc.pod.subtract_mean, method=sc.pod.method).fit(snapshots)
    if not 1 <= sc.pod.n_modes <= pod.n_available:
        raise ConfigError(
            f"pod.n_modes must be between 1 and {pod.n_available}, got {sc.pod.n_modes} "
            f"(the {pod.formulation} POD of this library has {pod.n_available} modes with non-zero energy)"
        )
    return pod


def build_noise(sc: Scenario, n_sensors) -> NoiseModel:
    """Sensor noise: absolute if ``noise_pa > 0``, else a fraction of the dynamic pressure.

    Parameters
    ----------
    sc : Scenario
        Uses ``sensors.noise_pa`` [Pa], or else ``sensors.noise_fraction``
        of ``rho Q^2 / 2`` with ``Q = motion.speed_m_s`` [m/s] and
        ``rho = fluid.density_kg_m3`` [kg/m^3].
    n_sensors : int
        Number of sensors N.

    Returns
    -------
    NoiseModel
        The same standard deviation [Pa] on each of the N sensors.

    Raises
    ------
    ConfigError
        If ``noise_pa`` is negative, or the fraction or speed is not positive.
    """
    if sc.sensors.noise_pa > 0:
        return NoiseModel.absolute(sc.sensors.noise_pa, n_sensors)
    if sc.sensors.noise_pa < 0:
        raise ConfigError(f"sensors.noise_pa must be non-negative, got {sc.sensors.noise_pa!r}")
    return NoiseModel.from_fraction(sc.sensors.noise_fraction, sc.motion.speed_m_s, n_sensors, sc.fluid.density_kg_m3)


def build_filter(sc: Scenario, pod: POD, layout: SensorLayout, noise: NoiseModel) -> GridBayesFilter:
    """Grid filter over the first ``pod.n_modes`` coefficients, bounds from the library.

    The grid spans the range of the training coefficients, widened on each
    side by ``filter.margin`` times that range.

    Parameters
    ----------
    sc : Scenario
        Uses ``pod.n_modes``, the ``filter`` section (grid points, margin,
        diffusion, likelihood) and ``fluid.density_kg_m3`` [kg/m^3].
    pod : POD
        Fitted model; its training coefficients set the grid bounds.
    layout : SensorLayout
        Sensors of the measurement model.
    noise : NoiseModel
        Sensor noise assumed by the likelihood [Pa].

    Returns
    -------
    GridBayesFilter
        With a :class:`~lateralline.estimation.DiffusionMotion` whose standard
        deviation per sqrt(s) is ``filter.diffusion`` times each
        coefficient's grid range.

    Raises
    ------
    ConfigError
        If a ``filter`` setting is invalid.
    """
    o = sc.pod.n_modes
    fs = sc.filter
    if fs.likelihood not in ("correlated", "independent"):
        raise ConfigError(f"filter.likelihood must be 'correlated' or 'independent', got {fs.likelihood!r}")
    if not fs.margin >= 0:
        raise ConfigError(f"filter.margin must be non-negative, got {fs.margin!r}")
    if not fs.diffusion:
        raise ConfigError("filter.diffusion must hold at least one value")
    max_nodes = 2.0e7
    if fs.grid_points ** o > max_nodes:
        fit = int(np.floor(max_nodes ** (1.0 / o)))
        raise ConfigError(
            f"filter grid of {fs.grid_points}^{o} = {float(fs.grid_points) ** o:.3g} nodes is too large "
            f"(limit {max_nodes:.0e}); set filter.grid_points to at most {fit} for {o} modes"
        )
    if any(not (isinstance(d, (int, float)) and d >= 0) for d in fs.diffusion):
        raise ConfigError(f"filter.diffusion values must be non-negative numbers, got {fs.diffusion!r}")
    c = pod.coefficients_[:, :o]
    lo, hi = c.min(axis=0), c.max(axis=0)
    span = np.maximum(hi - lo, 1e-12 * max(1.0, np.abs(c).max()))
    lo, hi = lo - fs.margin * span, hi + fs.margin * span
    diff = np.array([fs.diffusion[min(i, len(fs.diffusion) - 1)] for i in range(o)], dtype=float)
    model = MeasurementModel(pod, layout, o, sc.fluid.density_kg_m3)
    return GridBayesFilter(
        model, noise, lo, hi, fs.grid_points, DiffusionMotion(diff * (hi - lo)),
        correlated_noise=fs.likelihood == "correlated",
    )


def build_mapping(sc: Scenario, pod: POD, snapshots: SnapshotSet, hidden=None, kind=None, progress=None):
    """Coefficient -> (alpha, Q) mapping trained on the library.

    Parameters
    ----------
    sc : Scenario
        Uses the ``mapping`` section and ``pod.n_modes``.
    pod : POD
        Fitted model; its training coefficients are the inputs.
    snapshots : SnapshotSet
        The library; its flow conditions are the targets.
    hidden : int, optional
        Replaces ``mapping.hidden``.
    kind : {"mlp", "interpolation"}, optional
        Replaces ``mapping.kind``.
    progress : callable, optional
        ``progress(r, restarts)`` after each training restart.

    Returns
    -------
    MLPMapping or InterpolationMapping
        Fitted, or loaded from ``mapping.file`` when that is set (and
        neither ``hidden`` nor ``kind`` is given).

    Raises
    ------
    ModelFileError
        If ``mapping.file`` is unreadable or was trained on another POD model
        or another number of modes.
    """
    mp = sc.mapping
    if mp.file and hidden is None and kind is None:
        mapping = load_mapping(mp.file, pod=pod)
        if mapping.n_inputs_ != sc.pod.n_modes:
            raise ModelFileError(f"mapping file {mp.file!r} maps {mapping.n_inputs_} coefficients, pod.n_modes is {sc.pod.n_modes}")
        return mapping
    kind = kind or mp.kind
    if kind == "interpolation":
        mapping = InterpolationMapping()
    elif kind == "mlp":
        mapping = MLPMapping(
            hidden or mp.hidden, restarts=mp.restarts, validation_fraction=mp.validation_fraction,
            test_fraction=mp.test_fraction, max_epochs=mp.max_epochs, patience=mp.patience, seed=mp.seed,
        )
    else:
        raise ConfigError(f"mapping.kind must be 'mlp' or 'interpolation', got {kind!r}")
    return mapping.fit(pod.coefficients_[:, : sc.pod.n_modes], snapshots.alpha, snapshots.speed, progress=progress)


def build_parameter_posterior(sc: Scenario, filt: GridBayesFilter, mapping) -> ParameterPosterior:
    """The mapping evaluated on the filter's nodes, with bins over the library range.

    Parameters
    ----------
    sc : Scenario
        Uses the library's (Q, alpha) range, ``mapping.alpha_bin_deg`` and
        ``mapping.credibility``.
    filt : GridBayesFilter
        The filter whose posterior will be summarised.
    mapping : object
        ``predict(coefficients) -> (alpha, speed)``.

    Returns
    -------
    ParameterPosterior
        Alpha bins of ``mapping.alpha_bin_deg`` over the library's range
        widened by 5 deg each side; 100 speed bins over the library's speed
        range widened by 10 % each side.
    """
    a_edges, q_edges = parameter_bins(sc)
    return ParameterPosterior(filt.nodes, mapping, a_edges, q_edges, sc.mapping.credibility, spacing=filt.spacing_)


def parameter_bins(sc: Scenario):
    """Bin edges of the posterior densities of alpha and Q.

    Parameters
    ----------
    sc : Scenario
        Uses the library's (Q, alpha) range and ``mapping.alpha_bin_deg``.

    Returns
    -------
    alpha_edges : numpy.ndarray, shape (B + 1,)
        Every ``mapping.alpha_bin_deg`` over the library's alpha range widened
        by 5 deg each side [rad].
    speed_edges : numpy.ndarray, shape (101,)
        100 bins over the library's speed range widened by 10 % each side [m/s].
    """
    lib = sc.library
    step = sc.mapping.alpha_bin_deg
    a_edges = np.radians(np.arange(lib.alpha_min_deg - 5.0, lib.alpha_max_deg + 5.0 + 0.5 * step, step))
    span = lib.speed_max_m_s - lib.speed_min_m_s
    q_edges = np.linspace(lib.speed_min_m_s - 0.1 * span, lib.speed_max_m_s + 0.1 * span, 101)
    return a_edges, q_edges


@dataclass(frozen=True, eq=False)
class PodStudy:
    """Mode-selection results of one formulation (Table 3.1, Fig. 3.1).

    Parameters
    ----------
    formulation : str
    n_modes : numpy.ndarray of int, shape (R,)
    ebar_mean, ebar_max : numpy.ndarray, shape (R,)
        Ē over the library snapshots [%].
    energy_fraction : numpy.ndarray, shape (R,)
        Energy fraction of each mode.
    snapshots : SnapshotSet
    pod : POD
    body : ConformalBody
    layout : SensorLayout
    """

    formulation: str
    n_modes: np.ndarray
    ebar_mean: np.ndarray
    ebar_max: np.ndarray
    energy_fraction: np.ndarray
    snapshots: SnapshotSet
    pod: POD
    body: ConformalBody
    layout: SensorLayout


def run_pod_study(sc: Scenario, formulation=None) -> PodStudy:
    """Build the library, fit the POD and tabulate Ē against the mode count.

    Parameters
    ----------
    sc : Scenario
        All settings; ``pod.max_modes_report`` caps the mode counts tabulated.
    formulation : {"components", "speed"}, optional
        Replaces ``sc.pod.formulation`` when given.

    Returns
    -------
    PodStudy
        Mean and maximum Ē [%] over the library and the energy fraction for
        1 to ``min(pod.max_modes_report, modes available)`` modes, with the
        objects used.
    """
    body, layout, snaps, pod = build_reduced_model(sc, formulation)
    top = min(sc.pod.max_modes_report, pod.n_available)
    counts = np.arange(1, top + 1)
    errs = [pod.library_error(snaps, k) for k in counts]
    return PodStudy(
        formulation=pod.formulation, n_modes=counts, ebar_mean=np.array([e.mean() for e in errs]),
        ebar_max=np.array([e.max() for e in errs]), energy_fraction=pod.energy_fraction_[:top],
        snapshots=snaps, pod=pod, body=body, layout=layout,
    )


@dataclass(frozen=True, eq=False)
class EstimationStudy:
    """The chapter-4 estimation study and the objects it used.

    Parameters
    ----------
    scenario : Scenario
        The settings of the study.
    run : EstimationRun
        Time series of the simulated rotation (true and estimated
        coefficients, Ē, pressures).
    snapshots : SnapshotSet
        The training library; Ē is evaluated on its fluid points.
    pod : POD
        The fitted model whose coefficients are estimated.
    body : ConformalBody
        The robot body.
    layout : SensorLayout
        The pressure sensors on the body.
    mapping : object
        The coefficient -> (alpha, Q) mapping used for ``run.alpha_est``.
    """

    scenario: Scenario
    run: EstimationRun
    snapshots: SnapshotSet
    pod: POD
    body: ConformalBody
    layout: SensorLayout
    mapping: object = None

    @property
    def alpha_est(self):
        """Estimated angle of attack per sample [rad], shape (T,)."""
        return self.run.alpha_est

    @property
    def speed_est(self):
        """Estimated flow speed per sample [m/s], shape (T,)."""
        return self.run.speed_est


def run_estimation_study(sc: Scenario, progress=None) -> EstimationStudy:
    """Offline stage, then the simulated rotation with the filter in the loop.

    Parameters
    ----------
    sc : Scenario
        All settings; the ``motion`` section gives the speed [m/s],
        amplitude and offset [deg], frequency [Hz], duration [s] and sample
        rate [Hz], and ``run.seed`` seeds the sensor noise.
    progress : callable, optional
        Called as ``progress(k, n)`` after each of the n samples.

    Returns
    -------
    EstimationStudy

    Raises
    ------
    ConfigError
        If the motion speed or sample rate is not positive, the duration is
        negative, or another setting is invalid.
    """
    m = sc.motion
    for name, value in (("speed_m_s", m.speed_m_s), ("sample_rate_hz", m.sample_rate_hz)):
        if not value > 0:
            raise ConfigError(f"motion.{name} must be positive, got {value!r}")
    if not m.duration_s >= 0:
        raise ConfigError(f"motion.duration_s must be non-negative, got {m.duration_s!r}")
    lib = sc.library
    if not lib.speed_min_m_s - 1e-12 <= m.speed_m_s <= lib.speed_max_m_s + 1e-12:
        raise ConfigError(
            f"motion.speed_m_s = {m.speed_m_s} m/s is outside the library range "
            f"[{lib.speed_min_m_s}, {lib.speed_max_m_s}] m/s: widen library.speed_min_m_s/speed_max_m_s"
        )
    lo, hi = m.offset_deg - abs(m.amplitude_deg), m.offset_deg + abs(m.amplitude_deg)
    if lo < lib.alpha_min_deg - 1e-9 or hi > lib.alpha_max_deg + 1e-9:
        raise ConfigError(
            f"the motion sweeps alpha over [{lo:g}, {hi:g}] deg, outside the library range "
            f"[{lib.alpha_min_deg:g}, {lib.alpha_max_deg:g}] deg: widen library.alpha_min_deg/alpha_max_deg"
        )
    off = build_offline(sc)
    params = build_parameter_posterior(sc, off.filter, off.mapping)
    motion = SinusoidalMotion(np.radians(m.amplitude_deg), m.frequency_hz, np.radians(m.offset_deg))
    run = simulate_estimation(
        off.body, off.snapshots, off.pod, off.layout, off.noise, off.filter, motion, speed=m.speed_m_s, duration=m.duration_s,
        sample_rate=m.sample_rate_hz, rng=np.random.default_rng(sc.run.seed),
        circulation=sc.body.circulation_m2_s if not off.body.kutta else 0.0,
        density=sc.fluid.density_kg_m3, progress=progress, mapping=off.mapping, parameters=params,
    )
    return EstimationStudy(scenario=sc, run=run, snapshots=off.snapshots, pod=off.pod, body=off.body, layout=off.layout, mapping=off.mapping)


@dataclass(frozen=True, eq=False)
class OfflineStage:
    """The objects of the offline stage of one scenario, before any sample.

    Parameters
    ----------
    body : ConformalBody
        The robot body (or a panel body).
    layout : SensorLayout
        The N sensors.
    snapshots : SnapshotSet
        The training library.
    pod : POD
        The fitted model.
    noise : NoiseModel
        Sensor noise assumed by the filter [Pa].
    filter : GridBayesFilter
        The grid filter over the first ``pod.n_modes`` coefficients.
    mapping : object
        Coefficients -> (alpha, Q).
    """

    body: ConformalBody
    layout: SensorLayout
    snapshots: SnapshotSet
    pod: POD
    noise: NoiseModel
    filter: GridBayesFilter
    mapping: object


def build_reduced_model(sc: Scenario, formulation=None):
    """Body, sensors, snapshot library and fitted POD of a scenario.

    Parameters
    ----------
    sc : Scenario
        All settings.
    formulation : {"components", "speed"}, optional
        Replaces ``sc.pod.formulation`` when given.

    Returns
    -------
    body : ConformalBody or PanelBody
    layout : SensorLayout
    snapshots : SnapshotSet
    pod : POD
    """
    body = build_body(sc)
    layout = build_layout(sc, body)
    snaps = build_library(sc, body, layout)
    return body, layout, snaps, build_pod(sc, snaps, formulation)


def build_offline(sc: Scenario, progress=None) -> OfflineStage:
    """Body, sensors, library, POD, noise, filter and mapping of a scenario, in that order.

    Parameters
    ----------
    sc : Scenario
        All settings.
    progress : callable, optional
        ``progress(r, restarts)`` after each mapping training restart.

    Returns
    -------
    OfflineStage
    """
    body, layout, snaps, pod = build_reduced_model(sc)
    noise = build_noise(sc, layout.n_sensors)
    filt = build_filter(sc, pod, layout, noise)
    mapping = build_mapping(sc, pod, snaps, progress=progress)
    return OfflineStage(body=body, layout=layout, snapshots=snaps, pod=pod, noise=noise, filter=filt, mapping=mapping)
