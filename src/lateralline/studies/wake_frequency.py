"""Study C across wakes: a model trained on one cylinder wake tracks another of unknown shedding frequency.

Training wake: the shipped OpenFOAM unconfined Re = 100 run
(:func:`~lateralline.studies.wake_taps.load_openfoam_wake`, St 0.162): a
velocity POD (mean subtracted) of its 200 limit-cycle samples and linear
dynamics fitted to its coefficients.  Test wake: the Nek5000 DNS
(:func:`~lateralline.studies.wake.load_nek5000`: the same Re, a confined
domain |y| <= 5 D, St about 0.178) read through N velocity probes in the near
wake, in two windows: its limit cycle, and its transient from the unstable
steady state, where amplitude, mean flow and frequency change.

The filter (:class:`~lateralline.estimation.FrequencyTracker`) estimates the
OpenFOAM coefficients, the ratio ``s`` of the wake's frequency to the
training one, and a bias per reading; beside it the fixed-frequency filter
(``s = 1`` held).  The shedding phase is compared in the DNS's own terms:
the estimated field (OpenFOAM mean and modes with the estimated coefficients)
is projected by least squares onto the DNS's nine modes over a wake box on
the OpenFOAM grid, and the phase of the leading pair ``atan2(a_2, a_1)`` of
that projection is set against the DNS's own coefficients.  The reference
Strouhal number is the DNS's, from the zero crossings of its coefficient
``a_1`` (:func:`zero_crossing_strouhal`), which the filter never sees.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ConfigError
from ..estimation import FrequencyTracker, LinearDynamics, RateAugmentedDynamics
from ..flow.scattered import interpolate_scattered
from ..flow.snapshots import SnapshotSet
from ..pod import POD
from ..sensors import VelocityProbes
from .wake import load_nek5000
from .wake_taps import load_openfoam_wake

__all__ = ["zero_crossing_strouhal", "wake_probes", "FrequencyRun", "FrequencyStudy", "run_wake_frequency_study"]

#: The two test windows of the DNS: (name, first time, last time) [D/U].
WINDOWS = (("limit cycle", 150.0, 299.9), ("transient", 40.0, 299.9))


def zero_crossing_strouhal(times, signal, diameter=1.0, speed=1.0):
    """Strouhal number from the upward zero crossings of a periodic signal (linear interpolation between samples).

    Parameters
    ----------
    times : numpy.ndarray, shape (T,)
        Sample times [s].
    signal : numpy.ndarray, shape (T,)
        A signal oscillating about 0 (e.g. a POD coefficient).
    diameter, speed : float
        D [m] and U [m/s].

    Returns
    -------
    float
        ``D / (U * mean period)`` over the whole periods between the first and last upward crossing.

    Raises
    ------
    ConfigError
        With fewer than two upward crossings.
    """
    t, x = np.asarray(times, float), np.asarray(signal, float)
    k = np.flatnonzero((x[:-1] < 0) & (x[1:] >= 0))
    if k.size < 2:
        raise ConfigError(f"the signal needs at least two upward zero crossings, found {k.size}")
    tc = t[k] - x[k] * (t[k + 1] - t[k]) / (x[k + 1] - x[k])
    return float((k.size - 1) / (tc[-1] - tc[0]) * diameter / speed)


def wake_probes(n):
    """N velocity-probe positions in the near wake: pairs at y = +-0.6 D, from x = 1.5 D downstream, 1 D apart.

    Parameters
    ----------
    n : int
        1 to 8 probes (an odd N puts the last one on the centreline).

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
        ``x + iy`` [D].
    """
    if not 1 <= n <= 8:
        raise ConfigError(f"the number of wake probes must be 1 to 8, got {n}")
    pts = [complex(1.5 + k // 2, 0.6 * (1 if k % 2 == 0 else -1)) for k in range(n)]
    if n % 2:
        pts[-1] = complex(pts[-1].real, 0.0)
    return np.array(pts)


@dataclass(frozen=True, eq=False)
class FrequencyRun:
    """One tracking run over one DNS window.

    Parameters
    ----------
    window : str
        ``"limit cycle"`` or ``"transient"``.
    filter : str
        ``"frequency"`` (``s`` estimated) or ``"fixed"`` (``s = 1``).
    n_probes : int
    sigma : float
        Noise per velocity reading [U].
    seed : int
    coefficient_std : float
        The coefficients' process noise, relative to their RMS [1/sqrt(D/U)].
    times : numpy.ndarray, shape (T,)
        [D/U].
    phase_error_deg : numpy.ndarray, shape (T,)
        Estimated minus DNS shedding phase, wrapped [deg].
    strouhal : numpy.ndarray, shape (T,)
        The filter's Strouhal number ``s omega_0 D / (2 pi U)``.
    amplitude : numpy.ndarray, shape (T,)
        The DNS's leading-pair amplitude ``|(a_1, a_2)|``.
    """

    window: str
    filter: str
    n_probes: int
    sigma: float
    seed: int
    coefficient_std: float
    times: np.ndarray
    phase_error_deg: np.ndarray
    strouhal: np.ndarray
    amplitude: np.ndarray


@dataclass(frozen=True, eq=False)
class FrequencyStudy:
    """The cross-wake study's results.

    Parameters
    ----------
    runs : list of FrequencyRun
    training_strouhal : float
        Of the OpenFOAM run's fitted dynamics.
    reference_strouhal : float
        Of the DNS limit cycle, from the zero crossings of ``a_1``.
    period : float
        DNS shedding period ``1 / St`` [D/U].
    settings : dict
    """

    runs: list
    training_strouhal: float
    reference_strouhal: float
    period: float
    settings: dict = field(default_factory=dict)

    def _after(self, run):
        """Samples two periods after the window starts, or (transient) after the amplitude first reaches half its final value."""
        t0 = run.times[0]
        if run.window == "transient":
            t0 = run.times[np.argmax(run.amplitude >= 0.5 * np.median(run.amplitude[-200:]))]
        return run.times >= t0 + 2.0 * self.period

    def table(self):
        """Rows per (window, process noise, N, sigma, filter), medians over seeds.

        Returns
        -------
        list of tuple
            ``(window, coefficient_std, N, sigma, filter, median |phase error| [deg], its 95th percentile [deg],
            St over the last period, its error against the DNS's [%])``.
        """
        keys = sorted({(r.window, r.coefficient_std, r.n_probes, r.sigma, r.filter) for r in self.runs},
                      key=lambda k: (k[0] != "limit cycle", k[1], k[2], k[3], k[4] != "frequency"))
        out = []
        for key in keys:
            group = [r for r in self.runs if (r.window, r.coefficient_std, r.n_probes, r.sigma, r.filter) == key]
            med = np.median([np.median(np.abs(r.phase_error_deg[self._after(r)])) for r in group])
            p95 = np.median([np.percentile(np.abs(r.phase_error_deg[self._after(r)]), 95) for r in group])
            st = np.median([np.mean(r.strouhal[-int(self.period / self.settings["dt"]):]) for r in group])
            out.append((*key, float(med), float(p95), float(st), float(100 * (st / self.reference_strouhal - 1))))
        return out


def _training_model(n_modes):
    """OpenFOAM velocity POD, its fitted dynamics and the sampled grid."""
    of, meta = load_openfoam_wake()
    snaps = SnapshotSet(x=of.x, y=of.y, mask=of.mask, u=of.u, v=of.v, times=of.times, attrs={"no_slip": True})
    pod = POD("components", subtract_mean=True, method="snapshots").fit(snaps)
    if not 2 <= n_modes <= pod.n_available:
        raise ConfigError(f"n_modes must be between 2 and {pod.n_available}, got {n_modes}")
    c = pod.coefficients_[:, :n_modes]
    dt = float(np.median(np.diff(of.times)))
    return pod, c, LinearDynamics.fit(c, dt), meta


def _dns_projector(pod, data, n_modes, box):
    """``(offset (9,), matrix (9, O))``: DNS coefficients of the field ``OpenFOAM mean + modes @ c`` on the wake box."""
    pts = pod.field_points_
    keep = np.flatnonzero((pts.real >= box[0]) & (pts.real <= box[1]) & (np.abs(pts.imag) <= box[2]) & (np.abs(pts) > 0.75))
    p = pts.size
    given = np.concatenate([data["mean_uv"][None], data["modes_uv"]], axis=0)  # (10, 2, P_dns)
    g, _ = interpolate_scattered(data["x"] + 1j * data["y"], given.reshape(20, -1).T, pts[keep])
    g = g.reshape(keep.size, 10, 2).transpose(2, 0, 1).reshape(2 * keep.size, 10)  # (u rows; v rows), (mean, 9 modes)
    rows = np.concatenate([keep, p + keep])
    of_mean, of_modes = pod.mean_[rows], pod.modes_[rows, :n_modes]
    pinv = np.linalg.pinv(g[:, 1:])
    return pinv @ (of_mean - g[:, 0]), pinv @ of_modes


def run_wake_frequency_study(path=None, n_probes=(2, 4), sigmas=(0.05,), seeds=(0, 1, 2, 3, 4), n_modes=4, rate_std=0.01,
                             bias_std=0.02, coefficient_stds=(0.005, 0.05), box=(-1.0, 4.0, 1.5), windows=WINDOWS,
                             progress=None):
    """Run the cross-wake frequency-tracking study.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The Nek5000 data (:func:`~lateralline.studies.wake.find_nek5000`).
    n_probes : sequence of int
        Probe counts N (each probe reads u and v).
    sigmas : sequence of float
        Noise per reading [U].
    seeds : sequence of int
        Noise seeds.
    n_modes : int
        OpenFOAM coefficients in the state.
    rate_std : float
        Random-walk intensity of the frequency ratio [1/sqrt(D/U)].
    bias_std : float
        Random-walk intensity of each reading's bias [U/sqrt(D/U)].
    coefficient_stds : sequence of float
        Process noise of the coefficients, relative to their RMS [1/sqrt(D/U)]:
        small trusts the fitted dynamics to carry the phase, large lets the
        readings override them.
    box : (float, float, float)
        ``(x_min, x_max, y_half)`` [D] of the wake box on which the estimated
        field is projected onto the DNS modes (the shedding phase's definition).
    windows : sequence of (str, float, float)
        DNS test windows ``(name, first time, last time)`` [D/U] (default :data:`WINDOWS`).
    progress : callable, optional
        ``progress(k, n)`` after each run.

    Returns
    -------
    FrequencyStudy
    """
    pod, c_train, fitted, meta = _training_model(n_modes)
    data = load_nek5000(path)
    t, a = data["t"], data["a"]
    dt = float(np.median(np.diff(t)))
    rms = np.sqrt(np.mean(c_train**2, axis=0))
    proj_off, proj = _dns_projector(pod, data, n_modes, box)
    given = np.concatenate([data["mean_uv"][None], data["modes_uv"]], axis=0)
    st_ref = zero_crossing_strouhal(t[t >= 150.0], a[t >= 150.0, 0])
    runs, jobs = [], [(w, f, n, s, seed, q) for w in windows for q in coefficient_stds for n in n_probes for s in sigmas for seed in seeds
                      for f in ("frequency", "fixed")]
    models = {}
    for k, ((window, t0, t1), kind, n, sigma, seed, q) in enumerate(jobs):
        if n not in models:
            pts = wake_probes(n)
            rows = VelocityProbes(pod, pts, n_modes, 1.0).rows
            g, _ = interpolate_scattered(data["x"] + 1j * data["y"], given.reshape(20, -1).T, pts)
            models[n] = (rows, np.einsum("nkc,tk->tnc", g.reshape(n, 10, 2), np.concatenate([np.ones((t.size, 1)), a], axis=1)).reshape(t.size, 2 * n))
        rows, clean = models[n]
        sel = (t >= t0 - 1e-9) & (t <= t1 + 1e-9)
        dyn = RateAugmentedDynamics.from_linear(fitted, q * rms, rate_std if kind == "frequency" else 0.0, bias_std)
        kf = FrequencyTracker(dyn, rows, sigma).reset(np.zeros(n_modes), np.diag(rms**2), 1.0, 0.15**2 if kind == "frequency" else 0.0, 0.2**2)
        noisy = clean[sel] + sigma * np.random.default_rng(seed).normal(size=clean[sel].shape)
        est = kf.run(noisy, dt)
        a_hat = proj_off + est[:, :n_modes] @ proj.T
        dphase = np.degrees(np.arctan2(a_hat[:, 1], a_hat[:, 0]) - np.arctan2(a[sel, 1], a[sel, 0]))
        dphase = (dphase + 180.0) % 360.0 - 180.0
        st = est[:, n_modes] * dyn.leading_frequency() / (2 * np.pi) * meta["D"] / meta["U"]
        runs.append(FrequencyRun(window, kind, n, float(sigma), int(seed), float(q), t[sel], dphase, st, np.hypot(a[sel, 0], a[sel, 1])))
        if progress is not None:
            progress(k + 1, len(jobs))
    st_train = RateAugmentedDynamics.from_linear(fitted, rms, 0.0, 0.0).leading_frequency() / (2 * np.pi)
    settings = {"dt": dt, "n_modes": n_modes, "rate_std": rate_std, "bias_std": bias_std, "coefficient_stds": list(coefficient_stds), "box": list(box),
                "seeds": list(seeds), "windows": [list(w) for w in windows], "openfoam_samples": int(c_train.shape[0])}
    return FrequencyStudy(runs=runs, training_strouhal=float(st_train), reference_strouhal=st_ref, period=1.0 / st_ref, settings=settings)
