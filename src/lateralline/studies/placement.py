"""The sensor-placement study: index maps, optimiser, and proof by estimation (thesis sec. 3.3).

:func:`run_placement_study` builds the offline stage once, sweeps the
symmetric four-sensor placements at the nominal point and averaged over the
library's flow conditions (the operating envelope), places ``n_sensors``
freely with :func:`~lateralline.placement.optimise_placement`, and
runs the chapter-4 estimation study (several seeds, the scenario's noise) for
candidate placements: the best and the worst by every index, the scenario's
own layout and a few random ones.  An index is only useful if better-scored
placements estimate better: :func:`rank_correlations` says whether they do.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..bodies import Body
from ..errors import ConfigError
from ..flow import SnapshotSet, TrueFlow
from ..offline import build_noise, build_reduced_model, circulation_of, resolve_scenario, with_layout
from ..placement import COSTS, optimise_placement, placement_costs, surface_sensitivity, sweep_symmetric
from ..pod import POD
from ..scenario import Scenario
from ..sensors import SensorLayout
from .estimation import rotation_of, run_estimation_study, simulate_estimation
from .thesis import FIG_3_4_OPTIMA_DEG

__all__ = [
    "SCORINGS", "Candidate", "MonteCarloTable", "PlacementStudy", "nominal_coefficients", "placement_sensitivities",
    "candidate_indices", "run_monte_carlo", "rank_correlations", "run_placement_study",
]


@dataclass(frozen=True, eq=False)
class Candidate:
    """A placement evaluated by every index.

    Parameters
    ----------
    label : str
        Why it is a candidate (e.g. ``"best nominal:I1"``); labels of equal
        placements are joined with ``" & "``.
    angles_deg : numpy.ndarray, shape (N,)
        Sensor polar angles, ascending [deg].
    indices : dict of str to float
        ``"nominal:I1"`` ... ``"envelope:log_trace_inv"``: every cost, lower is better.
    """

    label: str
    angles_deg: np.ndarray
    indices: dict


@dataclass(frozen=True, eq=False)
class MonteCarloTable:
    """Estimation errors of each candidate over several seeds.

    Parameters
    ----------
    labels : list of str, length C
    seeds : numpy.ndarray of int, shape (S,)
    ebar : numpy.ndarray, shape (C, S)
        Median Ē over ``t >= 1 s`` of each run [%].
    alpha_rmse_deg : numpy.ndarray, shape (C, S)
        RMS error over ``t >= 1 s`` of the angle of attack mapped from the
        MAP coefficients (:meth:`EstimationRun.alpha_rmse`) [deg].
    """

    labels: list
    seeds: np.ndarray
    ebar: np.ndarray
    alpha_rmse_deg: np.ndarray


@dataclass(frozen=True, eq=False)
class PlacementStudy:
    """Everything :func:`run_placement_study` computed.

    Parameters
    ----------
    scenario : Scenario
    body : Body
    pod : POD
    snapshots : SnapshotSet
    coefficients : numpy.ndarray, shape (O,)
        Nominal POD coefficients: the projection of the flow at the nominal point.
    epsilon : numpy.ndarray, shape (O,)
        Perturbation of each coefficient.
    sweeps : dict of str to PlacementSweep
        ``"nominal"``, ``"envelope_W"`` (Gramians averaged over the library's
        flow conditions) and ``"envelope_mean"`` (costs averaged over them).
    optima : dict of str to PlacementOptimum
        Free placement of ``placement.n_sensors`` by ``placement.criterion``,
        ``"nominal"`` and ``"envelope_mean"``; empty when there are no more
        sensors than modes (N - 1 independent differences cannot observe O
        coefficients: every Gramian is singular).
    candidates : list of Candidate
    monte_carlo : MonteCarloTable or None
        None when ``placement.mc_seeds = 0``.
    correlations : dict
        :func:`rank_correlations` of every index (empty without Monte Carlo).
    """

    scenario: Scenario
    body: Body
    pod: POD
    snapshots: SnapshotSet
    coefficients: np.ndarray
    epsilon: np.ndarray
    sweeps: dict
    optima: dict
    candidates: list
    monte_carlo: MonteCarloTable | None
    correlations: dict

    def summary(self):
        """The study as a JSON-ready dict (what ``lateralline place-sensors --json`` prints).

        Returns
        -------
        dict
            Best angles per index, optimiser, candidates, Monte Carlo table and
            rank correlations; non-finite numbers become ``"inf"``/``"-inf"``
            strings or null (NaN).
        """
        study = self
        sc, p = study.scenario, study.scenario.placement

        def extreme(e):
            return None if e is None else {"gamma_deg": [e[0], e[1]], "value": _json_number(e[2])}

        out = {
            "scenario": sc.name,
            "formulation": sc.pod.formulation,
            "n_modes": sc.pod.n_modes,
            "nominal": {"speed_m_s": p.nominal_speed_m_s, "alpha_deg": p.nominal_alpha_deg,
                        "coefficients": study.coefficients.tolist(), "epsilon": study.epsilon.tolist()},
            "min_separation_deg": p.min_separation_deg,
            "gamma_range_deg": [p.gamma_min_deg, p.gamma_max_deg, p.angle_step_deg],
            "weights": list(p.weights),
            "thesis_best_gamma_deg": {k: list(v) for k, v in FIG_3_4_OPTIMA_DEG.items()},
            "best": {n: {k: extreme(v) for k, v in s.best.items()} for n, s in study.sweeps.items()},
            "worst": {n: {k: extreme(v) for k, v in s.worst.items()} for n, s in study.sweeps.items()},
            "sweep_seconds": {n: s.seconds for n, s in study.sweeps.items()},
            "n_placements": int(study.sweeps["nominal"].feasible.sum()),
            "optimiser": {n: {"angles_deg": o.angles_deg.tolist(), "criterion": p.criterion, "cost": o.cost,
                              "method": o.method, "evaluations": o.evaluations} for n, o in study.optima.items()},
            "candidates": [{"label": c.label, "angles_deg": c.angles_deg.tolist(),
                            "indices": {k: _json_number(v) for k, v in c.indices.items()}} for c in study.candidates],
        }
        mc = study.monte_carlo
        if mc is not None:
            out["monte_carlo"] = {
                "seeds": mc.seeds.tolist(),
                "rows": [
                    {"label": lab, "angles_deg": c.angles_deg.tolist(),
                     "ebar_mean_percent": float(e.mean()), "ebar_std_percent": float(e.std(ddof=1)) if e.size > 1 else 0.0,
                     "ebar_min_percent": float(e.min()), "ebar_max_percent": float(e.max()),
                     "alpha_rmse_mean_deg": _json_number(a.mean()),
                     "alpha_rmse_std_deg": _json_number(a.std(ddof=1) if a.size > 1 else 0.0)}
                    for lab, c, e, a in zip(mc.labels, study.candidates, mc.ebar, mc.alpha_rmse_deg)
                ],
            }
            out["rank_correlation"] = {k: {kk: _json_number(vv) for kk, vv in v.items()} for k, v in study.correlations.items()}
        return out


def nominal_coefficients(sc: Scenario, body: Body, snapshots: SnapshotSet, pod: POD):
    """POD coefficients of the closed-form flow at the nominal point.

    Parameters
    ----------
    sc : Scenario
        Uses ``placement.nominal_speed_m_s`` [m/s], ``nominal_alpha_deg``
        [deg] and ``pod.n_modes``.
    body : Body
    snapshots : SnapshotSet
        Supplies the fluid points of the projection.
    pod : POD

    Returns
    -------
    numpy.ndarray, shape (O,)
    """
    p = sc.placement
    flow = TrueFlow(body, snapshots.points(), np.zeros(0), circulation_of(sc, body))
    u, v = flow.field(p.nominal_speed_m_s, np.radians(p.nominal_alpha_deg))
    return pod.transform(pod.field_vectors(u, v), sc.pod.n_modes)


def placement_sensitivities(sc: Scenario, pod: POD, coefficients, theta_deg):
    """Nominal and envelope :class:`SurfaceSensitivity` on a set of angles.

    Parameters
    ----------
    sc : Scenario
        ``placement.epsilon_fraction`` of each coefficient's library range
        sets ``eps``; ``placement.envelope_stride`` thins the envelope; the
        noise is the filter's (:func:`~lateralline.offline.build_noise`).
    pod : POD
    coefficients : numpy.ndarray, shape (O,)
        Nominal coefficients.
    theta_deg : array_like, shape (A,)
        Candidate polar angles [deg].

    Returns
    -------
    dict of str to SurfaceSensitivity
        ``"nominal"`` (one operating point) and ``"envelope"`` (the library's
        coefficients, every ``envelope_stride``-th).
    """
    o = sc.pod.n_modes
    library = pod.coefficients_[:, :o]
    eps = sc.placement.epsilon_fraction * np.ptp(library, axis=0)
    sigma = float(build_noise(sc, 1).sigma[0])
    rho = sc.fluid.density_kg_m3
    return {
        "nominal": surface_sensitivity(pod, theta_deg, coefficients, eps, sigma, rho),
        "envelope": surface_sensitivity(pod, theta_deg, library[:: sc.placement.envelope_stride], eps, sigma, rho),
    }


#: The three ways of scoring a placement: (name, operating points, how several points are combined).
SCORINGS = (("nominal", "nominal", "gramian"), ("envelope_W", "envelope", "gramian"), ("envelope_mean", "envelope", "cost"))


def candidate_indices(sc: Scenario, pod: POD, coefficients, angle_sets):
    """Every index of arbitrary placements (any N, asymmetric, off the sweep grid).

    Parameters
    ----------
    sc : Scenario
    pod : POD
    coefficients : numpy.ndarray, shape (O,)
        Nominal coefficients.
    angle_sets : list of array_like
        Polar angles of each placement [deg].

    Returns
    -------
    list of dict of str to float
        Per placement, ``"<scoring>:<cost>"`` for the scorings of
        :data:`SCORINGS` (nominal point; Gramian averaged over the envelope;
        cost averaged over the envelope).
    """
    grid = np.unique(np.mod(np.concatenate([np.ravel(a) for a in angle_sets]), 360.0))
    sens = placement_sensitivities(sc, pod, coefficients, grid)
    out = []
    for angles in angle_sets:
        row = {}
        for name, key, average in SCORINGS:
            idx = sens[key].index_of(np.asarray(angles, float))[None, :]
            costs = placement_costs(sens[key], idx, sc.placement.weights, average)
            row.update({f"{name}:{k}": float(v[0]) for k, v in costs.items()})
        out.append(row)
    return out


def run_monte_carlo(model, candidates, seeds, first_run=None, progress=None):
    """Estimation errors of candidate placements over seeds.

    Each run is :func:`~lateralline.studies.run_estimation_study` with
    ``sensors.angles_deg`` and ``run.seed`` replaced; the library, POD and
    mapping do not depend on the sensors (they are probes of a fixed ring),
    so they are built once and shared (:func:`~lateralline.offline.with_layout`).

    Parameters
    ----------
    model : OfflineModel
        The shared offline stage (with its body, library and POD); its
        scenario gives the motion, noise, filter and POD settings of every run.
    candidates : list of Candidate
        The placements.
    seeds : array_like of int, shape (S,)
        Noise seeds; every candidate sees the same seeds.
    first_run : EstimationRun, optional
        Already computed run of ``candidates[0]`` with ``seeds[0]``.
    progress : callable, optional
        Called as ``progress(k, n)`` after each of the n runs.

    Returns
    -------
    MonteCarloTable
    """
    seeds = np.asarray(seeds, int)
    sc = model.scenario
    rotation, m = rotation_of(sc), sc.motion
    ebar = np.empty((len(candidates), seeds.size))
    alpha = np.empty_like(ebar)
    total, k = ebar.size, 0
    for c, cand in enumerate(candidates):
        for s, seed in enumerate(seeds):
            if c == 0 and s == 0 and first_run is not None:
                run = first_run
            else:
                variant = with_layout(model, SensorLayout.from_angles(model.body, cand.angles_deg))
                run = simulate_estimation(variant, rotation, speed=m.speed_m_s, duration=m.duration_s,
                                          sample_rate=m.sample_rate_hz, rng=np.random.default_rng(int(seed)))
            ebar[c, s] = run.median_ebar(1.0)
            rmse = run.alpha_rmse(1.0)
            alpha[c, s] = np.degrees(rmse) if rmse is not None else np.nan
            k += 1
            if progress is not None:
                progress(k, total)
    return MonteCarloTable([c.label for c in candidates], seeds, ebar, alpha)


def rank_correlations(candidates, table: MonteCarloTable):
    """Spearman rank correlation between each index and the mean estimation errors.

    Parameters
    ----------
    candidates : list of Candidate
        In the order of the table's rows.
    table : MonteCarloTable

    Returns
    -------
    dict of str to dict
        Per index: ``n`` (candidates with a finite index), ``ebar_rho``,
        ``ebar_p``, ``alpha_rho``, ``alpha_p`` (NaN with fewer than 3
        candidates, ties only, or no alpha errors).  A positive rho means
        lower (better) index, lower error: the index is useful.
    """
    from scipy.stats import spearmanr

    errors = {"ebar": table.ebar.mean(axis=1), "alpha": table.alpha_rmse_deg.mean(axis=1)}
    out = {}
    for name in candidates[0].indices:
        x = np.array([c.indices[name] for c in candidates])
        row = {"n": int(np.isfinite(x).sum())}
        for key, err in errors.items():
            ok = np.isfinite(x) & np.isfinite(err)
            rho = p = float("nan")
            if ok.sum() >= 3 and np.ptp(x[ok]) > 0 and np.ptp(err[ok]) > 0:
                res = spearmanr(x[ok], err[ok])
                rho, p = float(res.statistic), float(res.pvalue)
            row[f"{key}_rho"], row[f"{key}_p"] = rho, p
        out[name] = row
    return out


def _grid(lo, hi, step):
    return lo + step * np.arange(int(np.floor((hi - lo) / step + 1e-9)) + 1)


def _candidates(sc, default_deg, sweeps, optima, rng):
    """(label, angles) of the scenario layout, best/worst by each index, optimiser results, random ones."""
    p = sc.placement
    items = [("scenario layout", np.asarray(default_deg, float))]
    for sname, sweep in sweeps.items():
        for key in sweep.maps:
            for tag, table in (("best", sweep.best), ("worst", sweep.worst)):
                if table[key] is not None:
                    g1, g2, _ = table[key]
                    items.append((f"{tag} {sname}:{key}", np.array([g1, g2, 360.0 - g2, 360.0 - g1])))
    for sname, opt in optima.items():
        items.append((f"optimiser {sname}:{p.criterion} (N={p.n_sensors})", opt.angles_deg))
    sweep = sweeps["nominal"]
    ii, jj = np.nonzero(np.triu(sweep.feasible, 1))
    for k, pick in enumerate(rng.choice(ii.size, size=min(p.mc_random, ii.size), replace=False)):
        g1, g2 = sweep.gamma_deg[ii[pick]], sweep.gamma_deg[jj[pick]]
        items.append((f"random {k + 1}", np.array([g1, g2, 360.0 - g2, 360.0 - g1])))
    merged = {}
    for label, angles in items:
        angles = np.sort(np.round(np.mod(angles, 360.0), 9))
        key = tuple(angles.tolist())
        merged.setdefault(key, []).append(label)
    return [(" & ".join(labels), np.array(key)) for key, labels in merged.items()]


def run_placement_study(sc: Scenario, progress=None, model=None) -> PlacementStudy:
    """Sweeps, free optimiser, candidates and the Monte Carlo proof by estimation.

    Parameters
    ----------
    sc : Scenario
        All settings; the ``placement`` section controls the study, the
        ``sensors`` layout is the first candidate, ``run.seed`` is the first
        Monte Carlo seed (and seeds the random candidates).
    progress : callable, optional
        Called as ``progress(k, n)`` after each Monte Carlo run.
    model : OfflineModel, optional
        An offline model of a scenario that differs from ``sc`` at most in
        its ``placement`` section, already built: reused.

    Returns
    -------
    PlacementStudy

    Raises
    ------
    ConfigError
        If a setting is invalid or the sensors do not fit with the separation.
    """
    p = sc.placement
    if p.mc_seeds and not sc.motion.duration_s >= 1.0:
        raise ConfigError(f"the placement Monte Carlo scores Ē over t >= 1 s: motion.duration_s must be at least 1 s, got {sc.motion.duration_s!r}")
    sc = resolve_scenario(sc)
    seeds = sc.run.seed + np.arange(p.mc_seeds)
    first = None
    if p.mc_seeds:  # validates the motion too; its offline stage and mapping are shared
        first = run_estimation_study(sc, model=model)
        body, snaps, pod, layout = first.model.body, first.model.snapshots, first.model.pod, first.model.layout
    else:
        body, layout, snaps, pod = build_reduced_model(sc, model=model)
    coeffs = nominal_coefficients(sc, body, snaps, pod)
    gamma = _grid(p.gamma_min_deg, p.gamma_max_deg, p.angle_step_deg)
    arc = _grid(p.arc_min_deg, p.arc_max_deg, p.angle_step_deg)
    arc = np.unique(np.round(np.mod(arc, 360.0), 9))
    grid = np.unique(np.round(np.mod(np.concatenate([gamma, 360.0 - gamma, arc]), 360.0), 9))
    sens = placement_sensitivities(sc, pod, coeffs, grid)
    sweeps = {name: sweep_symmetric(sens[key], gamma, p.min_separation_deg, p.weights, average) for name, key, average in SCORINGS}
    rng = np.random.default_rng(sc.run.seed)
    optima = {}
    # N sensors give N - 1 independent differences: with fewer than O + 1 every Gramian is singular
    free = (SCORINGS[0], SCORINGS[2]) if p.n_sensors > sc.pod.n_modes else ()
    for name, key, average in free:  # the nominal point and the robust envelope score
        arc_idx = sens[key].index_of(arc)

        def fn(idx, s=sens[key], arc_idx=arc_idx, average=average):
            return placement_costs(s, arc_idx[idx], average=average, thesis=False)[COSTS[p.criterion]]

        optima[name] = optimise_placement(fn, arc, p.n_sensors, p.min_separation_deg, rng=rng)
    default_deg = np.degrees(np.mod(layout.theta, 2 * np.pi))
    labelled = _candidates(sc, default_deg, sweeps, optima, rng)
    values = candidate_indices(sc, pod, coeffs, [a for _, a in labelled])
    candidates = [Candidate(label, angles, v) for (label, angles), v in zip(labelled, values)]
    table, corr = None, {}
    if p.mc_seeds:
        table = run_monte_carlo(first.model, candidates, seeds, first.run, progress)
        corr = rank_correlations(candidates, table)
    eps = sens["nominal"].epsilon
    return PlacementStudy(sc, body, pod, snaps, coeffs, eps, sweeps, optima, candidates, table, corr)


def _json_number(x):
    x = float(x)
    return x if np.isfinite(x) else (None if np.isnan(x) else ("inf" if x > 0 else "-inf"))
