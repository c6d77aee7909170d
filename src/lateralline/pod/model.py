"""Proper orthogonal decomposition of a :class:`~lateralline.flow.SnapshotSet`.

Two formulations of the snapshot vector (thesis sec. 2.1):

``"components"``
    ``[u_1..u_P, v_1..v_P]`` (length 2P).  For potential flow the body-frame
    field is linear in ``(Q cos alpha, Q sin alpha)``, so two modes are exact.
``"speed"``
    ``[|u|_1..|u|_P]`` (length P): the local speed, a nonlinear function of the
    flow condition whose POD error falls gradually with the number of modes
    (our reading of the thesis' Table 3.1).
``"joint"``
    ``[u, v, p / s_p]`` (length 3P): velocity and pressure decomposed together,
    so that the pressure (at the wall too) is affine in the same coefficients
    as the velocity; valid for viscous data, where Bernoulli is not.  The
    pressure channel is divided by a scale ``s_p`` [Pa per m/s] (by default
    the ratio of the pressure's to the velocity's RMS fluctuation, so that
    both channels weigh alike).

Weighted POD: when the snapshot set carries quadrature ``weights`` (cell
areas, a mass-matrix diagonal), the inner product is
``<a, b> = sum_i w_i a_i b_i / s_c(i)**2`` (``s_c`` the channel scale, 1 for
velocity), the modes are orthonormal under it, and the coefficients are the
projections in it.  Without weights and scales the model is the plain
Euclidean one, number for number.

The decomposition is a thin SVD of the D x M snapshot matrix, by one of the
methods of :mod:`~lateralline.pod.decompose` (exact, method of snapshots,
randomized, incremental, or on a dask cluster; ``"auto"`` picks the exact SVD
for every built-in scenario); the D x D correlation matrix of the thesis'
eq. 2.1 is never formed.  Modes are
orthonormal in the Euclidean inner product, so coefficients (eq. 2.2) carry
the units of velocity times sqrt(number of vector entries).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import ConfigError, GeometryError, RequiresFit
from ..flow.scattered import interpolate_scattered
from ..flow.snapshots import SnapshotSet
from .decompose import METHODS, decompose

__all__ = ["FORMULATIONS", "CHANNELS", "POD", "percent_error", "select_n_modes"]

FORMULATIONS = ("components", "speed", "joint")
#: Channels of each formulation's vectors, in order.
CHANNELS = {"components": ("u", "v"), "speed": ("speed",), "joint": ("u", "v", "p")}


def percent_error(true_speed, estimated_speed, weights=None):
    """The POD modelling percent error of eq. 3.1, per snapshot.

    Parameters
    ----------
    true_speed, estimated_speed : numpy.ndarray, shape (..., P)
        Local speeds at the fluid points [m/s].
    weights : numpy.ndarray, shape (P,), optional
        Quadrature weights: the mean over points becomes the weighted mean
        (an area average on a non-uniform mesh); plain mean by default.

    Returns
    -------
    numpy.ndarray, shape (...)
        ``100 * mean_points |est - true| / |true|`` [%]; points with zero true
        speed (exact stagnation points, no-slip walls) are left out of the mean.
    """
    true_speed = np.asarray(true_speed, dtype=float)
    rel = np.abs(np.asarray(estimated_speed) - true_speed) / np.where(true_speed > 0, true_speed, np.nan)
    if weights is None:
        return 100.0 * np.nanmean(rel, axis=-1)
    w = np.where(np.isfinite(rel), np.asarray(weights, dtype=float), 0.0)
    return 100.0 * np.nansum(rel * w, axis=-1) / np.sum(w, axis=-1)


class POD(RequiresFit):
    """POD reduced-order model of a snapshot set (scikit-learn style).

    Parameters
    ----------
    formulation : {"components", "speed", "joint"}
        What the snapshot vector holds (see module docstring).
    subtract_mean : bool
        Subtract the snapshot mean before the decomposition (the thesis does not).
    method : str
        One of :data:`~lateralline.pod.decompose.METHODS` (see
        :func:`~lateralline.pod.decompose.decompose`); ``"auto"``: the exact
        SVD up to 2**24 matrix entries, then by shape and ``rank``.
    weighted : bool
        Use the snapshot set's quadrature ``weights`` (if it has any) as the
        inner product.
    channel_scales : sequence of float, optional
        Divisor of each channel of :data:`CHANNELS` in the inner product
        (e.g. ``(1, 1, rho * U)`` for ``"joint"``: pressure over a velocity
        scale).  Default: 1 for velocity, and for ``"joint"`` the pressure's
        RMS fluctuation over the velocity's.
    rank : int, optional
        Leading modes wanted: the truncated methods compute this many, the exact ones all.
    seed : int
        Seed of the randomized methods.
    scheduler : str or distributed.Client, optional
        ``"dask"`` only: the cluster (default: a local one).

    Attributes
    ----------
    modes_ : numpy.ndarray, shape (D, r)
        Orthonormal spatial modes over the field points.
    singular_values_ : numpy.ndarray, shape (r,)
    energy_fraction_ : numpy.ndarray, shape (r,)
        ``s_k**2 / sum(s**2)``.
    coefficients_ : numpy.ndarray, shape (M, r)
        Coefficients of the training snapshots (eq. 2.2).
    mean_ : numpy.ndarray, shape (D,)
        Subtracted mean (zeros without ``subtract_mean``).
    probe_modes_ : numpy.ndarray, shape (Dp, r)
        The modes extended to the surface probes (same layout as the field
        vector: components stack u then v).
    probe_mean_ : numpy.ndarray, shape (Dp,)
    probe_theta_ : numpy.ndarray, shape (S,)
    metric_ : numpy.ndarray, shape (D,), or None
        Diagonal of the inner product (weights over squared channel scales);
        None for the Euclidean one.
    channel_scales_ : numpy.ndarray, shape (C,)
    field_points_ : numpy.ndarray of complex, shape (P,)
        The field points the modes live on [m].
    no_slip_ : bool
        The training data are viscous with zero wall velocity (``attrs["no_slip"]``).
    method_ : str
        The decomposition used (``"auto"`` resolved).

    Examples
    --------
    >>> import numpy as np
    >>> import lateralline as ll
    >>> body = ll.make_body(ll.Scenario().body)
    >>> grid = ll.FieldGrid(-0.2, 0.2, -0.1, 0.1, nx=21, ny=11)
    >>> speed, alpha = np.meshgrid([0.2, 0.3], np.radians([-4, 0, 4]))   # six flow conditions [m/s], [rad]
    >>> lib = ll.generate_library(body, grid, speed.ravel(), alpha.ravel(), probe_theta=np.radians([160, 200]))
    >>> pod = ll.POD("components").fit(lib)
    >>> print(np.round(pod.energy_fraction_, 6))   # potential flow: two modes hold all the energy
    [0.992989 0.007011]
    """

    def __init__(self, formulation="components", *, subtract_mean=False, method="auto", weighted=True, channel_scales=None,
                 rank=None, seed=0, scheduler=None):
        if formulation not in FORMULATIONS:
            raise ConfigError(f"unknown POD formulation {formulation!r}; use one of {FORMULATIONS}")
        if method not in METHODS:
            raise ConfigError(f"unknown POD method {method!r}; use one of {', '.join(repr(m) for m in METHODS)}")
        self.formulation = formulation
        self.subtract_mean = bool(subtract_mean)
        self.method = method
        self.rank = rank
        self.seed = seed
        self.scheduler = scheduler
        self.weighted = bool(weighted)
        if channel_scales is not None:
            channel_scales = np.asarray(channel_scales, dtype=float).ravel()
            if channel_scales.size != len(CHANNELS[formulation]) or np.any(~(channel_scales > 0)):
                raise ConfigError(
                    f"channel_scales must be {len(CHANNELS[formulation])} positive numbers for {CHANNELS[formulation]}, "
                    f"got {channel_scales.tolist()}"
                )
        self.channel_scales = channel_scales

    @property
    def n_channels(self):
        """Channels per point C of this formulation (2, 1 or 3)."""
        return len(CHANNELS[self.formulation])

    # ----------------------------------------------------------- vectors
    def field_vectors(self, u, v, p=None):
        """Snapshot vectors of this formulation from velocities (and pressures).

        Parameters
        ----------
        u, v : array_like, shape (..., P)
            Body-frame velocity components at P points [m/s].
        p : array_like, shape (..., P), optional
            Pressure [Pa]; needed by ``"joint"``, ignored otherwise.

        Returns
        -------
        numpy.ndarray, shape (..., D)
            ``[u, v]`` concatenated along the last axis (D = 2P) for
            ``"components"``, the local speed ``|u|`` (D = P) for ``"speed"``
            [m/s], ``[u, v, p]`` (D = 3P, physical units) for ``"joint"``.

        Raises
        ------
        ConfigError
            If ``"joint"`` is given no pressure.
        """
        # dask arrays (a snapshot store opened lazily) stay lazy: numpy's functions dispatch to them
        u, v = (a if hasattr(a, "__array_function__") else np.asarray(a) for a in (u, v))
        if self.formulation == "speed":
            return np.hypot(u, v)
        if self.formulation == "joint":
            if p is None:
                raise ConfigError("the joint (u, v, p) POD needs pressure snapshots; the snapshot set has no 'p'")
            return np.concatenate([u, v, np.asarray(p)], axis=-1)
        return np.concatenate([u, v], axis=-1)

    def speed_of(self, vectors):
        """Local speed [m/s] from formulation vectors, shape (..., D) -> (..., P)."""
        vectors = np.asarray(vectors)
        if self.formulation == "speed":
            return np.abs(vectors)
        p = vectors.shape[-1] // self.n_channels
        return np.hypot(vectors[..., :p], vectors[..., p : 2 * p])

    # --------------------------------------------------------------- fit
    def fit(self, snapshots: SnapshotSet):
        """Compute the modes of ``snapshots``; returns ``self``.

        Parameters
        ----------
        snapshots : SnapshotSet
            The training set; its ``weights`` define the inner product (if
            ``weighted``), its probes get the modes' extension.

        Returns
        -------
        POD
        """
        x = self.field_vectors(snapshots.u, snapshots.v, snapshots.p)  # (M, D)
        n_probes = snapshots.probe_theta.size
        if self.formulation == "joint" and n_probes and snapshots.probe_p is None:
            raise ConfigError("the joint (u, v, p) POD needs the probe pressure 'probe_p' of the snapshot set")
        xp = self.field_vectors(snapshots.probe_u, snapshots.probe_v,
                                snapshots.probe_p if snapshots.probe_p is not None else np.zeros_like(snapshots.probe_u))
        self.mean_ = np.asarray(x.mean(axis=0)) if self.subtract_mean else np.zeros(x.shape[1])
        self.probe_mean_ = xp.mean(axis=0) if self.subtract_mean else np.zeros(xp.shape[1])
        self.metric_ = self._metric(snapshots, x)
        centred = x - self.mean_ if self.subtract_mean else x  # no copy of a large matrix when nothing is subtracted
        root = None if self.metric_ is None else np.sqrt(self.metric_)
        dec = decompose((centred if root is None else centred * root).T, self.method, rank=self.rank, seed=self.seed,
                        scheduler=self.scheduler)
        modes, s, right = dec.modes, dec.singular_values, dec.right
        self.method_ = dec.method
        if root is not None:
            with np.errstate(divide="ignore"):
                modes = modes / np.where(root > 0, root, np.inf)[:, None]
            void = root == 0  # points without weight: the modes extended to them through the right vectors
            if void.any():
                modes[void] = (x[:, void] - self.mean_[void]).T @ right / s
        # deterministic signs: the largest-magnitude coefficient of each mode is positive
        coeffs = right * s
        idx = np.argmax(np.abs(coeffs), axis=0)
        sign = np.sign(coeffs[idx, np.arange(coeffs.shape[1])])
        sign[sign == 0] = 1.0
        self.modes_ = modes * sign
        self.singular_values_ = s
        self.coefficients_ = coeffs * sign
        total = dec.total_energy  # of every mode, also those a truncated method leaves out
        self.energy_fraction_ = s**2 / total if total > 0 else np.zeros_like(s)
        # extension to probes through the right singular vectors: exact for data in the span
        with np.errstate(divide="ignore", invalid="ignore"):
            ext = (xp - self.probe_mean_).T @ (right * sign) / np.where(s > 0, s, np.inf)
        self.probe_modes_ = ext
        self.probe_theta_ = np.asarray(snapshots.probe_theta, dtype=float)
        self.field_points_ = snapshots.points()
        self.no_slip_ = bool(snapshots.attrs.get("no_slip", False))
        return self

    def _metric(self, snapshots, x):
        """Diagonal of the inner product, or None for the Euclidean one."""
        c = self.n_channels
        p = x.shape[1] // c
        w = snapshots.weights if self.weighted and snapshots.weights is not None else None
        scales = self.channel_scales
        if scales is None and self.formulation == "joint":
            fluct = x - x.mean(axis=0)
            ww = np.ones(p) if w is None else w
            rms = [np.sqrt(np.sum(fluct[:, k * p : (k + 1) * p] ** 2 * ww) / max(np.sum(ww), 1e-300)) for k in range(c)]
            vel = np.sqrt(0.5 * (rms[0] ** 2 + rms[1] ** 2))
            scales = np.array([1.0, 1.0, rms[2] / vel if vel > 0 and rms[2] > 0 else 1.0])
        self.channel_scales_ = np.ones(c) if scales is None else np.asarray(scales, dtype=float)
        if w is None and scales is None:
            return None
        ww = np.ones(p) if w is None else np.asarray(w, dtype=float)
        return np.concatenate([ww / sk**2 for sk in self.channel_scales_])

    @property
    def n_available(self):
        """Number of modes computed."""
        return self.singular_values_.size

    def _check_modes(self, n_modes):
        if not 1 <= n_modes <= self.n_available:
            raise ConfigError(f"n_modes must be between 1 and {self.n_available}, got {n_modes!r}")

    def transform(self, vectors, n_modes):
        """Coefficients (eq. 2.2) of formulation vectors.

        Parameters
        ----------
        vectors : array_like, shape (..., D)
            Field vectors as built by :meth:`field_vectors` [m/s].
        n_modes : int
            Number O of leading modes to project on, between 1 and
            :attr:`n_available`.

        Returns
        -------
        numpy.ndarray, shape (..., n_modes)
            ``(vectors - mean_) @ modes_[:, :n_modes]`` [m/s, scaled by the
            vector length; see the module docstring], in the weighted inner
            product (``metric_``) when there is one.

        Raises
        ------
        ConfigError
            If ``n_modes`` is out of range.
        """
        self._check_modes(n_modes)
        if self.metric_ is None:
            return (np.asarray(vectors) - self.mean_) @ self.modes_[:, :n_modes]
        return ((np.asarray(vectors) - self.mean_) * self.metric_) @ self.modes_[:, :n_modes]

    def reconstruct(self, coefficients):
        """Field vectors (eq. 2.3) from coefficients, shape (..., O) -> (..., D)."""
        c = np.asarray(coefficients)
        return self.mean_ + c @ self.modes_[:, : c.shape[-1]].T

    def reconstruct_speed(self, coefficients):
        """Local speed [m/s] at the fluid points from coefficients, shape (..., O) -> (..., P)."""
        return self.speed_of(self.reconstruct(coefficients))

    def library_error(self, snapshots: SnapshotSet, n_modes):
        """Ē [%] of each training snapshot reconstructed with ``n_modes`` modes.

        Parameters
        ----------
        snapshots : SnapshotSet
            Snapshots on the fluid points the model was fitted on (usually
            the training set).
        n_modes : int
            Number of leading modes used, between 1 and :attr:`n_available`.

        Returns
        -------
        numpy.ndarray, shape (M,)
            Percent error (eq. 3.1) of the reconstructed local speed, per
            snapshot [%] (weighted mean over points for a weighted POD).
        """
        coeffs = self.transform(self.field_vectors(snapshots.u, snapshots.v, snapshots.p), n_modes)
        w = snapshots.weights if self.metric_ is not None and snapshots.weights is not None else None
        return percent_error(snapshots.speed_field, self.reconstruct_speed(coeffs), w)

    # ------------------------------------------------------------ probes
    def modes_at(self, theta, n_modes):
        """Affine velocity model at surface points, for the measurement model.

        Parameters
        ----------
        theta : array_like, shape (N,)
            Circle-plane polar angles [rad]; a probe of the snapshot set is used
            exactly, other angles are interpolated along the probe ring
            (periodic cubic spline).
        n_modes : int

        Returns
        -------
        numpy.ndarray, shape (N, C, 1 + n_modes)
            For each point and each channel (C = 2: u, v for ``components``;
            C = 1: speed for ``speed``; C = 3: u, v, p for ``joint``), the row
            ``[mean, modes]`` so that ``channel = row @ [1, c_1, ..., c_O]``.
        """
        self._check_modes(n_modes)
        theta = np.atleast_1d(np.asarray(theta, dtype=float))
        s = self.probe_theta_.size
        channels = self.n_channels
        table = np.concatenate([self.probe_mean_[:, None], self.probe_modes_[:, :n_modes]], axis=1)
        table = table.reshape(channels, s, 1 + n_modes).transpose(1, 0, 2)  # (S, C, 1+O)
        wrapped = np.mod(self.probe_theta_, 2 * np.pi)
        out = np.empty((theta.size, channels, 1 + n_modes))
        spline = None
        for i, t in enumerate(np.mod(theta, 2 * np.pi)):
            hit = np.flatnonzero(np.abs(np.angle(np.exp(1j * (wrapped - t)))) < 1e-9)
            if hit.size:
                out[i] = table[hit[0]]
                continue
            if spline is None:
                order = np.argsort(wrapped)
                tt, vals = wrapped[order], table[order]
                keep = np.concatenate([[True], np.diff(tt) > 1e-12])  # a sensor probe may repeat a ring probe
                tt, vals = tt[keep], vals[keep]
                if tt.size < 8:
                    raise GeometryError(
                        f"no surface probe at polar angle {np.degrees(t):.3f} deg and too few probes to interpolate"
                    )
                tt = np.append(tt, tt[0] + 2 * np.pi)
                vals = np.concatenate([vals, vals[:1]], axis=0)
                spline = CubicSpline(tt, vals, axis=0, bc_type="periodic")
            out[i] = spline(t if t >= tt[0] else t + 2 * np.pi)
        return out


    def modes_at_points(self, points, n_modes, neighbours=24):
        """Affine model of every channel at field points that need not be data points.

        Parameters
        ----------
        points : array_like of complex, shape (N,)
            Positions ``x + iy`` [m] in the fluid (e.g. velocity probes near the
            body).  A point within 1e-9 of a data point takes its values exactly.
        n_modes : int
            Number of modes O.
        neighbours : int
            Data points used around each target by the local thin-plate-spline
            interpolation (:func:`~lateralline.flow.scattered.interpolate_scattered`).

        Returns
        -------
        rows : numpy.ndarray, shape (N, C, 1 + n_modes)
            As :meth:`modes_at`: ``channel = row @ [1, c_1, ..., c_O]``.
        error : numpy.ndarray, shape (N, C, 1 + n_modes)
            The interpolation's error estimate per entry (leave-one-out at the
            data points nearest each target; 0 at data points), same units.
        """
        self._check_modes(n_modes)
        c = self.n_channels
        p = self.field_points_.size
        table = np.concatenate([self.mean_[:, None], self.modes_[:, :n_modes]], axis=1)  # (C P, 1+O)
        table = table.reshape(c, p, 1 + n_modes).transpose(1, 0, 2).reshape(p, c * (1 + n_modes))
        values, error = interpolate_scattered(self.field_points_, table, points, neighbours=neighbours)
        shape = (values.shape[0], c, 1 + n_modes)
        return values.reshape(shape), error.reshape(shape)


def select_n_modes(pod: POD, snapshots: SnapshotSet, *, ebar_target=None, energy_target=None, max_modes=10):
    """Smallest mode count meeting a target.

    Parameters
    ----------
    pod : POD
        A fitted model.
    snapshots : SnapshotSet
        The set on which Ē is evaluated (usually the training set).
    ebar_target : float, optional
        Largest acceptable mean Ē [%].
    energy_target : float, optional
        Smallest acceptable cumulative energy fraction, in (0, 1].
    max_modes : int
        Upper limit of the search.

    Returns
    -------
    int
        The mode count; ``max_modes`` (capped by the available modes) if the
        target is never met.
    """
    if (ebar_target is None) == (energy_target is None):
        raise ConfigError("give exactly one of ebar_target and energy_target")
    top = min(max_modes, pod.n_available)
    if energy_target is not None:
        if not 0 < energy_target <= 1:
            raise ConfigError(f"energy_target must be in (0, 1], got {energy_target!r}")
        cum = np.cumsum(pod.energy_fraction_)
        hits = np.flatnonzero(cum >= energy_target - 1e-12)
        return int(min(hits[0] + 1, top)) if hits.size else top
    if ebar_target <= 0:
        raise ConfigError(f"ebar_target must be positive, got {ebar_target!r} %")
    for k in range(1, top + 1):
        if np.mean(pod.library_error(snapshots, k)) <= ebar_target:
            return k
    return top
