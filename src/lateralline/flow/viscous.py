"""A true flow from a viscous snapshot library: the field and the wall pressure at any (Q, alpha) inside it.

The library's cases sit on a (Q, alpha) lattice with holes (cases that did
not converge are left out).  :class:`ViscousTruth` interpolates between them
in *non-dimensional* form:

1. each case is scaled to ``u / Q``, ``v / Q`` and ``C_p = p / (rho Q^2 / 2)``
   (field and wall): in that form the Reynolds number is the only difference
   between speeds, and over the library's range (Re = Q c / nu ~ 4.8e4 to
   7.7e4 for the 19.2 cm foil) it changes the wall ``C_p`` by about 0.01;
2. at each library speed holding the query angle inside its converged alpha
   range, the non-dimensional case is linear in alpha between the two
   neighbouring angles;
3. between the two library speeds bracketing Q, linear in Q (in effect in
   Reynolds number); then scaled back by Q (velocity) and rho Q^2 / 2
   (pressure).

With a ``reference`` (the potential flow past the same body, a
:class:`~lateralline.flow.TrueFlow` on the library's fluid points and wall
probes) what is interpolated is the *viscous correction* to it, and the
reference is added back at the query angle: the potential flow carries the
part of the alpha dependence that linear weights get worst (the stagnation
point and the suction peak moving across the leading edge, where the
sensors are); leaving cases out halves the wall C_p error at the leading
edge that way (docs/results/viscous.md).

Piecewise-linear weights never overshoot (the stagnation point's C_p stays
at most 1) and reproduce a library case exactly at its own (Q, alpha); their
error between nodes is measured by leaving cases out
(:func:`leave_out_errors`).  A query outside the lattice's converged
coverage is refused (:meth:`ViscousTruth.coverage_error`): the truth never
extrapolates.
"""

from __future__ import annotations

import numpy as np

from .._docstrings import fill
from ..errors import ConfigError
from ..scenario import check_in_range
from .snapshots import SnapshotSet

__all__ = ["ViscousTruth", "leave_out_errors", "subset", "wall_projection", "along_wall"]
_ARGS = """
Parameters
----------
speed, alpha : float
    Q [m/s] and angle of attack [rad].
density : float, optional
    [kg/m^3]; default the library's.
"""

#: Library speeds closer than this are one node [m/s].
_SPEED_TOL = 1e-6
_ALPHA_TOL = 1e-9


def wall_projection(wall_z, wall_theta, points):
    """Nearest point of the closed wall polyline to each point: its surface parameter and distance.

    Parameters
    ----------
    wall_z : numpy.ndarray of complex, shape (S,)
        The wall, in order around the body [m].
    wall_theta : numpy.ndarray, shape (S,)
        Surface parameter of each wall point [rad], increasing around the wall.
    points : array_like of complex, shape (N,)
        [m]

    Returns
    -------
    theta : numpy.ndarray, shape (N,)
        Surface parameter of the nearest wall point, linear along its segment [rad].
    distance : numpy.ndarray, shape (N,)
        [m]
    """
    a = np.asarray(wall_z, dtype=complex)
    b = np.roll(a, -1)
    th_a = np.asarray(wall_theta, dtype=float)
    th_b = np.roll(th_a, -1)
    th_b = np.where(th_b < th_a, th_b + 2.0 * np.pi, th_b)  # the segment closing the wall
    z = np.atleast_1d(np.asarray(points, dtype=complex))[:, None]
    d = b - a
    t = np.clip(((z - a) * np.conj(d)).real / np.maximum(np.abs(d) ** 2, 1e-300), 0.0, 1.0)
    dist = np.abs(z - (a + t * d))
    k = np.argmin(dist, axis=1)
    rows = np.arange(z.shape[0])
    theta = th_a[k] + t[rows, k] * (th_b[k] - th_a[k])
    return np.mod(theta, 2.0 * np.pi), dist[rows, k]


def along_wall(probe_theta, values, theta):
    """Values at wall probes, interpolated (periodic, linear) to other surface parameters.

    Parameters
    ----------
    probe_theta : numpy.ndarray, shape (S,)
        Surface parameters of the probes [rad].
    values : numpy.ndarray, shape (..., S)
        One value per probe (leading axes: e.g. snapshots).
    theta : array_like, shape (N,)
        Where they are wanted [rad].

    Returns
    -------
    numpy.ndarray, shape (..., N)
    """
    two_pi = 2.0 * np.pi
    order = np.argsort(np.mod(probe_theta, two_pi))
    th = np.mod(probe_theta, two_pi)[order]
    v = np.asarray(values, dtype=float)[..., order]
    at = np.mod(np.atleast_1d(np.asarray(theta, dtype=float)), two_pi)
    flat = v.reshape(-1, v.shape[-1])
    out = np.array([np.interp(at, th, row, period=two_pi) for row in flat])
    return out.reshape(v.shape[:-1] + (at.size,))


class ViscousTruth:
    """The flow of a viscous library at any (Q, alpha) it covers, by non-dimensional piecewise-linear interpolation.

    Parameters
    ----------
    library : SnapshotSet
        Cases with ``speed`` [m/s], ``alpha`` [rad], a field grid, pressure
        ``p`` [Pa] (optional), wall probes ``probe_theta`` [rad] with
        ``probe_p`` [Pa] (optional) and ``probe_z`` [m].
    sensor_theta : array_like, shape (N,)
        Surface parameters of the sensors [rad], in the library's
        ``probe_theta`` convention; the wall pressure there is periodic
        linear interpolation between the two nearest wall probes.
    points : array_like of complex, shape (P,), optional
        Field points ``x + iy`` [m] at which :meth:`field` is returned;
        each must be one of the library's grid points (NaN where the library
        has no fluid there).  Default: the library's fluid points.
    density : float, optional
        [kg/m^3] of the library (``attrs["density_kg_m3"]``, else 1000).
    reference : TrueFlow, optional
        Potential flow past the same body built on ``library.points()`` and
        ``library.probe_theta``: interpolate the viscous correction to it
        (module docstring).  None: interpolate the viscous cases themselves.
    """

    def __init__(self, library: SnapshotSet, sensor_theta=(), points=None, density=None, reference=None):
        if library.speed is None or not library.is_structured:
            raise ConfigError("a viscous truth needs cases with flow parameters (speed, alpha) on a field grid")
        self.library = library
        self.density = float(library.attrs.get("density_kg_m3", 1000.0) if density is None else density)
        q = library.speed
        self._q = q
        self._a = library.alpha
        dyn = 0.5 * self.density * q**2
        self._u, self._v = library.u / q[:, None], library.v / q[:, None]
        self._cp = None if library.p is None else library.p / dyn[:, None]
        self._wall_cp = None if library.probe_p is None else library.probe_p / dyn[:, None]
        self.reference = reference
        self._last = None
        if reference is not None:
            for i, (qi, ai) in enumerate(zip(q, self._a)):
                u0, v0, cp0, wall0 = self._reference(qi, ai)
                self._u[i] -= u0
                self._v[i] -= v0
                if self._cp is not None:
                    self._cp[i] -= cp0
                if self._wall_cp is not None:
                    self._wall_cp[i] -= wall0
        self.speeds = np.unique(np.round(q / _SPEED_TOL) * _SPEED_TOL)
        self._nodes = []
        for s in self.speeds:
            idx = np.flatnonzero(np.abs(q - s) < 10 * _SPEED_TOL)
            order = idx[np.argsort(self._a[idx])]
            self._nodes.append((order, self._a[order]))
        self._select = None
        if points is not None:
            pts = np.asarray(points, dtype=complex).ravel()
            grid = np.full(library.mask.shape, -1)
            grid[library.mask] = np.arange(library.n_points)
            dx = np.abs(library.x[:, None] - pts.real[None, :])
            dy = np.abs(library.y[:, None] - pts.imag[None, :])
            ix, iy = dx.argmin(axis=0), dy.argmin(axis=0)
            tol = 1e-6 * max(np.ptp(library.x), np.ptp(library.y))
            if np.any(dx.min(axis=0) > tol) or np.any(dy.min(axis=0) > tol):
                raise ConfigError("the field points are not on the truth library's grid (use the same field grid)")
            self._select = grid[iy, ix]
        self.sensor_theta = np.atleast_1d(np.asarray(sensor_theta, dtype=float))

    def _reference(self, speed, alpha):
        """Non-dimensional reference flow (u/Q, v/Q, field C_p, wall C_p), zeros without a reference."""
        if self.reference is None:
            return 0.0, 0.0, 0.0, 0.0
        key = (float(speed), float(alpha))
        if self._last is not None and self._last[0] == key:  # field and sensors are sampled at the same (Q, alpha)
            return self._last[1]
        rho = self.density
        u, v = self.reference.field(speed, alpha)
        dyn = 0.5 * rho * speed**2
        out = u / speed, v / speed, self.reference.pressure_field(speed, alpha, rho) / dyn, self.reference.sensor_pressure(speed, alpha, rho) / dyn
        self._last = (key, out)
        return out

    @property
    def has_pressure(self):
        """True if the library has wall pressure (``probe_p``)."""
        return self._wall_cp is not None

    def alpha_range(self, speed):
        """The converged alpha range [rad] of the library speed nearest to ``speed`` [m/s] (lo, hi)."""
        k = int(np.argmin(np.abs(self.speeds - speed)))
        a = self._nodes[k][1]
        return float(a[0]), float(a[-1])

    def check_covers(self, speed, alpha_min, alpha_max, what="the flow"):
        """Refuse (Q, alpha) for alpha in [alpha_min, alpha_max] outside the library (the scenario's range check).

        Covered means: Q within the library speeds, and at both bracketing
        library speeds the converged angles span ``[alpha_min, alpha_max]``.

        Parameters
        ----------
        speed : float
            [m/s]
        alpha_min, alpha_max : float
            [rad]
        what : str
            What visits the angles, for the message (``"the motion"``, ``"control.alpha0_deg"``).

        Raises
        ------
        ConfigError
            Naming the setting, its value and what the library covers.
        """
        s = self.speeds
        lo, hi = -np.inf, np.inf
        if s[0] - _SPEED_TOL <= speed <= s[-1] + _SPEED_TOL:
            for k in self._bracket(speed)[0]:
                a = self._nodes[k][1]
                lo, hi = max(lo, a[0]), min(hi, a[-1])
        check_in_range(speed, np.degrees(alpha_min), np.degrees(alpha_max), what, (s[0], s[-1]),
                       (np.degrees(lo), np.degrees(hi)), source="the truth library's converged cases",
                       speed_hint="choose a speed the truth library covers", alpha_hint="choose angles the truth library covers")

    def coverage_error(self, speed, alpha_min, alpha_max):
        """The message of :meth:`check_covers`, or None if (Q, [alpha_min, alpha_max]) is covered.

        Parameters
        ----------
        speed : float
            [m/s]
        alpha_min, alpha_max : float
            [rad]

        Returns
        -------
        str or None
        """
        try:
            self.check_covers(speed, alpha_min, alpha_max)
        except ConfigError as exc:
            return str(exc)
        return None

    def _bracket(self, speed):
        s = self.speeds
        j = int(np.searchsorted(s, speed - _SPEED_TOL))
        if j < s.size and abs(s[j] - speed) <= _SPEED_TOL:
            return [j], [1.0]
        if j == 0 or j == s.size:
            raise ConfigError(f"Q = {speed:g} m/s is outside the truth library's speeds {s[0]:g} to {s[-1]:g} m/s")
        t = (speed - s[j - 1]) / (s[j] - s[j - 1])
        return [j - 1, j], [1.0 - t, t]

    def weights(self, speed, alpha):
        """Interpolation weights of the library cases at (Q, alpha).

        Parameters
        ----------
        speed : float
            [m/s]
        alpha : float
            [rad]

        Returns
        -------
        numpy.ndarray, shape (M,)
            Non-negative, summing to 1; at most four non-zero.

        Raises
        ------
        ConfigError
            If (Q, alpha) is outside the library's converged coverage.
        """
        self.check_covers(speed, alpha, alpha)
        w = np.zeros(self._q.size)
        for k, tq in zip(*self._bracket(speed)):
            idx, a = self._nodes[k]
            i = int(np.clip(np.searchsorted(a, alpha), 1, max(a.size - 1, 1)))
            if a.size == 1:
                w[idx[0]] += tq
                continue
            ta = float(np.clip((alpha - a[i - 1]) / (a[i] - a[i - 1]), 0.0, 1.0))
            w[idx[i - 1]] += tq * (1.0 - ta)
            w[idx[i]] += tq * ta
        return w

    def _pick(self, values):
        return values if self._select is None else np.where(self._select >= 0, values[..., np.maximum(self._select, 0)], np.nan)

    def field(self, speed, alpha):
        """Velocity at the field points.

        Parameters
        ----------
        speed, alpha : float
            Q [m/s] and angle of attack [rad].

        Returns
        -------
        u, v : numpy.ndarray, shape (P,)
            Body-frame velocity [m/s] (NaN where the library has no fluid point).
        """
        w = self.weights(speed, alpha)
        u0, v0, _, _ = self._reference(speed, alpha)
        return self._pick(speed * (w @ self._u + u0)), self._pick(speed * (w @ self._v + v0))

    def _dynamic_pressure(self, speed, density):
        """``rho Q^2 / 2`` [Pa] with the library's density unless one is given."""
        return 0.5 * (self.density if density is None else density) * speed**2

    @fill(flow=_ARGS)
    def pressure_field(self, speed, alpha, density=None):
        """Gauge pressure ``p - p_inf`` at the field points [Pa], shape (P,).

        {flow}

        Returns
        -------
        numpy.ndarray, shape (P,)
            [Pa], NaN where the library has no fluid point.

        Raises
        ------
        ConfigError
            If the library was saved without the field pressure ``p``.
        """
        if self._cp is None:
            raise ConfigError("the truth library has no field pressure 'p'")
        cp0 = self._reference(speed, alpha)[2]
        return self._pick(self._dynamic_pressure(speed, density) * (self.weights(speed, alpha) @ self._cp + cp0))

    @fill(flow=_ARGS)
    def wall_pressure(self, speed, alpha, theta, density=None):
        """Gauge pressure on the wall at surface parameters ``theta`` [rad] [Pa].

        {flow}
        theta : array_like, shape (N,)
            [rad], the library's ``probe_theta`` convention.

        Returns
        -------
        numpy.ndarray, shape (N,)

        Raises
        ------
        ConfigError
            If the library has no wall pressure.
        """
        if self._wall_cp is None:
            raise ConfigError("the truth library has no wall pressure ('surface_p' / 'probe_p'); pressure taps cannot read it")
        cp = self.weights(speed, alpha) @ self._wall_cp + self._reference(speed, alpha)[3]
        return self._dynamic_pressure(speed, density) * along_wall(self.library.probe_theta, cp, theta)

    @fill(flow=_ARGS)
    def sensor_pressure(self, speed, alpha, density=None):
        """Gauge pressure at the sensors (as :meth:`TrueFlow.sensor_pressure`).

        {flow}

        Returns
        -------
        numpy.ndarray, shape (N,)
            ``p - p_inf`` [Pa], the library's wall pressure interpolated to
            (Q, alpha) and along the wall to each sensor.
        """
        return self.wall_pressure(speed, alpha, self.sensor_theta, density)


def leave_out_errors(library: SnapshotSet, groups, density=None, reference=None):
    """Interpolation error of the truth at held-out cases: rebuild without each group, compare at its cases.

    Parameters
    ----------
    library : SnapshotSet
        All cases.
    groups : sequence of sequence of int
        Case indices held out together (e.g. a case and its mirror image,
        which would otherwise leak it back).
    density : float, optional
        [kg/m^3]; default the library's.
    reference : TrueFlow, optional
        As for :class:`ViscousTruth` (on the library's points and probes).

    Returns
    -------
    list of dict
        Per held-out case: ``speed`` [m/s], ``alpha_deg``, ``wall_cp_rms``
        and ``wall_cp_max`` (wall C_p error), ``ebar`` (Ē of the speed field
        [%]), ``field_cp_rms`` (field C_p error) and ``skipped`` (the reason
        when the rest does not cover it, else None).
    """
    out = []
    for group in groups:
        keep = np.setdiff1d(np.arange(library.n_snapshots), group)
        sub = subset(library, keep)
        truth = ViscousTruth(sub, density=density, reference=reference)
        rho = truth.density
        for i in group:
            q, a = float(library.speed[i]), float(library.alpha[i])
            why = truth.coverage_error(q, a, a)  # the rest must cover it: the truth never extrapolates
            row = {"speed": q, "alpha_deg": float(np.degrees(a)), "skipped": why}
            if why is None:
                dyn = 0.5 * rho * q * q
                u, v = truth.field(q, a)
                s_true = np.hypot(library.u[i], library.v[i])
                rel = np.abs(np.hypot(u, v) - s_true) / np.where(s_true > 0, s_true, np.nan)
                row["ebar"] = float(100.0 * np.nanmean(rel))
                if truth.has_pressure:
                    err = (truth.wall_pressure(q, a, library.probe_theta) - library.probe_p[i]) / dyn
                    row["wall_cp_rms"], row["wall_cp_max"] = float(np.sqrt(np.mean(err**2))), float(np.max(np.abs(err)))
                if library.p is not None:
                    row["field_cp_rms"] = float(np.sqrt(np.mean(((truth.pressure_field(q, a) - library.p[i]) / dyn) ** 2)))
            out.append(row)
    return out


def subset(library: SnapshotSet, index) -> SnapshotSet:
    """The cases ``index`` of a library (same grid and probes).

    Parameters
    ----------
    library : SnapshotSet
    index : array_like of int, shape (K,)

    Returns
    -------
    SnapshotSet
    """
    i = np.asarray(index, dtype=int)
    take = lambda a: None if a is None else a[i]  # noqa: E731
    return SnapshotSet(
        speed=take(library.speed), alpha=take(library.alpha), x=library.x, y=library.y, mask=library.mask,
        u=library.u[i], v=library.v[i], p=take(library.p), probe_theta=library.probe_theta, probe_u=library.probe_u[i],
        probe_v=library.probe_v[i], probe_p=take(library.probe_p), probe_z=library.probe_z, probe_arc=library.probe_arc,
        times=take(library.times), weights=library.weights, attrs=dict(library.attrs),
    )
