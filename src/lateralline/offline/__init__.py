"""The offline stage, built once per scenario: body -> sensors -> snapshot library -> POD -> filter -> mapping.

:func:`build_model` runs it and returns one :class:`~lateralline.estimation.OfflineModel` (the type every
study, the live :class:`~lateralline.estimation.Estimator` and the model file use); each ``build_*`` function is
one step of it.  :func:`load_scenario` reads a scenario and resolves the settings that derive from the body
(:func:`resolve_scenario`), which the settings package cannot do itself since it imports no later stage.
"""

from __future__ import annotations

from dataclasses import replace
from datetime import UTC, datetime

import numpy as np

from ..bodies import Body, make_body, prism_inertia
from ..errors import ConfigError, ModelFileError
from ..estimation import MAPPINGS, OfflineModel, check_representable
from ..flow.snapshots import FieldGrid, SnapshotSet, default_field_grid, generate_library, parameter_grid
from ..io.netcdf import load_mapping
from ..io.readers import read_library
from ..io.viscous import library_path, read_truth_library
from ..pod import POD
from ..scenario import Scenario, filter_kind, read_scenario
from ..sensors import NoiseModel, PressureDifferences, SensorLayout
from ..sensors.unsteady import build_tap_model
from ..version import __version__

__all__ = ["OfflineModel", "load_scenario", "resolve_scenario", "build_model", "build_reduced_model", "with_layout", "circulation_of",
           "build_grid", "build_layout", "build_library", "build_pod", "build_noise", "build_measurement", "filter_grid", "build_mapping", "parameter_bins"]


def load_scenario(source="joukowski", overrides=()):
    """Read a scenario and resolve the settings derived from its body.

    Parameters
    ----------
    source : str or pathlib.Path
        A built-in scenario (``circle``, ``joukowski``, ``naca0012``,
        ``fish``) or a TOML file.
    overrides : sequence of str
        ``section.key=value`` strings, applied in order.

    Returns
    -------
    Scenario
        With every derived default (the field grid, the inertia) filled in.

    Raises
    ------
    ConfigError
        If the source or a setting is invalid.

    Examples
    --------
    >>> import lateralline as ll
    >>> ll.load_scenario("joukowski", ["sensors.noise_fraction=0.05"]).sensors
    SensorsSection(angles_deg=[160.0, 170.0, 190.0, 200.0], coordinates_m=[], arc_fractions=[], noise_fraction=0.05, noise_pa=0.0)
    """
    return resolve_scenario(read_scenario(source, overrides))


def resolve_scenario(sc: Scenario) -> Scenario:
    """Fill in the settings left NaN to derive them from the body, and ``filter.kind = "auto"`` from the mode count.

    The field grid's extent defaults to ``[-L, L] x [-L/2, L/2]`` around a
    foil and ``[-2D, 2D] x [-D, D]`` around a blunt body
    (:func:`~lateralline.flow.default_field_grid`); the inertia to that of a
    neutrally buoyant prism of ``control.span_m`` plus its added inertia
    (:func:`~lateralline.bodies.prism_inertia`).

    Parameters
    ----------
    sc : Scenario
        A scenario from :func:`~lateralline.scenario.read_scenario`.

    The filter of ``"auto"`` is :func:`lateralline.scenario.filter_kind`'s.

    Returns
    -------
    Scenario
        ``sc`` itself if nothing is left to derive.

    Examples
    --------
    >>> import math, dataclasses, lateralline as ll
    >>> sc = ll.Scenario()
    >>> sc = dataclasses.replace(sc, field=dataclasses.replace(sc.field, x_min_m=math.nan))   # NaN: derive it
    >>> round(ll.resolve_scenario(sc).field.x_min_m, 4)   # [m]: one chord upstream of the foil's centre
    -0.192
    """
    if sc.filter.kind == "auto":
        sc = replace(sc, filter=replace(sc.filter, kind=filter_kind("auto", sc.pod.n_modes)[0]))
    f, c = sc.field, sc.control
    derive_field = any(v != v for v in (f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m))  # NaN: derive
    derive_inertia = c.inertia_kg_m2 != c.inertia_kg_m2
    if not (derive_field or derive_inertia):
        return sc
    body = make_body(sc.body)
    if derive_field:
        g = default_field_grid(body, f.nx, f.ny)
        f = replace(f, x_min_m=g.x_min if f.x_min_m != f.x_min_m else f.x_min_m, x_max_m=g.x_max if f.x_max_m != f.x_max_m else f.x_max_m,
                    y_min_m=g.y_min if f.y_min_m != f.y_min_m else f.y_min_m, y_max_m=g.y_max if f.y_max_m != f.y_max_m else f.y_max_m)
        sc = replace(sc, field=f)
    if derive_inertia:
        rho = sc.fluid.density_kg_m3
        body_j, added_j = prism_inertia(body.outline(2000), c.span_m, fluid_density=rho, body_density=rho)
        sc = replace(sc, control=replace(c, inertia_kg_m2=round(body_j + added_j, 12)))
    return sc


def circulation_of(sc: Scenario, body: Body):
    """The circulation of the scenario's flow: ``body.circulation_m2_s``, or 0 for a Kutta body [m^2/s].

    Parameters
    ----------
    sc : Scenario
        Supplies ``body.circulation_m2_s``.
    body : Body
        Its Kutta condition, if it has a trailing edge, sets the circulation instead.

    Returns
    -------
    float
    """
    return 0.0 if body.kutta else float(sc.body.circulation_m2_s)


def build_grid(sc: Scenario) -> FieldGrid:
    """The field grid of the scenario."""
    f = sc.field
    return FieldGrid(f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m, f.nx, f.ny)


def build_layout(sc: Scenario, body: Body) -> SensorLayout:
    """Sensors by coordinates if given, else by polar angle.

    Parameters
    ----------
    sc : Scenario
        Uses ``sensors.coordinates_m`` (``[[x, y], ...]`` [m] on the surface)
        if non-empty, else ``sensors.arc_fractions`` if non-empty, else
        ``sensors.angles_deg`` (surface parameter [deg]: circle-plane polar
        angle, or 360 x arc-length fraction on a panel body).
    body : Body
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


def build_library(sc: Scenario, body: Body, layout: SensorLayout) -> SnapshotSet:
    """Potential-flow snapshot library with probes at the sensors and on a ring.

    Parameters
    ----------
    sc : Scenario
        Uses the ``library`` section (flow conditions, probe-ring spacing
        [deg]), the ``field`` section (field grid [m]) and, for a body without
        a trailing edge, ``body.circulation_m2_s`` [m^2/s].
    body : Body
        The robot body.
    layout : SensorLayout
        Its sensor angles are the first probes, so the POD modes are exact at
        the sensors.

    Returns
    -------
    SnapshotSet
        One snapshot per flow condition of :func:`parameter_grid`; probes at
        the N sensors followed by a ring every ``library.probe_step_deg``
        degrees from polar angle 0.  With ``library.file`` set, the snapshots
        of that file instead (:func:`~lateralline.io.readers.read_library`; a
        shipped CFD library by name, ``library:joukowski_viscous``, or a CFD
        ``.npz``: :func:`~lateralline.io.viscous.read_truth_library`).

    Raises
    ------
    ConfigError
        If the library settings are invalid.
    """
    lib = sc.library
    if lib.file:
        path = library_path(lib.file, setting="library.file")
        return read_truth_library(path) if path.suffix.lower() == ".npz" else read_library(path, viscous_scattered=True)
    speed, alpha = parameter_grid(lib.speed_min_m_s, lib.speed_max_m_s, lib.speed_step_m_s, lib.alpha_min_deg, lib.alpha_max_deg, lib.alpha_step_deg)
    ring = np.radians(np.arange(0.0, 360.0 - 1e-9, lib.probe_step_deg))
    probes = np.concatenate([layout.theta, ring])
    return generate_library(body, build_grid(sc), speed, alpha, probes, circulation=circulation_of(sc, body))


def build_pod(sc: Scenario, snapshots: SnapshotSet, formulation=None) -> POD:
    """Fitted POD model (``formulation`` overrides the scenario's).

    Parameters
    ----------
    sc : Scenario
        Uses the ``pod`` section (formulation, ``subtract_mean``, method;
        the truncated methods compute ``max(n_modes, max_modes_report)``
        modes) and checks ``pod.n_modes`` against the modes available.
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
    # the modes the studies use: the truncated methods compute these, the exact ones (auto's choice here) all
    rank = max(sc.pod.n_modes, sc.pod.max_modes_report)
    pod = POD(formulation or sc.pod.formulation, subtract_mean=sc.pod.subtract_mean, method=sc.pod.method, rank=rank).fit(snapshots)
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
        Uses ``sensors.noise_pa`` [Pa], or else ``sensors.noise_fraction`` of ``rho Q^2 / 2`` with
        ``Q = motion.speed_m_s`` [m/s] and ``rho = fluid.density_kg_m3`` [kg/m^3].
    n_sensors : int
        Number of sensors N.

    Returns
    -------
    NoiseModel
        The same standard deviation [Pa] on each of the N sensors.

    Raises
    ------
    ConfigError
        If the fraction or the speed is not positive (a negative ``noise_pa`` is refused when the scenario is read).
    """
    if sc.sensors.noise_pa > 0:
        return NoiseModel.absolute(sc.sensors.noise_pa, n_sensors)
    return NoiseModel.from_fraction(sc.sensors.noise_fraction, sc.motion.speed_m_s, n_sensors, sc.fluid.density_kg_m3)


def build_measurement(sc: Scenario, pod: POD, layout: SensorLayout, noise: NoiseModel) -> PressureDifferences:
    """The measurement model of the filter: pairwise pressure differences of the first ``pod.n_modes`` modes.

    Parameters
    ----------
    sc : Scenario
        Uses ``pod.n_modes``, ``fluid.density_kg_m3`` [kg/m^3] and ``filter.likelihood``.
    pod : POD
        Fitted model with probes at (or around) the sensors.
    layout : SensorLayout
        The sensors.
    noise : NoiseModel
        Their noise [Pa].

    Returns
    -------
    PressureDifferences
    """
    return PressureDifferences(pod, layout, sc.pod.n_modes, noise, sc.fluid.density_kg_m3, sc.filter.likelihood == "correlated")


def filter_grid(sc: Scenario, pod: POD):
    """The grid filter's domain and random walk over the first ``pod.n_modes`` coefficients, bounds from the library.

    The grid spans the range of the training coefficients, widened on each side by ``filter.margin`` times that range.

    Parameters
    ----------
    sc : Scenario
        Uses ``pod.n_modes``, the ``filter`` section (grid points, margin,
        diffusion, likelihood) and ``fluid.density_kg_m3`` [kg/m^3].
    pod : POD
        Fitted model; its training coefficients set the grid bounds.

    Returns
    -------
    dict
        ``filter_lower``, ``filter_upper`` (O,), ``filter_points`` (O,) of int, ``filter_diffusion`` (O,): the
        standard deviation per sqrt(s) of the :class:`~lateralline.estimation.RandomWalk`, ``filter.diffusion`` times
        each coefficient's grid range.

    Raises
    ------
    ConfigError
        If a ``filter`` setting is invalid.
    """
    o = sc.pod.n_modes
    fs = sc.filter  # bounds and size checked by the scenario's validation (budget.py)
    c = pod.coefficients_[:, :o]
    lo, hi = c.min(axis=0), c.max(axis=0)
    span = np.maximum(hi - lo, 1e-12 * max(1.0, np.abs(c).max()))
    lo, hi = lo - fs.margin * span, hi + fs.margin * span
    diff = np.array([fs.diffusion[min(i, len(fs.diffusion) - 1)] for i in range(o)], dtype=float)
    return {"filter_lower": lo, "filter_upper": hi, "filter_points": np.full(o, int(fs.grid_points)), "filter_diffusion": diff * (hi - lo)}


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
    kind : str, optional
        Replaces ``mapping.kind`` (a key of :data:`~lateralline.estimation.MAPPINGS`).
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
    lib = sc.library  # refuse modes that cannot tell two library flows apart (e.g. one components mode: +alpha = -alpha)
    check_representable(pod.coefficients_[:, : sc.pod.n_modes], snapshots.alpha, snapshots.speed, np.radians(lib.alpha_step_deg),
                        lib.speed_step_m_s, f"pod.n_modes = {sc.pod.n_modes} ({pod.formulation} POD)")
    mp = sc.mapping
    if mp.file and hidden is None and kind is None:
        mapping = load_mapping(mp.file, pod=pod)
        if mapping.n_inputs_ != sc.pod.n_modes:
            raise ModelFileError(f"mapping file {mp.file!r} maps {mapping.n_inputs_} coefficients, pod.n_modes is {sc.pod.n_modes}")
        return mapping
    mapping = MAPPINGS[kind or mp.kind].from_settings(mp, hidden=hidden)
    return mapping.fit(pod.coefficients_[:, : sc.pod.n_modes], snapshots.alpha, snapshots.speed, progress=progress)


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


def build_reduced_model(sc: Scenario, formulation=None, model: OfflineModel | None = None):
    """Body, sensors, snapshot library and fitted POD of a scenario (the part of the offline stage the POD study needs).

    Parameters
    ----------
    sc : Scenario
        All settings (resolved if it is not yet).
    formulation : {"components", "speed"}, optional
        Replaces ``sc.pod.formulation`` when given.
    model : OfflineModel, optional
        Built by :func:`build_model` for a scenario with the same body,
        sensors, field and library sections (the caller's promise): its body,
        layout and library are reused, and its POD if of the formulation
        asked for (else one is fitted on its library).

    Returns
    -------
    body : Body
    layout : SensorLayout
    snapshots : SnapshotSet
    pod : POD
    """
    sc = resolve_scenario(sc)
    if model is not None:
        want = formulation or sc.pod.formulation
        pod = model.pod if model.pod.formulation == want else build_pod(sc, model.snapshots, want)
        return model.body, model.layout, model.snapshots, pod
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    snaps = build_library(sc, body, layout)
    return body, layout, snaps, build_pod(sc, snaps, formulation)


def with_layout(model: OfflineModel, layout: SensorLayout, scenario: Scenario | None = None) -> OfflineModel:
    """The same offline model with other sensors: new measurement model, noise and filter grid; the rest shared.

    The library and POD do not depend on the sensors beyond their probes
    (modes at other angles are interpolated along the probe ring), so a
    placement study can try many layouts on one offline stage.

    Parameters
    ----------
    model : OfflineModel
        Built by :func:`build_model` (with its POD).
    layout : SensorLayout
        The new sensors.
    scenario : Scenario, optional
        Settings for the noise and filter (default: the model's).

    Returns
    -------
    OfflineModel
    """
    sc = scenario or model.scenario
    noise = build_noise(sc, layout.n_sensors)
    return replace(model, scenario=sc, layout=layout, noise=noise, measurement=build_measurement(sc, model.pod, layout, noise),
                   **filter_grid(sc, model.pod))


def build_model(sc: Scenario, progress=None) -> OfflineModel:
    """Run the offline stage of a scenario: body, sensors, library, POD, noise, filter grid and mapping, in that order.

    Parameters
    ----------
    sc : Scenario
        All settings (resolved if it is not yet).
    progress : callable, optional
        ``progress(r, restarts)`` after each mapping training restart.

    Returns
    -------
    OfflineModel
        With its body, snapshot library and POD (which a model file does not keep).
        From a viscous ``library.file`` (no-slip CFD data): the CFD-trained model,
        joint POD and fitted quadratic taps (:func:`lateralline.offline.viscous.build_library_model`).

    Raises
    ------
    ConfigError
        If a setting is invalid.

    Examples
    --------
    >>> import lateralline as ll
    >>> model = ll.build_model(ll.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41"]))
    >>> print(model.layout.n_sensors, "sensors,", model.n_modes, "modes")
    4 sensors, 2 modes
    """
    sc = resolve_scenario(sc)
    if sc.library.file:
        body = make_body(sc.body)
        snaps = build_library(sc, body, None)
        if snaps.attrs.get("no_slip"):
            from .viscous import build_library_model

            return build_library_model(sc, snaps, progress=progress)
    body, layout, snaps, pod = build_reduced_model(sc)
    o = sc.pod.n_modes
    mapping = build_mapping(sc, pod, snaps, progress=progress)
    a_edges, q_edges = parameter_bins(sc)
    noise = build_noise(sc, layout.n_sensors)
    taps = build_tap_model(sc, body, layout.z) if sc.filter.model == "unsteady" else None
    return OfflineModel(
        scenario=sc, layout=layout, measurement=build_measurement(sc, pod, layout, noise), noise=noise, **filter_grid(sc, pod), mapping=mapping,
        alpha_edges=a_edges, speed_edges=q_edges, credibility=sc.mapping.credibility,
        field_x=snaps.x, field_y=snaps.y, field_mask=snaps.mask, field_modes=pod.modes_[:, :o], field_mean=pod.mean_,
        singular_values=pod.singular_values_, library_coefficients=pod.coefficients_[:, :o],
        library_alpha=snaps.alpha, library_speed=snaps.speed, circulation=circulation_of(sc, body), unsteady=taps,
        body=body, snapshots=snaps, pod=pod,
        version=__version__, created=datetime.now(UTC).isoformat(timespec="seconds"),
    )
