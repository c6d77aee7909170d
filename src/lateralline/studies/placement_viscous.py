"""Sensor placement in viscous flow: do the potential-flow optimal angles stay optimal? (issue 13, item 5)

The placement study (:mod:`~lateralline.studies.placement`) scores sensor
layouts by empirical observability Gramians of the potential-flow model.
Here the same sweeps, indices and free optimiser run on a joint (u, v, p)
POD of the shipped viscous Joukowski library (OpenFOAM, k-omega SST, only the
*converged* cases; the others are listed and left out), whose wall pressure
is affine in the coefficients (:func:`~lateralline.placement.linear_sensitivity`).
The library's wall points are at 1 deg circle-plane angles of the default
foil, the same angles the potential-flow sweep uses, so both sweeps score the
same placements.

The Monte Carlo check in viscous flow: each converged case in turn is left
out, the POD is refitted to the others, and the held-out case's CFD wall
pressures plus noise at the layout's taps are turned into coefficients by the
Kalman update (one sample, prior = the training coefficients' Gaussian); Ē of
the reconstructed speed against the held-out CFD field, median over samples,
mean over cases.  In potential flow the check is the placement study's own
(:func:`~lateralline.studies.placement.run_monte_carlo`, the chapter-4 run).
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..estimation import KalmanFilter, Static, run_filter
from ..flow import TrueFlow, subset
from ..flow.snapshots import SnapshotSet
from ..io.viscous import library_path, read_truth_library
from ..offline import build_noise, circulation_of
from ..placement import (
    COSTS,
    linear_sensitivity,
    optimise_placement,
    placement_costs,
    surface_sensitivity,
    sweep_symmetric,
)
from ..pod import POD, percent_error
from ..scenario import Scenario
from ..sensors import PressureTaps
from .estimation import run_estimation_study
from .placement import SCORINGS, Candidate, run_monte_carlo, run_placement_study

__all__ = ["VISCOUS_LIBRARY_FILE", "load_viscous_library", "viscous_sensitivities", "leave_one_out_errors", "ViscousPlacementStudy",
           "run_viscous_placement_study"]

VISCOUS_LIBRARY_FILE = library_path("library:joukowski_viscous")  # the shipped-library registry of io.viscous


def load_viscous_library(path=None):
    """The converged cases of a steady viscous library as a snapshot set with wall pressure.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The ``.npz`` library (default: the shipped :data:`VISCOUS_LIBRARY_FILE`).

    Returns
    -------
    snapshots : SnapshotSet
        Converged cases only: grid ``x``, ``y`` [m] (body masked out), ``u``,
        ``v`` [m/s], ``p`` [Pa], ``speed`` [m/s], ``alpha`` [rad]; wall probes
        at ``probe_theta`` [rad] (circle-plane angles, 0 = trailing edge) with
        ``probe_p`` [Pa] and no-slip zero velocity.
    meta : dict
        The file's metadata.
    dropped : list of str
        Cases left out as not converged (``"Q0.20 a+4"`` style labels).

    Raises
    ------
    ModelFileError
        If the file is unreadable, has no converged case, or the body's mask differs between cases.
    """
    where = path or VISCOUS_LIBRARY_FILE
    snaps = read_truth_library(where)  # the one reader of the CFD library layout (converged cases only)
    if snaps.p is None or snaps.probe_p is None:
        raise ModelFileError(f"{where}: not a viscous library file (no pressure)")
    meta = json.loads(snaps.attrs.get("meta", "{}"))
    dropped = []
    for name in snaps.attrs.get("dropped_cases", []):  # "Q0.200_a-20.0" -> "Q0.20 a-20"
        q, a = name[1:].split("_a")
        dropped.append(f"Q{float(q):.2f} a{float(a):+g}")
    return snaps, meta, dropped


def viscous_sensitivities(pod: POD, theta_deg, nominal, library, epsilon_fraction, sigma_pa):
    """Nominal and envelope sensitivities of wall taps of a joint POD.

    Parameters
    ----------
    pod : POD
        A fitted ``joint`` POD with wall probes.
    theta_deg : array_like, shape (A,)
        Candidate angles [deg].
    nominal : numpy.ndarray, shape (O,)
        Nominal coefficients.
    library : numpy.ndarray, shape (M, O)
        The library's coefficients (the envelope's operating points).
    epsilon_fraction : float
        Perturbation as a fraction of each coefficient's library range.
    sigma_pa : float
        Sensor noise [Pa].

    Returns
    -------
    dict of str to SurfaceSensitivity
        ``"nominal"`` and ``"envelope"``.
    """
    o = np.size(nominal)
    rows = pod.modes_at(np.radians(theta_deg), o)[:, 2, :]
    eps = epsilon_fraction * np.ptp(library, axis=0)
    return {"nominal": linear_sensitivity(rows, theta_deg, nominal, eps, sigma_pa),
            "envelope": linear_sensitivity(rows, theta_deg, library, eps, sigma_pa)}


def leave_one_out_errors(lib: SnapshotSet, layouts, n_modes, sigma_pa, seeds, samples=20, subtract_mean=True, readings="cfd"):
    """Ē of held-out viscous cases estimated from noisy taps, per layout and seed.

    Parameters
    ----------
    lib : SnapshotSet
        The converged library (with ``probe_p``).
    layouts : list of array_like
        Tap angles of each layout [deg], on the library's wall points.
    n_modes : int
        Coefficients O of each refitted POD.
    sigma_pa : float
        Noise per tap [Pa].
    seeds : array_like of int, shape (S,)
        Noise seeds (the same noise for every layout).
    samples : int
        Independent noisy samples per case and seed.
    subtract_mean : bool
        Mean-subtracted joint POD.
    readings : {"cfd", "model"}
        The held-out case's CFD wall pressures (model error and noise), or
        the refitted model's pressures of its projection (noise only: what a
        Gramian measures).

    Returns
    -------
    ebar : numpy.ndarray, shape (L, S)
        Mean over held-out cases of the median Ē over samples [%].
    floor : float
        Mean over held-out cases of Ē of their projection on the refitted modes [%].
    """
    if readings not in ("cfd", "model"):
        raise ConfigError(f"readings must be 'cfd' or 'model', got {readings!r}")
    seeds = np.asarray(seeds, int)
    theta = np.mod(np.degrees(lib.probe_theta), 360.0)
    idx = [np.array([int(np.argmin(np.abs((theta - a + 180.0) % 360.0 - 180.0))) for a in np.ravel(lay)]) for lay in layouts]
    m = lib.n_snapshots
    ebar = np.zeros((len(layouts), seeds.size))
    floor = 0.0
    for j in range(m):
        train = subset(lib, np.delete(np.arange(m), j))
        pod = POD("joint", subtract_mean=subtract_mean).fit(train)
        c = pod.coefficients_[:, :n_modes]
        prior = (c.mean(axis=0), np.cov(c.T) + 1e-12 * np.eye(n_modes))
        span = np.ptp(c, axis=0)
        speed = lib.speed_field[j]
        truth = pod.transform(pod.field_vectors(lib.u[j], lib.v[j], lib.p[j]), n_modes)
        floor += float(percent_error(speed, pod.reconstruct_speed(truth))) / m
        for s, seed in enumerate(seeds):
            draw = np.random.default_rng([int(seed), j]).normal(size=(samples, lib.probe_theta.size))
            for k, ii in enumerate(idx):
                meas = PressureTaps(pod, lib.probe_theta[ii], n_modes, sigma_pa)
                kf = KalmanFilter(meas, c.min(axis=0) - 3 * span, c.max(axis=0) + 3 * span, Static(n_modes))
                clean = lib.probe_p[j, ii] if readings == "cfd" else meas.readings(truth)
                z = [meas.observe(r) for r in clean + sigma_pa * draw[:, ii]]
                est = run_filter(kf, z, None, prior=prior, independent=True, record=("mean",))["mean"]
                ebar[k, s] += float(np.median(percent_error(speed, pod.reconstruct_speed(est)))) / m
    return ebar, floor


@dataclass(frozen=True, eq=False)
class ViscousPlacementStudy:
    """Placement in potential and in viscous flow, side by side.

    Parameters
    ----------
    potential : PlacementStudy
        The potential-flow placement study of the scenario (its own Monte Carlo off).
    sweeps : dict of str to PlacementSweep
        The viscous sweeps by scoring (as ``potential.sweeps``).
    optima : dict of str to PlacementOptimum
        The viscous free optimiser (``"nominal"``, ``"envelope_mean"``).
    candidates : list of Candidate
        Layouts of the Monte Carlo (indices: viscous ``"<scoring>:<cost>"``).
    viscous_ebar : numpy.ndarray, shape (C, S)
        Leave-one-out Ē in viscous flow from the held-out CFD wall pressures [%].
    noise_ebar : numpy.ndarray, shape (C, S)
        The same from the refitted model's own pressures (noise only) [%].
    potential_ebar : numpy.ndarray, shape (C, S) or None
        The potential Monte Carlo's median Ē (None if skipped) [%].
    floor : float
        Leave-one-out projection Ē (the best possible in viscous flow) [%].
    energy_fraction : numpy.ndarray, shape (r,)
        The viscous joint POD's energy fractions.
    dropped : list of str
        Non-converged library cases left out.
    potential_same : dict of str to PlacementSweep
        The potential-flow envelope sweeps (``"envelope_W"``, ``"envelope_mean"``)
        over the viscous library's own flow conditions.
    settings : dict
        Modes, noise, seeds, samples, cases.
    """

    potential: object
    sweeps: dict
    optima: dict
    candidates: list
    viscous_ebar: np.ndarray
    noise_ebar: np.ndarray
    potential_ebar: np.ndarray | None
    floor: float
    energy_fraction: np.ndarray
    dropped: list
    potential_same: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def comparison(self, keys=("I1", "I3", "neg_log_min_eig", "log_trace_inv")):
        """Best symmetric placements in each world and the cost of using one in the other.

        Parameters
        ----------
        keys : sequence of str
            Indices compared.

        Returns
        -------
        list of dict
            Per scoring and index: ``potential_best``/``viscous_best`` ``(gamma_1, gamma_2)``
            [deg] or None, and the percentile (share of feasible placements
            scoring strictly better) of each world's best in the other world's map;
            the ``"(same conditions)"`` scorings average the potential flow over
            the viscous library's (Q, alpha) only.
        """
        out = []
        pairs = [(name, self.potential.sweeps[name], self.sweeps[name]) for name in self.sweeps]
        pairs += [(f"{name} (same conditions)", sweep, self.sweeps[name]) for name, sweep in self.potential_same.items()]
        for name, ps, vs in pairs:
            for key in keys:
                pb, vb = ps.best[key], vs.best[key]
                out.append({"scoring": name, "index": key, "potential_best": None if pb is None else pb[:2],
                            "viscous_best": None if vb is None else vb[:2],
                            "potential_best_in_viscous": _percentile(vs, key, pb), "viscous_best_in_potential": _percentile(ps, key, vb)})
        return out

    def summary(self):
        """JSON-ready dict of the comparison, the optima and the Monte Carlo."""
        rows = []
        for k, c in enumerate(self.candidates):
            row = {"label": c.label, "angles_deg": c.angles_deg.tolist(), "viscous_ebar_mean": float(self.viscous_ebar[k].mean()),
                   "viscous_ebar_sd": float(self.viscous_ebar[k].std(ddof=1)) if self.viscous_ebar.shape[1] > 1 else 0.0,
                   "noise_only_ebar_mean": float(self.noise_ebar[k].mean()),
                   "noise_only_ebar_sd": float(self.noise_ebar[k].std(ddof=1)) if self.noise_ebar.shape[1] > 1 else 0.0}
            if self.potential_ebar is not None:
                row.update(potential_ebar_mean=float(self.potential_ebar[k].mean()),
                           potential_ebar_sd=float(self.potential_ebar[k].std(ddof=1)) if self.potential_ebar.shape[1] > 1 else 0.0)
            rows.append(row)
        return {"comparison": self.comparison(), "monte_carlo": rows, "floor_ebar_pct": self.floor, "dropped": self.dropped,
                "optimiser": {n: o.angles_deg.tolist() for n, o in self.optima.items()},
                "potential_optimiser": {n: o.angles_deg.tolist() for n, o in self.potential.optima.items()}, "settings": self.settings}


def _percentile(sweep, key, best):
    """Share [%] of feasible placements scoring strictly better than ``best`` in ``sweep``'s map."""
    if best is None:
        return None
    g = sweep.gamma_deg
    i, j = int(np.argmin(np.abs(g - best[0]))), int(np.argmin(np.abs(g - best[1])))
    v = sweep.maps[key]
    ok = sweep.feasible & ~np.isnan(v)
    value = v[i, j]
    if not np.isfinite(value):
        return 100.0
    return float(100.0 * np.mean(v[ok] < value - 1e-12 * max(1.0, abs(value))))


def _potential_envelope(potential, lib, grid, gamma, sigma):
    """The potential-flow envelope sweeps over the viscous library's own (Q, alpha) conditions."""
    sc, pod, p = potential.scenario, potential.pod, potential.scenario.placement
    flow = TrueFlow(potential.body, potential.snapshots.points(), np.zeros(0), circulation_of(sc, potential.body))
    lam = np.array([pod.transform(pod.field_vectors(*flow.field(q, a)), sc.pod.n_modes) for q, a in zip(lib.speed, lib.alpha)])
    sens = surface_sensitivity(pod, grid, lam, potential.epsilon, sigma, sc.fluid.density_kg_m3)
    return {name: sweep_symmetric(sens, gamma, p.min_separation_deg, p.weights, average) for name, key, average in SCORINGS if key == "envelope"}


def _layout_candidates(potential, sweeps, optima, scenario_deg):
    items = [("scenario layout", scenario_deg)]
    for world, sw in (("potential", potential.sweeps), ("viscous", sweeps)):
        for name in ("nominal", "envelope_mean"):
            for key in ("I1", "log_trace_inv"):
                best = sw[name].best[key]
                if best is not None:
                    items.append((f"{world} best {name}:{key}", np.array([best[0], best[1], 360 - best[1], 360 - best[0]])))
    for world, opt in (("potential", potential.optima), ("viscous", optima)):
        for name, o in opt.items():
            items.append((f"{world} optimiser {name}", o.angles_deg))
    merged = {}
    for label, angles in items:
        merged.setdefault(tuple(np.sort(np.round(np.mod(angles, 360.0), 9)).tolist()), []).append(label)
    return [(" & ".join(v), np.array(k)) for k, v in merged.items()]


def run_viscous_placement_study(sc: Scenario, path=None, n_modes=2, subtract_mean=True, mc_seeds=5, mc_samples=20, potential_mc=True,
                                progress=None):
    """Placement on the viscous library beside the potential-flow placement study.

    Parameters
    ----------
    sc : Scenario
        The potential-flow scenario (default foil): its ``placement`` section
        (grid, separation, nominal point, epsilon, criterion) and noise are used for both worlds.
    path : str or pathlib.Path, optional
        The viscous library (:func:`load_viscous_library`).
    n_modes : int
        Joint POD modes in viscous flow (at most N - 1 = 3 for four sensors: N - 1 differences observe at most N - 1 coefficients).
    subtract_mean : bool
        Mean-subtracted joint POD (the potential study's ``components`` POD is not).
    mc_seeds : int
        Noise seeds ``run.seed, run.seed + 1, ...`` of both Monte Carlo checks.
    mc_samples : int
        Noisy samples per held-out case and seed (viscous check).
    potential_mc : bool
        Also run the potential-flow Monte Carlo on the candidates.
    progress : callable, optional
        ``progress(k, n)`` after each potential-flow run.

    Returns
    -------
    ViscousPlacementStudy

    Raises
    ------
    ConfigError
        If the scenario's body is not the library's foil, the nominal point is not a converged library case
        or the mode count does not fit.
    """
    p = sc.placement
    lib, meta, dropped = load_viscous_library(path)
    body = meta.get("body", {})
    if sc.body.kind != "joukowski" or abs(sc.body.chord_m - body.get("chord_m", -1)) > 1e-6 or abs(sc.body.thickness_m - body.get("thickness_m", -1)) > 1e-6:
        raise ConfigError(f"the viscous library is for a {body.get('chord_m', '?')} m x {body.get('thickness_m', '?')} m Joukowski foil; "
                          f"the scenario's body is a {sc.body.kind} (chord {sc.body.chord_m} m, thickness {sc.body.thickness_m} m)")
    pod = POD("joint", subtract_mean=subtract_mean).fit(lib)
    if not 1 <= n_modes <= min(pod.n_available, p.n_sensors - 1):
        raise ConfigError(f"n_modes must be between 1 and {min(pod.n_available, p.n_sensors - 1)}, got {n_modes}")
    hit = np.flatnonzero((np.abs(lib.speed - p.nominal_speed_m_s) < 1e-6) & (np.abs(np.degrees(lib.alpha) - p.nominal_alpha_deg) < 1e-6))
    if not hit.size:
        raise ConfigError(f"the nominal point Q = {p.nominal_speed_m_s} m/s, alpha = {p.nominal_alpha_deg} deg is not a converged case of the viscous library")
    if mc_seeds < 1 or mc_samples < 1:
        raise ConfigError(f"the Monte Carlo needs at least one seed and one sample, got {mc_seeds} and {mc_samples}")
    potential = run_placement_study(dataclasses.replace(sc, placement=dataclasses.replace(p, mc_seeds=0)))
    library = pod.coefficients_[:, :n_modes]
    sigma = float(build_noise(potential.scenario, 1).sigma[0])
    gamma = potential.sweeps["nominal"].gamma_deg
    arc = p.arc_min_deg + p.angle_step_deg * np.arange(int(np.floor((p.arc_max_deg - p.arc_min_deg) / p.angle_step_deg + 1e-9)) + 1)
    grid = np.unique(np.round(np.mod(np.concatenate([gamma, 360.0 - gamma, arc]), 360.0), 9))
    sens = viscous_sensitivities(pod, grid, library[hit[0]], library, p.epsilon_fraction, sigma)
    sweeps = {name: sweep_symmetric(sens[key], gamma, p.min_separation_deg, p.weights, average) for name, key, average in SCORINGS}
    potential_same = _potential_envelope(potential, lib, grid, gamma, sigma)
    rng = np.random.default_rng(sc.run.seed)
    optima = {}
    for name, key, average in (SCORINGS[0], SCORINGS[2]):
        arc_idx = sens[key].index_of(arc)

        def fn(idx, s=sens[key], arc_idx=arc_idx, average=average):
            return placement_costs(s, arc_idx[idx], average=average, thesis=False)[COSTS[p.criterion]]

        optima[name] = optimise_placement(fn, arc, p.n_sensors, p.min_separation_deg, rng=rng)
    scenario_deg = np.asarray(potential.candidates[0].angles_deg, float)  # the scenario's own layout comes first
    labelled = _layout_candidates(potential, sweeps, optima, scenario_deg)
    candidates = []
    for label, angles in labelled:
        row = {}
        for name, key, average in SCORINGS:
            costs = placement_costs(sens[key], sens[key].index_of(angles)[None, :], p.weights, average)
            row.update({f"{name}:{k}": float(v[0]) for k, v in costs.items()})
        candidates.append(Candidate(label, angles, row))
    seeds = sc.run.seed + np.arange(mc_seeds)
    angles = [c.angles_deg for c in candidates]
    v_ebar, floor = leave_one_out_errors(lib, angles, n_modes, sigma, seeds, mc_samples, subtract_mean, "cfd")
    n_ebar, _ = leave_one_out_errors(lib, angles, n_modes, sigma, seeds, mc_samples, subtract_mean, "model")
    p_ebar = None
    if potential_mc:
        first = run_estimation_study(sc)
        p_ebar = run_monte_carlo(first.model, candidates, seeds, first.run if candidates[0].label.startswith("scenario") else None,
                                 progress).ebar
    settings = {"n_modes": n_modes, "subtract_mean": subtract_mean, "sigma_pa": sigma, "seeds": seeds.tolist(), "samples": mc_samples, "cases": int(lib.n_snapshots),
                "speeds_m_s": sorted({float(q) for q in lib.speed}), "alpha_deg": [float(np.degrees(lib.alpha.min())), float(np.degrees(lib.alpha.max()))],
                "nominal_case": [float(lib.speed[hit[0]]), float(np.degrees(lib.alpha[hit[0]]))], "grid": [int(lib.x.size), int(lib.y.size)],
                "separation_deg": p.min_separation_deg, "gamma_deg": [float(gamma[0]), float(gamma[-1])], "criterion": p.criterion,
                "solver": meta.get("solver", "")}
    return ViscousPlacementStudy(potential, sweeps, optima, candidates, v_ebar, n_ebar, p_ebar, floor, pod.energy_fraction_, dropped,
                                  potential_same, settings)
