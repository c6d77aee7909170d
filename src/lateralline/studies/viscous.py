"""Beyond the thesis: the estimator against viscous truth (the model gap, and an estimator trained on CFD).

Three ways of running the chapter-4 rotation and the chapter-5 closed loop,
each over several noise seeds:

``potential / potential``
    the thesis' estimator (potential-flow library, defaults) on the
    closed-form truth: today's numbers;
``potential / viscous``
    the same estimator fed the wall pressure of the viscous library
    (:class:`~lateralline.flow.ViscousTruth`, study A: the model gap);
``CFD / viscous``
    an estimator trained on the viscous library itself with cases held out
    (:func:`~lateralline.studies.viscous_model.build_cfd_model`, study B).

Ē is against the truth's own field (viscous or potential) on the same grid;
α and Q errors are RMS over ``t >= 1 s``; the closed loop reports the largest
``|α - α_des|`` after ``control.settle_after_s`` and whether it stays within
``control.tolerance_deg``, and a second loop from 0 to a non-zero set point
the mean offset it settles at (a biased α estimate shows there, not at the
symmetric foil's α = 0).  :func:`run_viscous_study` also measures the
truth's interpolation error by leaving cases out and cross-validates the
CFD-trained estimator over folds (angles held out, a speed held out, a speed
between library nodes).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from ..bodies import make_body
from ..errors import ConfigError
from ..flow import TrueFlow, leave_out_errors
from ..io.viscous import library_path
from ..offline import build_layout, build_model, resolve_scenario, with_layout
from ..scenario import Scenario
from .closed_loop import build_control, simulate_closed_loop
from .estimation import rotation_of, simulate_estimation
from .truth import make_truth, truth_library, viscous_truth
from .viscous_model import build_cfd_model, held_out

__all__ = ["GapRun", "ViscousStudy", "run_viscous_study", "leave_out_table", "GAP_ROWS", "VISCOUS_BODIES", "VARIANTS", "shipped_viscous_bodies"]

#: Built-in scenario -> its shipped viscous library (``truth.file``).
VISCOUS_BODIES = {"joukowski": "library:joukowski_viscous", "naca0012": "library:naca0012_viscous"}

#: Variants of the CFD-trained estimator: label -> (held out (|alpha| [deg], Q [m/s]), test speed [m/s] or None for the
#: scenario's, options of build_cfd_model).
VARIANTS = {
    "CFD-trained, POD linear taps, Kalman filter": (((4.0,), ()), None, {"taps": "pod", "filter_kind": "kalman", "n_modes": 2}),
    "CFD-trained, POD linear taps, 3 modes, Kalman filter": (((4.0,), ()), None, {"taps": "pod", "filter_kind": "kalman", "n_modes": 3}),
    "CFD-trained, affine taps, Kalman filter": (((4.0,), ()), None, {"taps": "affine", "filter_kind": "kalman", "n_modes": 2}),
    "CFD-trained, quadratic taps, 3 modes, moving grid": (((4.0,), ()), None, {"taps": "quadratic", "filter_kind": "moving_grid", "n_modes": 3}),
    "CFD-trained, POD linear taps, Kalman filter (Q = 0.35 m/s held out), Q = 0.35 m/s":
        (((), (0.35,)), 0.35, {"taps": "pod", "filter_kind": "kalman", "n_modes": 2}),
    "CFD-trained, quadratic taps (Q = 0.35 m/s held out), Q = 0.35 m/s": (((), (0.35,)), 0.35, {}),
}

#: The rows of the gap table, in order.
GAP_ROWS = ("potential-trained, potential truth", "potential-trained, viscous truth", "CFD-trained (held out), viscous truth")


@dataclass(frozen=True)
class GapRun:
    """One estimation run and one closed-loop run of one estimator on one truth with one seed.

    Parameters
    ----------
    row : str
        Which estimator on which truth (a :data:`GAP_ROWS` entry or a cross-validation fold).
    seed : int
        Seed of the sensor noise.
    speed : float
        Free-stream speed of both runs [m/s].
    median_ebar : float
        Median Ē over t >= 1 s [%].
    alpha_rmse_deg : float
        RMS alpha error over t >= 1 s [deg].
    speed_rmse : float
        RMS speed error over t >= 1 s [m/s].
    closed_max_deg : float or None
        Largest ``|alpha - alpha_des|`` after ``control.settle_after_s`` [deg] (None: no closed loop run).
    settled : bool or None
        ``closed_max_deg <= control.tolerance_deg``.
    n_modes : int
        Coefficients estimated.
    ebar_floor : float
        Median Ē of the truth's own projection on the modes over t >= 1 s
        (the best the model can do) [%].
    setpoint_bias_deg : float or None
        Closed loop from 0 to a non-zero set point: mean of ``alpha - alpha_des``
        after ``control.settle_after_s`` [deg] (None: not run).
    """

    row: str
    seed: int
    speed: float
    median_ebar: float
    alpha_rmse_deg: float
    speed_rmse: float
    closed_max_deg: float | None
    settled: bool | None
    n_modes: int
    ebar_floor: float = float("nan")
    setpoint_bias_deg: float | None = None


@dataclass(frozen=True, eq=False)
class ViscousStudy:
    """The gap table, the cross-validation of the CFD-trained estimator and the truth's leave-out errors.

    Parameters
    ----------
    scenario : Scenario
        The robot and its settings.
    runs : list of GapRun
        Every run, gap rows and folds.
    leave_out : list of dict
        Interpolation error of the truth at held-out cases (:func:`leave_out_table`).
    series : dict
        For the figure, seed 0: per gap row ``times``, ``alpha_true``,
        ``alpha_est`` [s, rad] of the rotation and ``loop_times``,
        ``loop_alpha`` [s, rad] of the closed loop.
    settings : dict
        Seeds, durations, library file, dropped cases, folds, mode counts.
    """

    scenario: Scenario
    runs: list
    leave_out: list
    series: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def rows(self):
        """Row labels in order of first appearance."""
        return list(dict.fromkeys(r.row for r in self.runs))

    def table(self):
        """Per row: median over seeds and (min, max) of each column.

        Returns
        -------
        list of dict
            ``row``, ``speed``, ``seeds``, ``n_modes`` and for each of
            ``median_ebar``, ``alpha_rmse_deg``, ``speed_rmse``,
            ``closed_max_deg``, ``ebar_floor``, ``setpoint_bias_deg`` a ``(median, min, max)`` tuple (None if not
            run); ``settled`` the number of seeds that settled.
        """
        out = []
        for row in self.rows():
            rs = [r for r in self.runs if r.row == row]
            entry = {"row": row, "speed": rs[0].speed, "seeds": [r.seed for r in rs], "n_modes": rs[0].n_modes}
            for key in ("median_ebar", "alpha_rmse_deg", "speed_rmse", "closed_max_deg", "ebar_floor", "setpoint_bias_deg"):
                vals = np.array([getattr(r, key) for r in rs if getattr(r, key) is not None], dtype=float)
                entry[key] = (float(np.median(vals)), float(vals.min()), float(vals.max())) if vals.size else None
            settled = [r.settled for r in rs if r.settled is not None]
            entry["settled"] = int(sum(settled)) if settled else None
            out.append(entry)
        return out

    def summary(self):
        """JSON-ready dict: the table, every run, the leave-out errors and the settings."""
        return {"scenario": self.scenario.name, "table": self.table(), "runs": [r.__dict__ for r in self.runs],
                "leave_out": self.leave_out, "settings": self.settings}


def shipped_viscous_bodies():
    """The built-in scenarios whose viscous library is installed with this version, with its ``truth.file``.

    Returns
    -------
    dict
        A sub-dict of :data:`VISCOUS_BODIES`.
    """
    out = {}
    for body, name in VISCOUS_BODIES.items():
        try:
            library_path(name)
        except ConfigError:
            continue
        out[body] = name
    return out


def leave_out_table(lib, body=None, circulation=0.0):
    """The truth's interpolation error at each case it can rebuild from the others, with and without the potential reference.

    Groups held out: each angle with its mirror image (all speeds kept),
    and each whole speed.

    Parameters
    ----------
    lib : SnapshotSet
        The converged cases.
    body : Body, optional
        The robot; with it the errors with the potential-flow reference too.
    circulation : float
        [m^2/s] for a body without a trailing edge.

    Returns
    -------
    list of dict
        :func:`~lateralline.flow.leave_out_errors` rows with ``held_out``
        (``"alpha pair"`` or ``"speed"``) and ``reference`` (``"none"`` or
        ``"potential"``); cases the rest does not cover are left out.
    """
    q, a = lib.speed, np.degrees(lib.alpha)
    pairs = [list(np.flatnonzero((np.abs(q - q[i]) < 1e-6) & (np.abs(np.abs(a) - abs(a[i])) < 1e-6))) for i in range(q.size) if a[i] >= -1e-9]
    speeds = [list(np.flatnonzero(np.abs(q - s) < 1e-6)) for s in np.unique(q)]
    refs = {"none": None}
    if body is not None:
        refs["potential"] = TrueFlow(body, lib.points(), body.angles_from_coordinates(lib.probe_z), circulation)
    out = []
    for name, ref in refs.items():
        for kind, groups in (("alpha pair", pairs), ("speed", speeds)):
            for r in leave_out_errors(lib, groups, reference=ref):
                if r["skipped"] is None:
                    out.append({**r, "held_out": kind, "reference": name})
    return out


def _model_name(held, speed, options):
    """``"alpha = +-4 deg held out, for Q = 0.3 m/s (taps=pod)"``: how a CFD-trained model was made."""
    alphas, speeds = held
    parts = [f"α = ±{', ±'.join(f'{a:g}' for a in alphas)}° held out"] if alphas else []
    parts += [f"Q = {', '.join(f'{q:g}' for q in speeds)} m/s held out"] if speeds else []
    extra = f" ({', '.join(f'{k}={v}' for k, v in options)})" if options else ""
    return f"{'; '.join(parts) or 'all cases'}, for Q = {speed:g} m/s{extra}"


def _errors(run, speed, t_min=1.0):
    sel = run.times >= t_min - 1e-12
    return (run.median_ebar(t_min), float(np.degrees(run.alpha_rmse(t_min))),
            float(np.sqrt(np.mean((run.speed_est[sel] - speed) ** 2))))


def _one(label, model, truth, sc, speed, seed, duration, loop_duration, series=None, setpoint=None):
    m = sc.motion
    run = simulate_estimation(model, rotation_of(sc), speed=speed, duration=duration, sample_rate=m.sample_rate_hz,
                              rng=np.random.default_rng(seed), truth=truth, field_times=())
    ebar, a_rmse, q_rmse = _errors(run, speed)
    closed, settled = None, None
    if loop_duration > 0:
        c = sc.control
        dynamics, controller, _ = build_control(sc)
        loop = simulate_closed_loop(model, dynamics, controller, speed=speed, alpha0=np.radians(c.alpha0_deg),
                                    alpha_desired=np.radians(c.alpha_desired_deg), duration=loop_duration,
                                    rng=np.random.default_rng(seed), truth=truth)
        worst = loop.max_abs_error_after(c.settle_after_s)
        closed = None if worst is None else float(np.degrees(worst))
        settled = None if closed is None else bool(closed <= c.tolerance_deg)
        if series is not None:
            series[label] = {"times": run.times, "alpha_true": run.alpha_true, "alpha_est": run.alpha_est,
                             "loop_times": loop.times, "loop_alpha": loop.alpha_true}
    bias = None
    if setpoint is not None and loop_duration > 0:
        c = sc.control
        dynamics, controller, _ = build_control(sc)
        loop = simulate_closed_loop(model, dynamics, controller, speed=speed, alpha0=0.0, alpha_desired=np.radians(setpoint),
                                    duration=loop_duration, rng=np.random.default_rng(seed), truth=truth)
        late = loop.times >= c.settle_after_s - 1e-12
        bias = float(np.degrees(np.mean(loop.alpha_true[late]) - np.radians(setpoint)))
    floor = float(np.median(run.ebar_projection[run.times >= 1.0 - 1e-12]))
    return GapRun(label, int(seed), float(speed), float(ebar), a_rmse, q_rmse, closed, settled, model.n_modes, floor, bias)


def run_viscous_study(sc: Scenario, seeds=range(10), *, quick=False, folds=True, variants=False, setpoint_deg=4.0,
                      progress=None) -> ViscousStudy:
    """The gap table and the cross-validation for one robot whose ``truth.file`` is a viscous library.

    Parameters
    ----------
    sc : Scenario
        Resolved or not; ``truth.file`` names the library, the rest are the
        thesis' defaults (or yours): motion, control, noise, filter.
    seeds : iterable of int
        Noise seeds of every row.
    quick : bool
        Shorter runs (5 s rotation, 10 s loop) and no cross-validation folds.
    folds : bool
        Also run the cross-validation folds of the CFD-trained estimator.
    variants : bool
        Also run the CFD-trained estimator's variants (:data:`VARIANTS`: other tap models, filters, mode counts).
    setpoint_deg : float or None
        A second closed loop, from 0 to this set point [deg], measures the
        bias of regulating to a non-zero angle (None, or ``quick``: not run).
    progress : callable, optional
        ``progress(k, n)`` after each run.

    Returns
    -------
    ViscousStudy

    Raises
    ------
    ConfigError
        If ``truth.file`` is empty or the library does not cover the runs.

    Examples
    --------
    >>> import lateralline as ll
    >>> sc = ll.load_scenario("joukowski", ["truth.file='library:joukowski_viscous'"])   # the shipped RANS library
    >>> study = ll.run_viscous_study(sc, seeds=[0], quick=True)
    >>> print(sorted(study.summary())[:4])
    ['leave_out', 'runs', 'scenario', 'settings']
    """
    if not sc.truth.file:
        raise ConfigError("the viscous study needs truth.file (a viscous library, e.g. 'library:joukowski_viscous')")
    seeds = [int(s) for s in seeds]
    m, c = sc.motion, sc.control
    speed = m.speed_m_s
    setpoint = None if quick else setpoint_deg
    extra = [] if setpoint is None else [0.0, setpoint]
    lo = min(m.offset_deg - abs(m.amplitude_deg), c.alpha0_deg, c.alpha_desired_deg, *extra)
    hi = max(m.offset_deg + abs(m.amplitude_deg), c.alpha0_deg, c.alpha_desired_deg, *extra)
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    lib = truth_library(sc, [(speed, lo, hi, "the motion and the closed loop")], layout=layout)
    duration = min(m.duration_s, 5.0) if quick else m.duration_s
    loop_duration = min(c.duration_s, 10.0) if quick else c.duration_s
    model = build_model(sc)
    truth_v = viscous_truth(sc, lib, body, layout.z, points=model.snapshots.points())
    jobs = [(GAP_ROWS[0], "potential", None, speed), (GAP_ROWS[1], "potential", truth_v, speed),
            (GAP_ROWS[2], ((4.0,), ()), None, speed)]
    fold_defs = {}
    if folds and not quick:
        covered = [q for q in np.unique(lib.speed) if truth_v.coverage_error(q, np.radians(lo), np.radians(hi)) is None]
        inner = [q for q in covered if covered[0] < q < covered[-1]]
        if inner:
            q_out = float(inner[len(inner) // 2])
            fold_defs[f"CFD-trained (Q = {q_out:g} m/s held out), Q = {q_out:g} m/s"] = (((), (q_out,)), q_out)
            fold_defs[f"potential-trained, viscous truth, Q = {q_out:g} m/s"] = ("potential", q_out)
        between = 0.5 * (covered[0] + covered[1]) if len(covered) > 1 else None
        if between is not None:
            fold_defs[f"CFD-trained (all cases), Q = {between:.3g} m/s (between nodes)"] = (((), ()), between)
        fold_defs[f"CFD-trained (all cases, in-sample), Q = {speed:g} m/s"] = (((), ()), speed)
    if variants:
        for label, (held, q, options) in VARIANTS.items():
            fold_defs[label] = ((*held, options), speed if q is None else q)
    for label, (how, q) in fold_defs.items():
        jobs.append((label, how, None, q))
    runs, series, cfd_models = [], {}, {}
    n_jobs = len(jobs) * len(seeds)
    for label, how, truth, q in jobs:
        sc_q = sc if q == speed else replace(sc, motion=replace(sc.motion, speed_m_s=float(q)))  # the noise is a fraction of rho Q^2 / 2
        if how == "potential":
            est = model if q == speed else with_layout(model, model.layout, resolve_scenario(sc_q))
            if label == GAP_ROWS[0]:
                truth = make_truth(model)
            elif truth is None:
                truth = viscous_truth(sc, lib, body, layout.z, points=model.snapshots.points())
        else:
            options = dict(how[2]) if len(how) > 2 else {}
            key = (how[:2], q, tuple(sorted(options.items())))
            if key not in cfd_models:
                cfd_models[key] = build_cfd_model(sc_q, lib, body, layout.z, held_out(lib, *how[:2]), q, (lo, hi), **options)
            est = cfd_models[key]
            truth = viscous_truth(sc, lib, body, layout.z, points=est.snapshots.points())
        for seed in seeds:
            want = series if (seed == seeds[0] and label in GAP_ROWS) else None
            runs.append(_one(label, est, truth, sc_q, q, seed, duration, loop_duration, want, setpoint))
            if progress is not None:
                progress(len(runs), n_jobs)
    circ = 0.0 if body.kutta else float(sc.body.circulation_m2_s)
    settings = {"seeds": seeds, "duration_s": duration, "loop_duration_s": loop_duration, "truth_file": sc.truth.file,
                "reference": sc.truth.reference, "cases": list(lib.attrs.get("cases", [])),
                "dropped_cases": list(lib.attrs.get("dropped_cases", [])), "speed": speed, "alpha_range_deg": [lo, hi],
                "cfd_models": {_model_name(*k): {"n_modes": v.n_modes, "training_snapshots": v.snapshots.n_snapshots,
                                                          "speed_range": [v.scenario.library.speed_min_m_s, v.scenario.library.speed_max_m_s],
                                                          "alpha_range_deg": [v.scenario.library.alpha_min_deg, v.scenario.library.alpha_max_deg],
                                                          "energy": v.pod.energy_fraction_[:4].tolist()}
                               for k, v in cfd_models.items()}}
    return ViscousStudy(scenario=model.scenario, runs=runs, leave_out=leave_out_table(lib, body, circ), series=series, settings=settings)
