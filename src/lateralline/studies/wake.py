"""The first external data set: tracking the Re = 100 cylinder wake (Nek5000 DNS) from a few noisy velocity probes.

Data: ``cylinder-re100-nek5000`` (pysindy's ``vonKarman_pod``, MIT licence):
the mean flow, nine mass-orthonormal velocity modes on 128 478 spectral-element
nodes, and their coefficients every 0.1 time units (D = U = 1).  The study

1. rebuilds limit-cycle snapshots ``mean + sum_k a_k(t) phi_k`` (training:
   ``train`` times from ``t_train``; testing: later times, never trained on);
2. fits our weighted POD (mass weights, mean subtracted) to the training set;
3. puts N velocity probes on a ring of radius ``probe_radius`` about the
   cylinder, spread over the rear half (the wake side), their modes
   interpolated there (:meth:`~lateralline.pod.POD.modes_at_points`);
4. estimates the coefficients over the test period with a Kalman filter
   whose motion model is the linear dynamics fitted to the training
   coefficients (DMD-style), and with a random walk for comparison, from the
   true probe velocities plus Gaussian noise;
5. reports the coefficient error, the phase error of the leading pair and
   Ē of the reconstructed field over time, against N and the noise level.

No file I/O of its own beyond reading the data (:mod:`lateralline.io`).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import ConfigError, ModelFileError
from ..estimation import KalmanFilter, LinearDynamics, RandomWalk, run_filter
from ..flow.scattered import interpolate_scattered
from ..flow.snapshots import SnapshotSet
from ..io.arrays import read_npz
from ..pod import POD, percent_error
from ..sensors import LinearSensors, VelocityProbes

__all__ = ["NEK5000_FILE", "find_nek5000", "load_nek5000", "wake_snapshots", "probe_ring", "leading_phase_deg", "relative_rms_error",
           "WakeRun", "WakeStudy", "run_wake_study"]

NEK5000_FILE = "cylinder-re100-nek5000/cyl_re100_nek_pod.npz"


def find_nek5000(path=None):
    """The Nek5000 data file: ``path``, ``$LATERALLINE_NEK5000``, or ``shared/data/`` beside a parent directory.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The ``.npz`` file itself.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    ModelFileError
        If it is nowhere to be found (the message says where it looked).
    """
    if path is not None:
        return Path(path)
    if os.environ.get("LATERALLINE_NEK5000"):
        return Path(os.environ["LATERALLINE_NEK5000"])
    looked = []
    for base in [Path.cwd(), *Path.cwd().parents, Path(__file__).resolve().parent, *Path(__file__).resolve().parents]:
        candidate = base / "shared" / "data" / NEK5000_FILE
        looked.append(str(candidate.parent))
        if candidate.is_file():
            return candidate
    raise ModelFileError(f"the Nek5000 cylinder data ({NEK5000_FILE}) is not in shared/data/ of any parent directory; set LATERALLINE_NEK5000")


def load_nek5000(path=None):
    """The arrays of the data set (see its README), read with allow_pickle=False.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        See :func:`find_nek5000`.

    Returns
    -------
    dict of str to numpy.ndarray
        ``x``, ``y``, ``mean_uv`` (2, P), ``modes_uv`` (9, 2, P), ``mass_weights`` (P,), ``t`` (T,), ``a`` (T, 9), ...
    """
    return read_npz(find_nek5000(path))


def wake_snapshots(data, start, count, stride=1):
    """Snapshots rebuilt from the coefficients: ``mean + a(t) @ modes``, at scattered nodes with the mass weights.

    Parameters
    ----------
    data : dict
        From :func:`load_nek5000`.
    start : int
        Index of the first time sample.
    count : int
        Number of snapshots.
    stride : int
        Time samples between snapshots.

    Returns
    -------
    SnapshotSet
        Velocity only, ``times``, ``attrs["no_slip"] = True``.
    """
    idx = start + stride * np.arange(count)
    if idx[-1] >= data["t"].size:
        raise ConfigError(f"the data have {data['t'].size} time samples; asked up to {idx[-1] + 1}")
    a = data["a"][idx]
    modes = data["modes_uv"]
    u = data["mean_uv"][0] + a @ modes[:, 0]
    v = data["mean_uv"][1] + a @ modes[:, 1]
    return SnapshotSet(u=u, v=v, times=data["t"][idx], field_points=data["x"] + 1j * data["y"], weights=data["mass_weights"],
                       attrs={"source": "Nek5000 DNS, cylinder Re = 100 (pysindy vonKarman_pod, MIT)", "no_slip": True})


def probe_ring(n, radius=0.75, arc_deg=150.0):
    """N probe positions on a ring about the cylinder, spread evenly over the rear arc (the wake side).

    Parameters
    ----------
    n : int
        Number of probes.
    radius : float
        Ring radius (cylinder radius 0.5).
    arc_deg : float
        Total angle spanned, centred on the +x axis [deg].

    Returns
    -------
    numpy.ndarray of complex, shape (n,)
    """
    ang = np.radians(np.linspace(-0.5 * arc_deg, 0.5 * arc_deg, n)) if n > 1 else np.zeros(1)
    return radius * np.exp(1j * ang)


@dataclass(frozen=True, eq=False)
class WakeRun:
    """One tracking run: a filter, N probes, a noise level.

    Parameters
    ----------
    motion : str
        ``"fitted"`` (DMD dynamics) or ``"random walk"``.
    n_probes : int
    sigma : float
        Noise standard deviation per velocity reading [U].
    times : numpy.ndarray, shape (T,)
    true : numpy.ndarray, shape (T, O)
        True coefficients (the test fields projected on our modes).
    estimated : numpy.ndarray, shape (T, O)
    ebar : numpy.ndarray, shape (T,)
        Ē of the reconstructed speed (mass-weighted eq. 3.1) [%].
    phase_error_deg : numpy.ndarray, shape (T,)
        Wrapped phase difference of the leading pair [deg].
    """

    motion: str
    n_probes: int
    sigma: float
    times: np.ndarray
    true: np.ndarray
    estimated: np.ndarray
    ebar: np.ndarray
    phase_error_deg: np.ndarray

    def coefficient_error(self, settle=0):
        """RMS coefficient error over the run (after ``settle`` samples), relative to the true coefficients' RMS."""
        return relative_rms_error(self.estimated[settle:], self.true[settle:])


@dataclass(frozen=True, eq=False)
class WakeStudy:
    """The wake study's results.

    Parameters
    ----------
    runs : list of WakeRun
    energy_fraction : numpy.ndarray, shape (r,)
        Our POD's energy fractions.
    interpolation_error : dict
        Largest leave-one-out error estimate of the probe rows, per N [U].
    settle : int
        Samples left out of the summary statistics (filter start-up).
    pictures : dict
        Figure data: ``x``, ``y`` grid axes, ``true``/``estimated`` vorticity
        (F, ny, nx) at ``phases`` (F,) [deg] for the run in ``picture_run``.
    settings : dict
        Times, mode count, probe ring, seed.
    """

    runs: list
    energy_fraction: np.ndarray
    interpolation_error: dict
    settle: int
    pictures: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)

    def table(self):
        """Rows ``(motion, N, sigma, coefficient error [%], median |phase error| [deg], median Ē [%])``."""
        out = []
        for r in self.runs:
            s = self.settle
            out.append((r.motion, r.n_probes, r.sigma, 100 * r.coefficient_error(s), float(np.median(np.abs(r.phase_error_deg[s:]))),
                        float(np.median(r.ebar[s:]))))
        return out

    def summary(self):
        """JSON-ready dict of the table and settings."""
        keys = ("motion", "n_probes", "sigma", "coefficient_error_pct", "phase_error_deg", "ebar_pct")
        return {"rows": [dict(zip(keys, row)) for row in self.table()], "settings": self.settings}


def relative_rms_error(estimated, true):
    """RMS over time of the coefficient error's norm over the RMS of the true coefficients' norm.

    Parameters
    ----------
    estimated, true : numpy.ndarray, shape (T, O)
        Coefficient time series.

    Returns
    -------
    float
        ``sqrt(mean_t |est - true|^2 / mean_t |true|^2)`` (a fraction).
    """
    d = np.asarray(estimated) - np.asarray(true)
    return float(np.sqrt(np.mean(np.sum(d**2, axis=1)) / np.mean(np.sum(np.asarray(true) ** 2, axis=1))))


def leading_phase_deg(c):
    """Phase of the leading mode pair, ``atan2(c_2, c_1)``.

    Parameters
    ----------
    c : numpy.ndarray, shape (T, O)
        Coefficients, O >= 2.

    Returns
    -------
    numpy.ndarray, shape (T,)
        [deg], in (-180, 180].
    """
    return np.degrees(np.arctan2(c[:, 1], c[:, 0]))


def _vorticity_grid(points, values, x, y):
    """Vorticity dv/dx - du/dy on a grid from scattered (u, v) by linear interpolation; NaN outside/inside the body."""
    from scipy.interpolate import LinearNDInterpolator
    from scipy.spatial import Delaunay

    from ..flow.scattered import unique_points

    keep = unique_points(points)
    tri = Delaunay(np.column_stack([points.real[keep], points.imag[keep]]))
    gx, gy = np.meshgrid(x, y)
    out = []
    for u, v in values:
        uu = LinearNDInterpolator(tri, u[keep])(gx, gy)
        vv = LinearNDInterpolator(tri, v[keep])(gx, gy)
        w = np.gradient(vv, x, axis=1) - np.gradient(uu, y, axis=0)
        w[np.hypot(gx, gy) < 0.5] = np.nan
        out.append(w)
    return np.array(out)


def run_wake_study(path=None, n_probes=(2, 4, 8), sigmas=(0.01, 0.05, 0.1), n_modes=8, t_train=200.0, train=200, stride=2,
                   test=250, probe_radius=0.75, seed=0, picture=(4, 0.05), settle=10, progress=None):
    """Run the wake tracking study.

    Parameters
    ----------
    path : str or pathlib.Path, optional
        The data (:func:`find_nek5000`).
    n_probes : sequence of int
        Probe counts N.
    sigmas : sequence of float
        Noise standard deviations per reading [U = 1].
    n_modes : int
        Coefficients estimated.
    t_train : float
        First training time.
    train : int
        Training snapshots (every ``stride`` samples).
    stride : int
        Samples between snapshots (the filter's step is ``stride * 0.1``).
    test : int
        Test samples, starting right after the training period.
    probe_radius : float
        Radius of the probe ring (cylinder radius 0.5).
    seed : int
        Seeds the noise.
    picture : (int, float)
        ``(N, sigma)`` of the run drawn in the figure.
    settle : int
        Start-up samples left out of the statistics.
    progress : callable, optional
        ``progress(k, n)`` after each run.

    Returns
    -------
    WakeStudy
    """
    data = load_nek5000(path)
    dt = float(np.median(np.diff(data["t"]))) * stride
    start = int(np.searchsorted(data["t"], t_train - 1e-9))
    snaps = wake_snapshots(data, start, train, stride)
    pod = POD("components", subtract_mean=True, method="snapshots").fit(snaps)
    if not 1 <= n_modes <= pod.n_available:
        raise ConfigError(f"n_modes must be between 1 and {pod.n_available}, got {n_modes}")
    c_train = pod.coefficients_[:, :n_modes]
    fitted = LinearDynamics.fit(c_train, dt)
    walk = RandomWalk(np.std(np.diff(c_train, axis=0), axis=0) / np.sqrt(dt))
    span = np.ptp(c_train, axis=0)
    lower, upper = c_train.min(axis=0) - span, c_train.max(axis=0) + span
    test_set = wake_snapshots(data, start + stride * train, test, stride)
    truth_vec = pod.field_vectors(test_set.u, test_set.v)
    true_c = pod.transform(truth_vec, n_modes)
    weights = data["mass_weights"]
    rng = np.random.default_rng(seed)
    prior_mean = c_train.mean(axis=0)
    prior_cov = np.cov(c_train.T)
    runs, interp_err, models = [], {}, {}
    # true readings from the given (DNS) fields at the probes: interpolate mean and modes there once
    given = np.concatenate([data["mean_uv"][None], data["modes_uv"]], axis=0)  # (10, 2, P)
    jobs = [(m, n, s) for n in n_probes for s in sigmas for m in ("fitted", "random walk")]
    for k, (motion, n, sigma) in enumerate(jobs):
        if n not in models:
            pts = probe_ring(n, probe_radius)
            model = VelocityProbes(pod, pts, n_modes, 1.0)
            g, _ = interpolate_scattered(snaps.field_points, given.reshape(20, -1).T, pts)
            g = g.reshape(n, 10, 2)  # probe, (mean, modes), channel
            idx = start + stride * (train + np.arange(test))
            readings = np.einsum("nkc,tk->tnc", g, np.concatenate([np.ones((test, 1)), data["a"][idx]], axis=1)).reshape(test, 2 * n)
            models[n] = (model, readings)
            interp_err[n] = float(np.max(np.abs(model.interpolation_error_)))
        model, readings = models[n]
        meas = LinearSensors(model.rows, sigma, labels=model.labels)
        kf = KalmanFilter(meas, lower, upper, fitted if motion == "fitted" else walk)
        noisy = readings + sigma * rng.normal(size=readings.shape)
        est = run_filter(kf, [meas.observe(r) for r in noisy], dt, prior=(prior_mean, prior_cov), record=("mean",))["mean"]
        recon = pod.reconstruct_speed(est)
        ebar = percent_error(test_set.speed_field, recon, weights)
        dphase = (leading_phase_deg(est) - leading_phase_deg(true_c) + 180.0) % 360.0 - 180.0
        runs.append(WakeRun(motion, n, float(sigma), test_set.times, true_c, est, ebar, dphase))
        if progress is not None:
            progress(k + 1, len(jobs))
    pictures = {}
    chosen = next((r for r in runs if r.motion == "fitted" and (r.n_probes, r.sigma) == tuple(picture)), None)
    if chosen is not None:
        period = int(round(6.0 / dt))
        frames = settle + np.arange(4) * max(1, period // 4)
        x, y = np.linspace(-1.0, 8.0, 361), np.linspace(-2.0, 2.0, 161)
        true_uv = [(test_set.u[f], test_set.v[f]) for f in frames]
        est_vec = pod.reconstruct(chosen.estimated[frames])
        p = snaps.n_points
        est_uv = [(e[:p], e[p:]) for e in est_vec]
        w = _vorticity_grid(snaps.field_points, true_uv + est_uv, x, y)
        pictures = {"x": x, "y": y, "true": w[:4], "estimated": w[4:], "times": test_set.times[frames],
                    "phases": leading_phase_deg(chosen.true[frames]), "probes": probe_ring(chosen.n_probes, probe_radius),
                    "run": (chosen.n_probes, chosen.sigma)}
    settings = {"t_train": [float(snaps.times[0]), float(snaps.times[-1])], "t_test": [float(test_set.times[0]), float(test_set.times[-1])],
                "dt": dt, "n_modes": n_modes, "probe_radius": probe_radius, "seed": seed, "train_snapshots": train,
                "test_samples": test, "settle_samples": settle}
    return WakeStudy(runs=runs, energy_fraction=pod.energy_fraction_, interpolation_error=interp_err, settle=settle,
                     pictures=pictures, settings=settings)
