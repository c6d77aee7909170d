"""The true flow of a study from its scenario: the closed-form potential flow, or a viscous library (``truth.file``).

:func:`truth_library` reads and checks a scenario's viscous library before
anything is built (it covers the study's (Q, alpha) range, it has the wall
pressure the sensors read, its wall carries the sensors);
:func:`make_truth` then gives the object the simulations sample, with the
same two methods either way: ``field(Q, alpha) -> (u, v)`` at the model's
field points and ``sensor_pressure(Q, alpha, rho)`` at its sensors.
"""

from __future__ import annotations

import numpy as np

from ..bodies import Body, make_body
from ..errors import ConfigError, GeometryError
from ..flow import SinusoidalRotation, SnapshotSet, TrueFlow, UnsteadyTruth, ViscousTruth, wall_projection
from ..flow.recorded import RecordedTruth
from ..io.viscous import library_path, read_truth_library
from ..scenario import Scenario
from ..sensors.unsteady import robot_panels

__all__ = ["SENSOR_WALL_TOLERANCE", "truth_library", "check_on_wall", "make_truth", "viscous_truth", "unsteady_truth",
           "urans_truth", "recorded_truth"]

#: Largest distance of a sensor from a truth library's wall polyline, as a fraction of the body length.
SENSOR_WALL_TOLERANCE = 2e-3


def truth_library(sc: Scenario, checks=(), layout=None, joint=False):
    """The scenario's viscous truth library, checked; None for the closed-form truth (empty ``truth.file``).

    Parameters
    ----------
    sc : Scenario
        Uses the ``truth`` section and the body.
    checks : sequence of (float, float, float, str)
        ``(Q [m/s], alpha_lo [deg], alpha_hi [deg], what)`` the study visits;
        each must be covered by the converged cases.
    layout : SensorLayout, optional
        The sensors, which must lie on the library's wall.
    joint : bool
        A joint (u, v, p) model is to be trained on it: the field pressure is needed too.

    Returns
    -------
    SnapshotSet or None

    Raises
    ------
    ConfigError
        One line: the file is missing or unreadable, has no wall pressure
        for the pressure sensors, has another field grid than the scenario,
        or does not cover a (Q, alpha) range.
    GeometryError
        A sensor is off the library's wall (another body or frame).
    """
    if not sc.truth.file:
        return None
    if str(sc.truth.file).startswith("urans:"):
        raise ConfigError(f"truth.file = {sc.truth.file!r} is a recorded run of a prescribed motion: the estimation study "
                          "reads it (lateralline estimate); this study changes or sweeps the motion, so it needs a truth that "
                          "responds to it (the potential flow or a steady viscous library)")
    lib = read_truth_library(library_path(sc.truth.file), converged_only=not sc.truth.include_unconverged)
    where = f"truth.file = {sc.truth.file!r}"
    if lib.probe_p is None or lib.probe_theta.size == 0:
        raise ConfigError(f"{where} has no wall pressure (surface_p / probe_p): the pressure sensors cannot read it")
    if joint and lib.p is None:
        raise ConfigError(f"{where} has no field pressure 'p': a joint (u, v, p) model cannot be trained on it")
    if layout is not None:
        check_on_wall(lib, layout.z, make_body(sc.body).length, where)
    f = sc.field
    if all(v == v for v in (f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m)):  # resolved: the model's grid must be the library's
        same = (f.nx, f.ny) == (lib.x.size, lib.y.size) and np.allclose([f.x_min_m, f.x_max_m, f.y_min_m, f.y_max_m],
                                                                        [lib.x[0], lib.x[-1], lib.y[0], lib.y[-1]], atol=1e-6)
        if not same:
            raise ConfigError(f"{where}: its field grid is {lib.x.size} x {lib.y.size} over x {lib.x[0]:.4g}..{lib.x[-1]:.4g} m, "
                              f"y {lib.y[0]:.4g}..{lib.y[-1]:.4g} m; the scenario's field grid must be the same (Ē compares the fields "
                              f"point by point): set field.nx, ny, x_min_m ... or leave them at their defaults")
    truth = ViscousTruth(lib)
    for speed, lo, hi, what in checks:
        try:
            truth.check_covers(speed, np.radians(lo), np.radians(hi), what)
        except ConfigError as exc:
            raise ConfigError(f"{where}: {exc}") from None
    return lib


def check_on_wall(lib: SnapshotSet, z, length, where):
    """Refuse sensor positions farther than :data:`SENSOR_WALL_TOLERANCE` x ``length`` from the library's wall.

    Parameters
    ----------
    lib : SnapshotSet
        With wall probes ``probe_z`` [m] (unchecked without them).
    z : array_like of complex, shape (N,)
        Sensor positions [m].
    length : float
        Body length [m].
    where : str
        The setting, for the message.

    Raises
    ------
    GeometryError
    """
    if lib.probe_z is None:
        return
    _, d = wall_projection(lib.probe_z, lib.probe_theta, z)
    tol = SENSOR_WALL_TOLERANCE * length
    bad = np.flatnonzero(d > tol)
    if bad.size:
        k = int(bad[0])
        zk = np.atleast_1d(z)[k]
        raise GeometryError(f"{where}: sensor {k + 1} at ({zk.real:.4g}, {zk.imag:.4g}) m is {d[k] * 1e3:.3g} mm off the library's wall "
                            f"(tolerance {tol * 1e3:.3g} mm): the library is of another body or frame")


def viscous_truth(sc: Scenario, lib: SnapshotSet, body: Body, sensor_z, points=None):
    """A :class:`~lateralline.flow.ViscousTruth` of a checked library for sensors at ``sensor_z``.

    Parameters
    ----------
    sc : Scenario
        Uses ``truth.reference`` (and ``body.circulation_m2_s``).
    lib : SnapshotSet
        From :func:`truth_library`.
    body : Body
        The robot (the potential-flow reference is built on it).
    sensor_z : array_like of complex, shape (N,)
        Sensor positions [m]; each is read at the nearest point of the library's wall.
    points : array_like of complex, shape (P,), optional
        Field points (on the library's grid); default the library's fluid points.

    Returns
    -------
    ViscousTruth

    Raises
    ------
    ConfigError
        If ``truth.reference = "potential"`` and the library's wall is not the body's surface.
    """
    theta, _ = wall_projection(lib.probe_z, lib.probe_theta, sensor_z) if lib.probe_z is not None else (None, None)
    if theta is None:
        raise ConfigError(f"truth.file = {sc.truth.file!r} has no wall coordinates (surface_x/y, probe_x/y) to place the sensors on")
    reference = None
    if sc.truth.reference == "potential":
        try:
            wall_theta = body.angles_from_coordinates(lib.probe_z)
        except GeometryError as exc:
            raise ConfigError(f"truth.reference = 'potential' needs the library's wall on the body's surface ({exc}); "
                              "use truth.reference = 'none'") from None
        circ = 0.0 if body.kutta else float(sc.body.circulation_m2_s)
        reference = TrueFlow(body, lib.points(), wall_theta, circ)
    return ViscousTruth(lib, theta, points=points, reference=reference)


def make_truth(model, lib=None):
    """The truth a simulation samples for an offline model: closed form (``lib`` None) or viscous.

    Parameters
    ----------
    model : OfflineModel
        With its body, sensors, library (the field points) and scenario.
    lib : SnapshotSet, optional
        A checked viscous library (:func:`truth_library`).

    Returns
    -------
    TrueFlow, ViscousTruth or UnsteadyTruth
        ``truth.kind = "unsteady_panel"``: the unsteady panel method along
        the scenario's motion (:func:`unsteady_truth`).
    """
    points = model.snapshots.points()
    if model.scenario.truth.kind == "unsteady_panel":
        return unsteady_truth(model)
    if lib is None:
        return TrueFlow(model.body, points, model.layout.theta, model.circulation)
    return viscous_truth(model.scenario, lib, model.body, model.layout.z, points=points)


def unsteady_truth(model):
    """The unsteady panel method along the scenario's motion, at its sample times (``truth.kind = "unsteady_panel"``).

    The body's panels: the contour body's own, or ``truth.panels`` panels on
    a conformal body's outline; the sensors are placed on them by their
    coordinates; the pitch axis is on the chord line at ``truth.pivot_fraction``
    of the chord from the head.

    Parameters
    ----------
    model : OfflineModel
        With its body, sensors, library (the field points) and scenario.

    Returns
    -------
    UnsteadyTruth

    Raises
    ------
    ConfigError
        For a joint POD (the truth has no field pressure).
    GeometryError
        For a trailing edge with a gap.
    """
    sc = model.scenario
    if model.pod.formulation == "joint":
        raise ConfigError("truth.kind = 'unsteady_panel' has no field pressure: use pod.formulation = 'components' or 'speed'")
    body, pivot = robot_panels(model.body, sc)
    m = sc.motion
    times = np.arange(int(np.floor(m.duration_s * m.sample_rate_hz + 1e-9)) + 1) / m.sample_rate_hz
    rotation = SinusoidalRotation(np.radians(m.amplitude_deg), m.frequency_hz, np.radians(m.offset_deg))
    return UnsteadyTruth(body, rotation, m.speed_m_s, times, body.angles_from_coordinates(model.layout.z),
                         model.snapshots.points(), pivot=pivot, steps_per_sample=sc.truth.steps_per_sample,
                         density=sc.fluid.density_kg_m3, circulation=model.circulation)


def urans_truth(run, sensor_z, points, max_distance=None):
    """A recorded truth from a shipped URANS run for sensors at ``sensor_z`` and field points ``points``.

    Parameters
    ----------
    run : lateralline.io.urans.UransRun
        The run.
    sensor_z : array_like of complex, shape (N,)
        Sensor positions [m] (body frame of the run).
    points : array_like of complex, shape (P,)
        Field points [m]; the run's frames are interpolated bilinearly onto
        them (NaN where a neighbour is inside the body or off the grid).
    max_distance : float, optional
        Largest sensor distance from the run's wall [m] (default 0.2 % of the chord).

    Returns
    -------
    RecordedTruth
        Study time 0 at the start of the run's kept window.
    """
    from scipy.interpolate import RegularGridInterpolator

    z = np.asarray(points, dtype=complex).ravel()
    q = np.column_stack([z.imag, z.real])
    frames = []
    for name in ("u", "v", "p"):
        a = np.asarray(getattr(run, name), dtype=float)
        if a.size == 0:
            frames.append(np.full((len(run.field_t), z.size), np.nan))
            continue
        frames.append(np.stack([RegularGridInterpolator((run.y, run.x), f, bounds_error=False, fill_value=np.nan)(q) for f in a]))
    chord = float(run.meta.get("chord_m", 0.192))
    tol = 2e-3 * chord if max_distance is None else max_distance
    return RecordedTruth(run.wall_t, run.wall_x + 1j * run.wall_y, run.wall_p, sensor_z, run.field_t, *frames,
                         t0=float(run.meta["kept_from_s"]), max_distance=tol)


def recorded_truth(sc: Scenario, model):
    """The truth of ``truth.file = "urans:<run>"``: a shipped URANS run read at the model's sensors and field points.

    Parameters
    ----------
    sc : Scenario
        Its motion must be the run's, its duration within the run's kept window.
    model : OfflineModel
        The estimator's offline model (sensors, field points).

    Returns
    -------
    RecordedTruth

    Raises
    ------
    ConfigError
        An unknown run, another motion, a longer duration, sensors off the run's wall.
    """
    from ..io.urans import read_urans_run

    name = str(sc.truth.file).split(":", 1)[1]
    run = read_urans_run(name)
    _check_motion(sc, run)
    span = float(run.meta["kept_to_s"] - run.meta["kept_from_s"])
    if sc.motion.duration_s > span + 1e-9:
        raise ConfigError(f"motion.duration_s = {sc.motion.duration_s:g} s is longer than the URANS run {name!r} ({span:g} s kept)")
    try:
        return urans_truth(run, model.layout.z, model.snapshots.points())
    except ConfigError as exc:
        raise ConfigError(f"truth.file = {sc.truth.file!r}: {exc}") from None


def _check_motion(sc, run):
    m, rm = sc.motion, run.meta["motion"]
    same = (np.isclose(m.amplitude_deg, rm["amplitude_deg"]) and np.isclose(m.frequency_hz, rm["frequency_hz"])
            and np.isclose(m.offset_deg, rm.get("offset_deg", 0.0)) and np.isclose(m.speed_m_s, run.meta["speed_m_s"]))
    if not same:
        raise ConfigError(f"the scenario's motion (±{m.amplitude_deg:g}° at {m.frequency_hz:g} Hz, offset {m.offset_deg:g}°, "
                          f"{m.speed_m_s:g} m/s) is not the URANS run's {run.name!r} (±{rm['amplitude_deg']:g}° at "
                          f"{rm['frequency_hz']:g} Hz, {run.meta['speed_m_s']:g} m/s)")
