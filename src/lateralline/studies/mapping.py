"""Studies built on the estimation pipeline: the mapping comparison (section 3.2) and closed-loop control (ch. 5).

Like :mod:`lateralline.pipeline`, each ``run_*`` function takes a
:class:`~lateralline.scenario.Scenario` and returns a frozen result object
that the CLI writes and :mod:`lateralline.plotting` draws.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .closed_loop import ClosedLoopRun, simulate_closed_loop
from .control import PIDController, RotationDynamics, check_stability
from .errors import ConfigError
from .mapping import rmse_report
from .pipeline import build_grid, build_mapping, build_offline, build_parameter_posterior, build_reduced_model
from .scenario import Scenario
from .snapshots import generate_library

__all__ = ["MappingComparison", "run_mapping_study", "ControlStudy", "build_control", "run_control_study"]


@dataclass(frozen=True, eq=False)
class MappingComparison:
    """Accuracy of the coefficient -> (alpha, Q) mappings (README table of section 3.2).

    Parameters
    ----------
    formulation : str
        POD formulation of the inputs.
    n_modes : int
        Number of coefficients O fed to the mappings.
    hidden : numpy.ndarray of int, shape (H,)
        Hidden-layer sizes compared.
    errors : dict
        ``errors[name][split]`` is a dict of RMS errors ``alpha_deg`` [deg]
        and ``speed_m_s`` [m/s]; names ``"mlp-<H>"`` and ``"interpolation"``,
        splits ``train``, ``validation``, ``test`` (library samples held out
        by the network's split) and ``off_library`` (random flow conditions
        between the library's nodes, new to every mapping).
    epochs : dict
        Levenberg-Marquardt epochs of each network.
    n_off_library : int
        Number of off-library test conditions.
    pod : POD
        The fitted model whose coefficients are mapped.
    mapping : object
        The scenario's own mapping (``mapping.kind``, ``mapping.hidden``), fitted.
    """

    formulation: str
    n_modes: int
    hidden: np.ndarray
    errors: dict
    epochs: dict
    n_off_library: int
    pod: object = None
    mapping: object = None


def off_library_set(sc: Scenario, pod, body, layout, n, rng):
    """Random flow conditions inside the library's box and their true POD coefficients.

    Parameters
    ----------
    sc : Scenario
    pod : POD
    body : ConformalBody
    layout : SensorLayout
    n : int
        Number of conditions.
    rng : numpy.random.Generator

    Returns
    -------
    coefficients : numpy.ndarray, shape (n, O)
        Projection of the closed-form field on the first ``pod.n_modes`` modes.
    alpha : numpy.ndarray, shape (n,)
        [rad]
    speed : numpy.ndarray, shape (n,)
        [m/s]
    """
    lib = sc.library
    q = rng.uniform(lib.speed_min_m_s, lib.speed_max_m_s, n)
    a = np.radians(rng.uniform(lib.alpha_min_deg, lib.alpha_max_deg, n))
    circ = sc.body.circulation_m2_s if not body.kutta else 0.0
    snaps = generate_library(body, build_grid(sc), q, a, layout.theta, circulation=circ)
    return pod.transform(pod.field_vectors(snaps.u, snaps.v), sc.pod.n_modes), a, q


def run_mapping_study(sc: Scenario, progress=None) -> MappingComparison:
    """Train networks of each size in ``mapping.compare_hidden`` and the interpolation baseline.

    Parameters
    ----------
    sc : Scenario
        Uses the body, library, POD and ``mapping`` sections.
    progress : callable, optional
        ``progress(k, n)`` after each mapping trained.

    Returns
    -------
    MappingComparison
    """
    body, layout, snaps, pod = build_reduced_model(sc)
    c_off, a_off, q_off = off_library_set(sc, pod, body, layout, sc.mapping.test_points, np.random.default_rng(sc.mapping.seed + 1))
    errors, epochs, trained = {}, {}, {}
    sizes = list(sc.mapping.compare_hidden)
    for k, h in enumerate(sizes):
        m = trained[h] = build_mapping(sc, pod, snaps, hidden=h, kind="mlp")
        errors[f"mlp-{h}"] = {**m.errors_, "off_library": rmse_report(*m.predict(c_off), a_off, q_off)}
        epochs[f"mlp-{h}"] = int(m.epochs_)
        if progress is not None:
            progress(k + 1, len(sizes) + 1)
    interp = build_mapping(sc, pod, snaps, kind="interpolation")
    c_lib = pod.coefficients_[:, : sc.pod.n_modes]
    split = m.split_  # the same held-out library samples as the networks (the spline passes through them)
    errors["interpolation"] = {
        name: rmse_report(*interp.predict(c_lib[idx]), snaps.alpha[idx], snaps.speed[idx]) for name, idx in split.items() if idx.size
    }
    errors["interpolation"]["off_library"] = rmse_report(*interp.predict(c_off), a_off, q_off)
    if progress is not None:
        progress(len(sizes) + 1, len(sizes) + 1)
    if sc.mapping.kind == "interpolation":
        own = interp
    else:
        own = trained.get(sc.mapping.hidden) or build_mapping(sc, pod, snaps)
    return MappingComparison(
        formulation=pod.formulation, n_modes=sc.pod.n_modes, hidden=np.array(sizes), errors=errors, epochs=epochs,
        n_off_library=int(sc.mapping.test_points), pod=pod, mapping=own,
    )


@dataclass(frozen=True, eq=False)
class ControlStudy:
    """A closed-loop regulation run and the objects it used.

    Parameters
    ----------
    scenario : Scenario
    run : ClosedLoopRun
    dynamics : RotationDynamics
    controller : PIDController
    pole_radius : float
        Largest closed-loop pole magnitude with perfect feedback.
    pod : POD
    body : ConformalBody
    layout : SensorLayout
    mapping : object
    """

    scenario: Scenario
    run: ClosedLoopRun
    dynamics: RotationDynamics
    controller: PIDController
    pole_radius: float
    pod: object
    body: object
    layout: object
    mapping: object


def build_control(sc: Scenario):
    """Plant and controller of the scenario, checked for closed-loop stability.

    Parameters
    ----------
    sc : Scenario
        Uses the ``control`` section, ``motion.sample_rate_hz`` [Hz] and
        ``motion.speed_m_s`` [m/s].

    Returns
    -------
    dynamics : RotationDynamics
    controller : PIDController
    pole_radius : float
        Largest pole magnitude of the sampled loop (below 1).

    Raises
    ------
    ConfigError
        For a non-positive inertia or sample rate, or gains that make the
        sampled loop unstable.
    """
    c = sc.control
    if not sc.motion.sample_rate_hz > 0:
        raise ConfigError(f"motion.sample_rate_hz must be positive, got {sc.motion.sample_rate_hz!r}")
    dynamics = RotationDynamics(c.inertia_kg_m2, c.moment_coeff, c.damping)
    limit = c.torque_limit_n_m if c.torque_limit_n_m > 0 else np.inf
    controller = PIDController(c.kp, c.ki, c.kd, dt=1.0 / sc.motion.sample_rate_hz, torque_limit=limit)
    return dynamics, controller, check_stability(dynamics, controller, sc.motion.speed_m_s)


def run_control_study(sc: Scenario, progress=None) -> ControlStudy:
    """Offline stage, then the closed loop of Fig. 5.1 from ``control.alpha0_deg``.

    Parameters
    ----------
    sc : Scenario
        All settings (``control`` for the loop, ``motion.speed_m_s`` and
        ``motion.sample_rate_hz`` for the flow and the sampling, ``run.seed``
        for the sensor noise).
    progress : callable, optional
        ``progress(k, n)`` after each sample.

    Returns
    -------
    ControlStudy

    Raises
    ------
    ConfigError
        For invalid settings, unstable gains, or angles outside the library.
    """
    c = sc.control
    lib = sc.library
    for name in ("alpha0_deg", "alpha_desired_deg"):
        v = getattr(c, name)
        if not lib.alpha_min_deg <= v <= lib.alpha_max_deg:
            raise ConfigError(
                f"control.{name} = {v:g} deg is outside the library range [{lib.alpha_min_deg:g}, {lib.alpha_max_deg:g}] deg"
            )
    q = sc.motion.speed_m_s
    if not lib.speed_min_m_s - 1e-12 <= q <= lib.speed_max_m_s + 1e-12:
        raise ConfigError(f"motion.speed_m_s = {q} m/s is outside the library range [{lib.speed_min_m_s}, {lib.speed_max_m_s}] m/s")
    dynamics, controller, radius = build_control(sc)
    off = build_offline(sc)
    params = build_parameter_posterior(sc, off.filter, off.mapping)
    run = simulate_closed_loop(
        off.body, off.layout, off.noise, off.filter, off.mapping, params, dynamics, controller, speed=q,
        alpha0=np.radians(c.alpha0_deg), alpha_desired=np.radians(c.alpha_desired_deg), duration=c.duration_s,
        rng=np.random.default_rng(sc.run.seed), circulation=sc.body.circulation_m2_s if not off.body.kutta else 0.0,
        density=sc.fluid.density_kg_m3, progress=progress,
    )
    return ControlStudy(
        scenario=sc, run=run, dynamics=dynamics, controller=controller, pole_radius=radius, pod=off.pod, body=off.body,
        layout=off.layout, mapping=off.mapping,
    )
