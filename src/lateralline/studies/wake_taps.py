"""Study C: the Re = 100 cylinder wake (OpenFOAM) tracked from N surface pressure taps placed by observability.

Data: ``cylinder_re100_openfoam.npz`` (shipped, computed by lateralline's
OpenFOAM scripts): a laminar pimpleFoam run of the unconfined cylinder at
Re = 100 (D = 1 m, U = 1 m/s, nu = 0.01 m^2/s, rho = 1 kg/m^3), 200 samples
every 0.15 s on the limit cycle: u, v, p on an 81 x 41 grid (0.25 D) and the
wall pressure at 128 points (polar angle from the rear stagnation point,
counter-clockwise).  The study

1. fits a joint (u, v, p) POD (mean subtracted) to the first
   ``train_fraction`` of the samples and extends it to the wall points
   (their pressure is affine in the coefficients:
   :class:`~lateralline.sensors.PressureTaps`);
2. fits linear dynamics to the training coefficients
   (:class:`~lateralline.estimation.LinearDynamics`);
3. places N taps among the 128 wall points by the empirical observability
   Gramian of those dynamics over one shedding period
   (:func:`~lateralline.placement.linear_sensitivity`, exhaustive or greedy
   :func:`~lateralline.placement.optimise_placement`), and sets an evenly
   spaced layout beside it;
4. tracks the coefficients over the held-out later samples with a Kalman
   filter from the CFD wall pressures plus Gaussian noise (a fraction of
   ``rho U^2 / 2``), pairwise differences (the reference pressure is unknown),
   several seeds;
5. reports the coefficient error, the phase error of the leading mode pair
   and Ē of the reconstructed speed field against N, layout and noise.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..estimation import KalmanFilter, LinearDynamics, run_filter
from ..flow.snapshots import SnapshotSet
from ..io.arrays import read_npz
from ..placement import (
    COSTS,
    circular_distance_deg,
    linear_sensitivity,
    optimise_placement,
    output_gramians,
    placement_costs,
)
from ..pod import POD, percent_error
from ..sensors import PressureTaps
from .wake import leading_phase_deg, relative_rms_error

__all__ = [
    "OPENFOAM_WAKE_FILE", "load_openfoam_wake", "dynamics_strouhal", "wall_pressure_strouhal", "even_layout",
    "leading_pair_cost", "TapLayout", "TapRun", "WakeTapStudy", "run_wake_taps_study",
]

_ORDER = ("observability", "leading pair", "even")
OPENFOAM_WAKE_FILE = Path(__file__).resolve().parents[1] / "data" / "cylinder_re100_openfoam.npz"


def load_openfoam_wake(path=None):
    """The OpenFOAM cylinder wake as a time-resolved snapshot set with wall pressure.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The ``.npz`` file (default: the shipped :data:`OPENFOAM_WAKE_FILE`).

    Returns
    -------
    snapshots : SnapshotSet
        Grid ``x``, ``y`` [m] with the cylinder masked out; ``u``, ``v`` [m/s],
        ``p`` [Pa], ``times`` [s]; wall probes ``probe_theta`` [rad] (from the
        rear stagnation point, counter-clockwise) with ``probe_p`` [Pa] and zero
        velocity (no slip).
    meta : dict
        The file's metadata (``D``, ``U``, ``nu``, ``rho``, ``strouhal``, ...).

    Raises
    ------
    ModelFileError
        If the file is unreadable, or the cylinder's mask changes with time.
    """
    d = read_npz(OPENFOAM_WAKE_FILE if path is None else path)
    try:
        meta = json.loads(str(d["meta"]))
        u, v, p = (np.asarray(d[k], float) for k in ("u", "v", "p"))
        fluid = np.isfinite(u) & np.isfinite(v) & np.isfinite(p)
    except (KeyError, ValueError) as exc:
        raise ModelFileError(f"{path or OPENFOAM_WAKE_FILE}: not a cylinder wake file ({exc})") from None
    mask = fluid.all(axis=0)
    if (fluid.any(axis=0) & ~mask).any():
        raise ModelFileError(f"{path or OPENFOAM_WAKE_FILE}: the NaN (inside-body) points change with time")
    snaps = SnapshotSet(x=d["x"], y=d["y"], mask=mask, u=u[:, mask], v=v[:, mask], p=p[:, mask], times=d["t"],
                        probe_theta=d["surface_theta"], probe_p=d["surface_p"], probe_z=d["surface_x"] + 1j * d["surface_y"],
                        attrs={"source": meta.get("solver", "OpenFOAM"), "no_slip": True, "density_kg_m3": float(meta["rho"])})
    return snaps, meta


def _subset(s: SnapshotSet, idx):
    return SnapshotSet(x=s.x, y=s.y, mask=s.mask, u=s.u[idx], v=s.v[idx], p=s.p[idx], times=s.times[idx], probe_theta=s.probe_theta,
                       probe_p=s.probe_p[idx], probe_z=s.probe_z, attrs=s.attrs)


def dynamics_strouhal(dynamics: LinearDynamics, diameter=1.0, speed=1.0):
    """Shedding Strouhal number from the fitted dynamics: the eigenvalue of the leading mode pair.

    Parameters
    ----------
    dynamics : LinearDynamics
        Fitted to coefficients whose first two are the leading (shedding) pair.
    diameter : float
        Cylinder diameter D [m].
    speed : float
        Free-stream speed U [m/s].

    Returns
    -------
    float
        ``f D / U`` with ``f = |arg lambda| / (2 pi dt)`` of the eigenvalue
        whose eigenvector lies most in the first two coefficients.
    """
    lam, vec = np.linalg.eig(np.asarray(dynamics.matrix, float))
    weight = np.sum(np.abs(vec[:2]) ** 2, axis=0) / np.sum(np.abs(vec) ** 2, axis=0)
    k = int(np.argmax(np.where(np.abs(lam.imag) > 0, weight, -1.0)))
    return float(abs(np.angle(lam[k])) / (2 * np.pi * dynamics.dt) * diameter / speed)


def wall_pressure_strouhal(times, theta, wall_p, diameter=1.0, speed=1.0, pad=64):
    """Shedding Strouhal number from the spectrum of the wall pressure's lift-like (antisymmetric) part.

    Parameters
    ----------
    times : numpy.ndarray, shape (T,)
        Uniform sample times [s].
    theta : numpy.ndarray, shape (S,)
        Wall angles [rad], evenly spaced around the body.
    wall_p : numpy.ndarray, shape (T, S)
        Wall pressure [Pa].
    diameter : float
        D [m].
    speed : float
        U [m/s].
    pad : int
        Zero padding factor of the FFT (peak interpolation).

    Returns
    -------
    float
        ``f D / U`` at the peak of the Hann-windowed spectrum of
        ``sum_s p_s sin(theta_s)`` (proportional to the pressure lift).
    """
    signal = np.asarray(wall_p, float) @ np.sin(np.asarray(theta, float))
    signal = (signal - signal.mean()) * np.hanning(signal.size)
    dt = float(np.median(np.diff(times)))
    spec = np.abs(np.fft.rfft(signal, n=pad * signal.size))
    freq = np.fft.rfftfreq(pad * signal.size, dt)
    return float(freq[int(np.argmax(spec[1:])) + 1] * diameter / speed)


def even_layout(n, theta_deg):
    """N taps evenly spaced, symmetric about the wake axis (``180/N + 360 k/N`` deg), snapped to the nearest wall point.

    Parameters
    ----------
    n : int
        Number of taps.
    theta_deg : numpy.ndarray, shape (S,)
        Wall point angles [deg].

    Returns
    -------
    numpy.ndarray of int, shape (n,)
        Indices into ``theta_deg``.
    """
    want = 180.0 / n + 360.0 * np.arange(n) / n
    return np.array([int(np.argmin(circular_distance_deg(theta_deg, w))) for w in want])


@dataclass(frozen=True)
class TapLayout:
    """A tap layout and its observability cost.

    Parameters
    ----------
    kind : str
        ``"observability"`` (the criterion over all coefficients),
        ``"leading pair"`` (the Cramér-Rao bound of the leading pair only) or ``"even"``.
    n_taps : int
    angles_deg : tuple of float
        Wall angles from the rear stagnation point, counter-clockwise [deg].
    cost : float
        ``log tr W^-1`` (or the criterion's cost) of the dynamic Gramian with
        ``sigma = rho U^2 / 2`` (lower is better).
    method : str
        How it was found (``"exhaustive"``, ``"greedy+exchange"``, ``"even"``).
    """

    kind: str
    n_taps: int
    angles_deg: tuple
    cost: float
    method: str


@dataclass(frozen=True)
class TapRun:
    """One tracking run's scores over the test samples after the start-up.

    Parameters
    ----------
    kind : str
        Layout kind.
    n_taps : int
    noise : float
        Noise standard deviation as a fraction of ``rho U^2 / 2``.
    seed : int
    coefficient_error : float
        :func:`~lateralline.studies.wake.relative_rms_error` [fraction].
    phase_error_deg : float
        Median |phase error| of the leading pair [deg].
    ebar : float
        Median Ē of the reconstructed speed [%].
    """

    kind: str
    n_taps: int
    noise: float
    seed: int
    coefficient_error: float
    phase_error_deg: float
    ebar: float


@dataclass(frozen=True, eq=False)
class WakeTapStudy:
    """Study C's results.

    Parameters
    ----------
    layouts : dict of (str, int) to TapLayout
        Per ``(kind, N)``.
    runs : list of TapRun
    energy_fraction : numpy.ndarray, shape (r,)
        The joint POD's energy fractions.
    floor_ebar : float
        Median Ē of the test fields projected on the modes (the best any estimate can do) [%].
    strouhal : dict
        ``"dynamics"`` (fitted model), ``"wall_pressure"`` (spectrum), ``"cfd"`` (the file's, from the lift).
    series : dict
        Figure data: ``times``, ``true`` (T, 2) and per layout kind the estimated leading pair (T, 2).
    settings : dict
        Times, split, modes, horizon, criterion, seeds, grid.
    """

    layouts: dict
    runs: list
    energy_fraction: np.ndarray
    floor_ebar: float
    strouhal: dict
    series: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def table(self):
        """Mean and sample standard deviation over seeds per (kind, N, noise).

        Returns
        -------
        list of tuple
            ``(kind, N, noise, coef mean [%], coef sd, phase mean [deg], phase sd, Ē mean [%], Ē sd)``,
        by noise, N and kind (observability, leading pair, even).
        """
        keys = sorted({(r.kind, r.n_taps, r.noise) for r in self.runs}, key=lambda k: (k[2], k[1], _ORDER.index(k[0])))
        out = []
        for key in keys:
            rs = [r for r in self.runs if (r.kind, r.n_taps, r.noise) == key]
            vals = np.array([[100 * r.coefficient_error, r.phase_error_deg, r.ebar] for r in rs])
            sd = vals.std(axis=0, ddof=1) if len(rs) > 1 else np.zeros(3)
            m = vals.mean(axis=0)
            out.append((*key, m[0], sd[0], m[1], sd[1], m[2], sd[2]))
        return out

    def summary(self):
        """JSON-ready dict: the table, the layouts, the Strouhal checks and the settings."""
        keys = ("layout", "n_taps", "noise", "coefficient_error_pct", "coefficient_error_sd", "phase_error_deg", "phase_error_sd",
                "ebar_pct", "ebar_sd")
        return {"rows": [dict(zip(keys, row)) for row in self.table()],
                "layouts": [{"layout": k, "n_taps": n, "angles_deg": list(v.angles_deg), "cost": v.cost, "method": v.method}
                            for (k, n), v in sorted(self.layouts.items(), key=lambda kv: (kv[0][1], _ORDER.index(kv[0][0])))],
                "strouhal": self.strouhal, "floor_ebar_pct": self.floor_ebar,
                "energy_fraction": self.energy_fraction[: self.settings.get("n_modes", 8)].tolist(), "settings": self.settings}


def leading_pair_cost(sens, placements):
    """``log`` of the trace of the leading pair's block of ``W^-1`` (its Cramér-Rao bound): the shedding phase's criterion.

    Parameters
    ----------
    sens : SurfaceSensitivity
    placements : array_like of int, shape (P, N)

    Returns
    -------
    numpy.ndarray, shape (P,)
        Lower is better; ``inf`` where the Gramian is singular.
    """
    w = output_gramians(sens, placements)
    lam = np.linalg.eigvalsh(w)
    ok = lam[:, 0] > 1e-12 * np.maximum(lam[:, -1], 1e-300)
    inv = np.linalg.inv(np.where(ok[:, None, None], w, np.eye(w.shape[-1])))
    with np.errstate(invalid="ignore"):
        return np.where(ok, np.log(np.abs(inv[:, 0, 0] + inv[:, 1, 1])), np.inf)


def _place(sens, theta_deg, n, criterion, min_sep, rng):
    """The layouts of N taps: ``{kind: (TapLayout, indices)}``, each scored by ``criterion``."""
    def cost(idx):
        return placement_costs(sens, idx, average="gramian", thesis=False)[COSTS[criterion]]

    out = {}
    for kind, fn in (("observability", cost), ("leading pair", lambda idx: leading_pair_cost(sens, idx))):
        opt = optimise_placement(fn, theta_deg, n, min_sep, rng=rng)
        out[kind] = (TapLayout(kind, n, tuple(float(a) for a in opt.angles_deg), float(cost(opt.indices[None])[0]), opt.method),
                     np.sort(opt.indices))
    even = np.sort(even_layout(n, theta_deg))
    out["even"] = (TapLayout("even", n, tuple(float(a) for a in theta_deg[even]), float(cost(even[None])[0]), "even"), even)
    return out


def run_wake_taps_study(path=None, n_taps=(2, 3, 4, 5, 6, 7, 8), noise=(0.01, 0.05, 0.1), seeds=(0, 1, 2, 3, 4), n_modes=8,
                        train_fraction=0.6, criterion="trace_inv", min_separation_deg=5.0, horizon_periods=1.0, settle=10,
                        picture=(2, 0.05), progress=None):
    """Run study C.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The wake file (:func:`load_openfoam_wake`).
    n_taps : sequence of int
        Tap counts N (each at least 2).
    noise : sequence of float
        Noise standard deviations as fractions of ``rho U^2 / 2``.
    seeds : sequence of int
        Noise seeds; each (N, noise, seed) draws one noise sequence shared by both layouts.
    n_modes : int
        Coefficients estimated.
    train_fraction : float
        Leading share of the samples used for the POD and the dynamics; the rest is the test.
    criterion : {"trace_inv", "min_eig", "cond"}
        Gramian measure the placement minimises.
    min_separation_deg : float
        Smallest angle between two taps [deg].
    horizon_periods : float
        Horizon of the observability Gramian in shedding periods (of the CFD Strouhal number).
    settle : int
        Start-up samples left out of the scores.
    picture : (int, float)
        ``(N, noise)`` of seed ``seeds[0]`` whose leading pair goes into ``series``.
    progress : callable, optional
        ``progress(k, n)`` after each (N, noise, seed).

    Returns
    -------
    WakeTapStudy

    Raises
    ------
    ConfigError
        On settings out of range.
    """
    snaps, meta = load_openfoam_wake(path)
    t = snaps.times
    n_train = int(round(train_fraction * t.size))
    if not (n_modes + 3 <= n_train <= t.size - settle - 2):
        raise ConfigError(f"train_fraction {train_fraction!r} leaves {n_train} training and {t.size - n_train} test samples of {t.size}")
    if min(n_taps) < 2 or max(n_taps) > snaps.probe_theta.size:
        raise ConfigError(f"tap counts must be between 2 and {snaps.probe_theta.size}, got {list(n_taps)}")
    if criterion not in COSTS:
        raise ConfigError(f"unknown criterion {criterion!r}; use one of {', '.join(COSTS)}")
    dt = float(np.median(np.diff(t)))
    train, test = _subset(snaps, np.arange(n_train)), _subset(snaps, np.arange(n_train, t.size))
    pod = POD("joint", subtract_mean=True, method="snapshots").fit(train)
    if not 1 <= n_modes <= pod.n_available:
        raise ConfigError(f"n_modes must be between 1 and {pod.n_available}, got {n_modes}")
    c_train = pod.coefficients_[:, :n_modes]
    dyn = LinearDynamics.fit(c_train, dt)
    true_c = pod.transform(pod.field_vectors(test.u, test.v, test.p), n_modes)
    floor = float(np.median(percent_error(test.speed_field[settle:], pod.reconstruct_speed(true_c[settle:]))))
    q_inf = 0.5 * float(meta["rho"]) * float(meta["U"]) ** 2
    theta_deg = np.degrees(snaps.probe_theta)
    rows = pod.modes_at(snaps.probe_theta, n_modes)[:, 2, :]
    steps = max(1, int(round(horizon_periods * float(meta["D"]) / (float(meta["strouhal"]) * float(meta["U"]) * dt))))
    sens = linear_sensitivity(rows, theta_deg, c_train.mean(axis=0), 0.01 * np.ptp(c_train, axis=0), q_inf, dyn.matrix, dyn.offset, steps)
    rng = np.random.default_rng(int(seeds[0]))
    layouts, chosen = {}, {}
    for n in n_taps:
        placed = _place(sens, theta_deg, n, criterion, min_separation_deg, rng)
        layouts.update({(kind, n): lay for kind, (lay, _) in placed.items()})
        chosen[n] = {kind: idx for kind, (_, idx) in placed.items()}
    span = np.ptp(c_train, axis=0)
    lower, upper = c_train.min(axis=0) - span, c_train.max(axis=0) + span
    prior = (c_train.mean(axis=0), np.cov(c_train.T))
    runs, series = [], {"times": test.times, "true": true_c[:, :2]}
    jobs = [(n, s, seed) for n in n_taps for s in noise for seed in seeds]
    for k, (n, level, seed) in enumerate(jobs):
        sigma = level * q_inf
        draw = np.random.default_rng([int(seed), int(n), int(round(1e6 * level))]).normal(size=(test.n_snapshots, n))
        for kind, idx in chosen[n].items():
            meas = PressureTaps(pod, snaps.probe_theta[idx], n_modes, sigma)
            kf = KalmanFilter(meas, lower, upper, dyn)
            z = [meas.observe(r) for r in test.probe_p[:, idx] + sigma * draw]
            est = run_filter(kf, z, dt, prior=prior, record=("mean",))["mean"]
            dphase = (leading_phase_deg(est) - leading_phase_deg(true_c) + 180.0) % 360.0 - 180.0
            ebar = percent_error(test.speed_field[settle:], pod.reconstruct_speed(est[settle:]))
            runs.append(TapRun(kind, int(n), float(level), int(seed), relative_rms_error(est[settle:], true_c[settle:]),
                               float(np.median(np.abs(dphase[settle:]))), float(np.median(ebar))))
            if (n, level, seed) == (picture[0], picture[1], seeds[0]):
                series[kind] = est[:, :2]
        if progress is not None:
            progress(k + 1, len(jobs))
    strouhal = {"dynamics": dynamics_strouhal(dyn, float(meta["D"]), float(meta["U"])),
                "wall_pressure": wall_pressure_strouhal(t, snaps.probe_theta, snaps.probe_p, float(meta["D"]), float(meta["U"])),
                "cfd": float(meta["strouhal"])}
    settings = {"t_train": [float(train.times[0]), float(train.times[-1])], "t_test": [float(test.times[0]), float(test.times[-1])],
                "dt": dt, "train_samples": n_train, "test_samples": int(test.n_snapshots), "settle_samples": settle,
                "n_modes": n_modes, "criterion": criterion, "horizon_steps": steps, "min_separation_deg": min_separation_deg,
                "seeds": [int(s) for s in seeds], "q_inf_pa": q_inf, "grid": [float(snaps.x[0]), float(snaps.x[-1]), float(snaps.y[0]),
                float(snaps.y[-1]), int(snaps.x.size), int(snaps.y.size)], "fluid_points": int(snaps.n_points), "picture": list(picture),
                "wall_points": int(theta_deg.size)}
    return WakeTapStudy(layouts, runs, pod.energy_fraction_, floor, strouhal, series, settings)
