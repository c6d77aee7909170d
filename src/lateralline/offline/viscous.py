"""The CFD-trained offline model: an estimator built from a viscous library itself (``library.file``, or with cases held out).

The training cases are interpolated
(:class:`~lateralline.flow.ViscousTruth` without a potential-flow
reference, so nothing but the CFD cases enters) onto a regular (Q, alpha)
grid over the largest rectangle they cover around the robot's speed; that
grid is the snapshot library: its joint (u, v, p) POD gives the modes (the
interpolated snapshots are linear combinations of the training cases, so
they span exactly the cases' span: the grid only labels it for the
mapping), the wall pressure at the taps is fitted as quadratic forms of the
coefficients (:class:`~lateralline.sensors.QuadraticTaps`, pairwise
differences as the thesis' sensors), and the mode count is the smallest
whose library energy meets a target.  The filter is any of the registry
that does not need an affine measurement (``filter.kind``), the mapping the
scenario's.  :func:`lateralline.build_model` calls :func:`build_library_model`
when ``library.file`` is a viscous library (a shipped one, a ``lateralline
cfd`` sweep's ``library.nc``, an imported OpenFOAM case with wall pressure).
"""

from __future__ import annotations

from dataclasses import replace
from datetime import UTC, datetime

import numpy as np

from ..bodies import make_body
from ..errors import ConfigError, GeometryError
from ..estimation import OfflineModel
from ..flow import SnapshotSet, ViscousTruth, along_wall, subset, wall_projection
from ..flow.scattered import interpolate_scattered
from ..pod import select_n_modes
from ..scenario import Scenario
from ..sensors import LinearSensors, PressureTaps, QuadraticTaps, SensorLayout
from ..version import __version__
from . import (
    build_grid,
    build_layout,
    build_mapping,
    build_noise,
    build_pod,
    filter_grid,
    parameter_bins,
    resolve_scenario,
)

__all__ = ["TAPS", "training_rectangle", "interpolated_library", "fitted_taps", "build_cfd_model", "on_field_grid", "build_library_model"]


def training_rectangle(truth: ViscousTruth, speed, need_deg):
    """The largest (Q, alpha) rectangle the training cases cover around ``speed`` that contains the angles needed.

    Parameters
    ----------
    truth : ViscousTruth
        Of the training cases.
    speed : float
        Test speed [m/s].
    need_deg : tuple of float
        (lowest, highest) angle the tests visit [deg].

    Returns
    -------
    (float, float), (float, float)
        Speed range [m/s] and angle range [deg].

    Raises
    ------
    ConfigError
        If no library speeds around ``speed`` cover the angles needed.
    """
    s = truth.speeds
    lo_r, hi_r = np.radians(need_deg[0]), np.radians(need_deg[1])
    ok = np.array([truth.alpha_range(q)[0] <= lo_r + 1e-9 and truth.alpha_range(q)[1] >= hi_r - 1e-9 for q in s])
    j = int(np.searchsorted(s, speed - 1e-9))
    first = j - 1 if j == s.size or abs(s[min(j, s.size - 1)] - speed) > 1e-9 else j
    last = min(j, s.size - 1)
    if first < 0 or not ok[first] or not ok[last]:
        raise ConfigError(f"the training cases do not cover alpha {need_deg[0]:g} to {need_deg[1]:g} deg around Q = {speed:g} m/s")
    while first > 0 and ok[first - 1]:
        first -= 1
    while last < s.size - 1 and ok[last + 1]:
        last += 1
    block = s[first:last + 1]
    lo = max(truth.alpha_range(q)[0] for q in block)
    hi = min(truth.alpha_range(q)[1] for q in block)
    return (float(block[0]), float(block[-1])), (float(np.degrees(lo)), float(np.degrees(hi)))


def interpolated_library(truth: ViscousTruth, speeds, alphas) -> SnapshotSet:
    """Snapshots of an interpolated truth on a (Q, alpha) grid, with the library's wall probes.

    Parameters
    ----------
    truth : ViscousTruth
        Built on the library's own fluid points (``points=None``).
    speeds : array_like, shape (nQ,)
        [m/s]
    alphas : array_like, shape (nA,)
        [rad]

    Returns
    -------
    SnapshotSet
        nQ x nA snapshots (speed-major), with ``p`` and ``probe_p``.
    """
    lib = truth.library
    q, a = np.meshgrid(np.asarray(speeds, float), np.asarray(alphas, float), indexing="ij")
    q, a = q.ravel(), a.ravel()
    u, v, p, wall = [], [], [], []
    for qi, ai in zip(q, a):
        ui, vi = truth.field(qi, ai)
        u.append(ui)
        v.append(vi)
        p.append(truth.pressure_field(qi, ai))
        wall.append(truth.wall_pressure(qi, ai, lib.probe_theta))
    return SnapshotSet(speed=q, alpha=a, x=lib.x, y=lib.y, mask=lib.mask, u=np.array(u), v=np.array(v), p=np.array(p),
                       probe_theta=lib.probe_theta, probe_p=np.array(wall), probe_z=lib.probe_z,
                       attrs={**lib.attrs, "source": f"interpolated from {truth.library.n_snapshots} CFD cases"})


#: Pressure-tap models of the CFD-trained estimator (``taps=``).
TAPS = ("pod", "affine", "quadratic")


def fitted_taps(pod, snaps: SnapshotSet, theta, n_modes, sigma, kind="quadratic"):
    """Pressure taps fitted by least squares to the library's wall pressure at the taps, as differences.

    ``"pod"`` is the POD's own extension of the modes to the wall
    (:class:`~lateralline.sensors.PressureTaps`): without mean subtraction
    it has no intercept, so its pressure is proportional to the first
    coefficient (about Q) while the wall pressure grows as Q^2: the slope
    in Q is half the true one.  ``"affine"`` fits ``p = b + H c`` (the local
    slope right, but linear in alpha where the leading-edge pressure is even
    in it); ``"quadratic"`` fits ``p = [1, c] A [1, c]^T``, the structure of
    the thesis' Bernoulli model with forms from the CFD data.

    Parameters
    ----------
    pod : POD
        Fitted on ``snaps`` (joint).
    snaps : SnapshotSet
        The training library, with wall probes ``probe_p`` [Pa].
    theta : array_like, shape (N,)
        Tap positions in the library's ``probe_theta`` convention [rad].
    n_modes : int
    sigma : array_like, shape (N,)
        Noise per tap [Pa].
    kind : {"pod", "affine", "quadratic"}

    Returns
    -------
    LinearSensors or PressureTaps or QuadraticTaps
        Outputs the pairwise differences (the reference pressure is unknown, as for the thesis' sensors).
    """
    if kind not in TAPS:
        raise ConfigError(f"unknown tap model {kind!r}; use one of {', '.join(TAPS)}")
    if kind == "pod":
        return PressureTaps(pod, theta, n_modes, sigma)
    p = along_wall(snaps.probe_theta, snaps.probe_p, theta)  # (M, N)
    c = pod.coefficients_[:, :n_modes]
    labels = [f"tap at {np.degrees(t):.4g} deg" for t in np.atleast_1d(theta)]
    if kind == "quadratic":
        return QuadraticTaps.fit(c, p, sigma, labels=labels)
    rows, *_ = np.linalg.lstsq(np.column_stack([np.ones(c.shape[0]), c]), p, rcond=None)
    return LinearSensors(rows.T, sigma, differences=True, labels=labels)


def build_cfd_model(sc: Scenario, lib: SnapshotSet, body, sensor_z, train, speed, need_deg, *, energy_target=0.999, max_modes=6,
                    filter_kind="grid", taps="quadratic", n_modes=None, library_file=""):
    """The offline model of a robot trained on viscous cases only.

    Parameters
    ----------
    sc : Scenario
        The robot's settings (sensors, noise, filter, mapping, steps of the
        library grid ``library.speed_step_m_s`` and ``alpha_step_deg``).
    lib : SnapshotSet
        The viscous library (all converged cases).
    body : Body
        The robot body.
    sensor_z : array_like of complex, shape (N,)
        Sensor positions [m] (on the library's wall).
    train : array_like of int
        Cases used for training (:func:`held_out`).
    speed : float
        Test speed [m/s] (the training rectangle is built around it).
    need_deg : tuple of float
        Angles the tests visit [deg].
    energy_target : float
        Mode count: the smallest whose cumulative energy fraction of the
        joint POD reaches this (0.999: 2 modes for the Joukowski library).
    max_modes : int
        Upper limit of the mode count.
    filter_kind : str
        A ``filter.kind`` (``"grid"``, the thesis', for 2 modes; the dense
        grid grows as 151^O).
    taps : {"pod", "affine", "quadratic"}
        The pressure-tap model (:func:`fitted_taps`).
    n_modes : int, optional
        A fixed mode count instead of the energy target.
    library_file : str
        The ``library.file`` the model's scenario names (empty: the
        interpolated grid is the model's own library).

    Returns
    -------
    OfflineModel
        With ``snapshots`` the interpolated grid library and ``pod`` its joint POD.
    """
    truth = ViscousTruth(subset(lib, train))
    (q_lo, q_hi), (a_lo, a_hi) = training_rectangle(truth, speed, need_deg)
    ls = sc.library
    speeds = np.unique(np.append(np.arange(q_lo, q_hi + 1e-9, ls.speed_step_m_s), q_hi))
    alphas = np.radians(np.unique(np.append(np.arange(a_lo, a_hi + 1e-9, ls.alpha_step_deg), a_hi)))
    snaps = interpolated_library(truth, speeds, alphas)
    sc = resolve_scenario(sc)
    sc = replace(sc, library=replace(ls, speed_min_m_s=q_lo, speed_max_m_s=q_hi, alpha_min_deg=a_lo, alpha_max_deg=a_hi, file=library_file),
                 pod=replace(sc.pod, formulation="joint", n_modes=1), filter=replace(sc.filter, kind=filter_kind))
    pod = build_pod(sc, snaps)
    o = int(n_modes) if n_modes is not None else max(2, select_n_modes(pod, snaps, energy_target=energy_target, max_modes=max_modes))
    sc = replace(sc, pod=replace(sc.pod, n_modes=o))
    theta, _ = wall_projection(lib.probe_z, lib.probe_theta, sensor_z)
    layout = SensorLayout(theta=theta, z=np.asarray(sensor_z, dtype=complex))
    noise = build_noise(sc, layout.n_sensors)
    measurement = fitted_taps(pod, snaps, theta, o, noise.sigma, taps)
    a_edges, q_edges = parameter_bins(sc)
    return OfflineModel(
        scenario=sc, layout=layout, measurement=measurement, noise=noise, **filter_grid(sc, pod),
        mapping=build_mapping(sc, pod, snaps), alpha_edges=a_edges, speed_edges=q_edges, credibility=sc.mapping.credibility,
        field_x=snaps.x, field_y=snaps.y, field_mask=snaps.mask, field_modes=pod.modes_[:, :o], field_mean=pod.mean_,
        singular_values=pod.singular_values_, library_coefficients=pod.coefficients_[:, :o], library_alpha=snaps.alpha,
        library_speed=snaps.speed, circulation=0.0, body=body, snapshots=snaps, pod=pod, version=__version__,
        created=datetime.now(UTC).isoformat(timespec="seconds"),
    )


def on_field_grid(lib: SnapshotSet, grid, body) -> SnapshotSet:
    """A scattered viscous library (CFD cell centres: ``lateralline import CASE --patch``) interpolated onto a field grid.

    Parameters
    ----------
    lib : SnapshotSet
        Scattered ``field_points`` with ``u``, ``v`` [m/s] and ``p`` [Pa].
    grid : FieldGrid
        The scenario's field grid (``field`` section) [m].
    body : Body
        Its inside is masked out.

    Returns
    -------
    SnapshotSet
        On the grid (thin-plate-spline interpolation of the 24 nearest cell
        values, :func:`~lateralline.flow.interpolate_scattered`); the wall
        probes unchanged.

    Raises
    ------
    ConfigError
        If a grid point outside the body lies outside the data.
    """
    X, Y = np.meshgrid(grid.x, grid.y)
    z = (X + 1j * Y).ravel()
    pts = np.asarray(lib.field_points, complex)
    mask = ~np.asarray(body.contains(z), bool)
    values = np.concatenate([lib.u.T, lib.v.T, lib.p.T], axis=1)  # (P, 3M)
    try:
        on, _ = interpolate_scattered(pts, values, z[mask])
    except GeometryError as exc:
        raise ConfigError(f"library.file = the scattered CFD data do not cover the field grid ({exc}); "
                          "set field.x_min_m, x_max_m, y_min_m, y_max_m inside the CFD domain") from None
    m = lib.n_snapshots
    u, v, p = on[:, :m].T, on[:, m:2 * m].T, on[:, 2 * m:].T
    return SnapshotSet(speed=lib.speed, alpha=lib.alpha, x=grid.x, y=grid.y, mask=mask.reshape(X.shape), u=u, v=v, p=p,
                       probe_theta=lib.probe_theta, probe_p=lib.probe_p, probe_z=lib.probe_z,
                       attrs={**lib.attrs, "source": f"{lib.attrs.get('source', 'CFD data')} on the field grid"})


def build_library_model(sc: Scenario, lib: SnapshotSet, progress=None) -> OfflineModel:
    """The offline model of a robot trained on every case of a viscous library (``lateralline build`` with ``library.file``).

    The training rectangle is built around ``motion.speed_m_s`` and covers at
    least the angles of the motion (``motion.offset_deg`` +-
    ``motion.amplitude_deg``); the scenario's sensors are projected onto the
    library's wall; the mode count is ``pod.n_modes`` (the grid filter grows as
    ``filter.grid_points`` to the power of it); the filter is ``filter.kind`` (``"grid"``, ``"moving_grid"``,
    ``"particle"``, ``"ekf"`` or ``"ukf"``: the fitted taps are quadratic).

    Parameters
    ----------
    sc : Scenario
        The robot's settings; ``library.file`` names ``lib``.
    lib : SnapshotSet
        The viscous library (``attrs["no_slip"]``), with pressure ``p`` and
        wall pressure ``probe_p`` [Pa].
    progress : callable, optional
        Unused (the mapping of an interpolated grid trains in seconds); kept
        for the signature of :func:`lateralline.build_model`.

    Returns
    -------
    OfflineModel

    Raises
    ------
    ConfigError
        If the library has no pressure, or does not cover the motion's angles
        around its speed, or the filter needs an affine measurement.
    """
    if lib.p is None or lib.probe_p is None or lib.probe_z is None:
        raise ConfigError(
            f"library.file = {sc.library.file!r}: a viscous library needs the pressure field and the wall pressure "
            "(import an OpenFOAM case with its wall patch: lateralline import CASE --patch NAME)"
        )
    if sc.filter.kind in ("kalman",):
        raise ConfigError(f"filter.kind = {sc.filter.kind!r} needs an affine measurement; the taps fitted to CFD data are quadratic: "
                          "use 'grid', 'moving_grid', 'particle', 'ekf' or 'ukf'")
    sc = resolve_scenario(sc)
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    if not lib.is_structured:
        lib = on_field_grid(lib, build_grid(sc), body)
    m = sc.motion
    need = (m.offset_deg - abs(m.amplitude_deg), m.offset_deg + abs(m.amplitude_deg))
    return build_cfd_model(sc, lib, body, layout.z, np.arange(lib.n_snapshots), m.speed_m_s, need,
                           filter_kind=sc.filter.kind, n_modes=sc.pod.n_modes, library_file=sc.library.file)
