"""Flow-field snapshots: the :class:`SnapshotSet` container and library generation.

A snapshot holds the body-frame velocity ``(u, v)`` [m/s] (and optionally the
pressure [Pa]) at the fluid points, structured (a regular grid with a mask) or
scattered (CFD cell centres, PIV vectors), *and* at probe points on the body
surface, for one flow condition ``(Q, alpha)`` and/or one time.  Probes let the
POD modes be evaluated exactly where sensors sit (see
:meth:`lateralline.pod.POD.modes_at`).

No file I/O here: :mod:`lateralline.io.netcdf` reads and writes snapshot sets.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..bodies import Body
from ..errors import ConfigError, ModelFileError
from .potential import basis_fields, combine_basis, surface_complex_velocity

__all__ = ["FieldGrid", "SnapshotSet", "parameter_grid", "generate_library", "default_field_grid"]


@dataclass(frozen=True)
class FieldGrid:
    """A regular grid of field points in the body frame.

    Parameters
    ----------
    x_min, x_max, y_min, y_max : float
        Extent [m].
    nx, ny : int
        Number of points along x and y.

    Examples
    --------
    >>> import lateralline as ll
    >>> grid = ll.FieldGrid(-0.2, 0.2, -0.1, 0.1, nx=5, ny=3)
    >>> print(grid.x, grid.y)
    [-0.2 -0.1  0.   0.1  0.2] [-0.1  0.   0.1]
    """

    x_min: float
    x_max: float
    y_min: float
    y_max: float
    nx: int
    ny: int

    def __post_init__(self):
        if not (self.x_max > self.x_min and self.y_max > self.y_min):
            raise ConfigError(
                f"field grid extent is empty: x [{self.x_min}, {self.x_max}] m, "
                f"y [{self.y_min}, {self.y_max}] m"
            )
        if self.nx < 2 or self.ny < 2:
            raise ConfigError(f"field grid needs at least 2x2 points, got nx={self.nx}, ny={self.ny}")

    @property
    def x(self):
        """Grid abscissae, shape (nx,) [m]."""
        return np.linspace(self.x_min, self.x_max, self.nx)

    @property
    def y(self):
        """Grid ordinates, shape (ny,) [m]."""
        return np.linspace(self.y_min, self.y_max, self.ny)

    def points(self):
        """All grid points as complex ``x + iy``, shape (ny, nx) [m]."""
        return self.x[None, :] + 1j * self.y[:, None]


def default_field_grid(body: Body, nx=141, ny=71):
    """The default grid: ``[-L, L] x [-L/2, L/2]`` around the body (L = chord or diameter).

    For the circle the grid is ``[-2D, 2D] x [-D, D]`` so that it extends a
    similar number of body radii (the thesis does not state its grid).

    Parameters
    ----------
    body : ConformalBody
        Supplies the characteristic length ``L = body.length`` [m] and whether
        it is a foil (``kutta``) or a circle.
    nx, ny : int
        Number of points along x and y.

    Returns
    -------
    FieldGrid
        Grid centred on the origin of the body frame [m].
    """
    half = body.length if body.kutta else 2.0 * body.length
    return FieldGrid(-half, half, -0.5 * half, 0.5 * half, nx, ny)


def parameter_grid(speed_min=0.2, speed_max=0.4, speed_step=0.02, alpha_min_deg=-20.0, alpha_max_deg=20.0, alpha_step_deg=2.0):
    """Flow conditions of a library: the full grid over speed and angle of attack.

    Both ends of each range are included (up to rounding of the steps).

    Parameters
    ----------
    speed_min, speed_max : float
        Smallest and largest free-stream speed [m/s]; positive, with
        ``speed_max >= speed_min``.
    speed_step : float
        Speed increment [m/s], positive.
    alpha_min_deg, alpha_max_deg : float
        Smallest and largest angle of attack [deg], with
        ``alpha_max_deg >= alpha_min_deg``.
    alpha_step_deg : float
        Angle-of-attack increment [deg], positive.

    Returns
    -------
    speed : numpy.ndarray, shape (M,)
        [m/s], speed varying slowest.
    alpha : numpy.ndarray, shape (M,)
        [rad].

    Raises
    ------
    ConfigError
        If a speed is not positive, a range is reversed or a step is not positive.
    """
    for name, value in (("speed_min_m_s", speed_min), ("speed_max_m_s", speed_max)):
        if not np.isfinite(value) or value <= 0:
            raise ConfigError(f"library.{name} must be a positive speed, got {value!r} m/s")
    if speed_max < speed_min:
        raise ConfigError(f"library.speed_max_m_s ({speed_max}) is below library.speed_min_m_s ({speed_min})")
    if alpha_max_deg < alpha_min_deg:
        raise ConfigError(f"library.alpha_max_deg ({alpha_max_deg}) is below alpha_min_deg ({alpha_min_deg})")
    if speed_step <= 0 or alpha_step_deg <= 0:
        raise ConfigError(f"library steps must be positive, got speed_step={speed_step}, alpha_step_deg={alpha_step_deg}")
    q = np.arange(speed_min, speed_max + 1e-9 * speed_max, speed_step)
    a = np.arange(alpha_min_deg, alpha_max_deg + 1e-9 * max(1.0, abs(alpha_max_deg)), alpha_step_deg)
    qq, aa = np.meshgrid(q, np.radians(a), indexing="ij")
    return qq.ravel(), aa.ravel()


def _as_array(name, value, dtype=float):
    if hasattr(value, "__array_function__") and hasattr(value, "dtype") and not isinstance(value, np.ndarray):
        # a lazy array (dask, from a store opened by lateralline.io.open_snapshots_lazy): kept lazy, numpy dispatches to it
        if value.dtype.kind not in "biuf":
            raise ModelFileError(f"snapshot array {name!r} is not numeric: dtype {value.dtype}")
        return value if value.dtype == dtype else value.astype(dtype)
    try:
        return np.asarray(value, dtype=dtype)
    except (TypeError, ValueError) as exc:
        raise ModelFileError(f"snapshot array {name!r} is not numeric: {exc}") from None


@dataclass(frozen=True, eq=False)
class SnapshotSet:
    """Flow snapshots at field points (a masked regular grid or scattered points) and at surface probes.

    Give the field points either as a regular grid (``x``, ``y`` and
    optionally ``mask``; :meth:`to_image` then draws per-point values) or as
    scattered ``field_points`` (CFD cell centres, spectral-element nodes, PIV
    vectors; no image).  Each snapshot has a flow condition (``speed``,
    ``alpha``) and/or a time (``times``).  Every array is validated at
    construction; a wrong shape raises one error that names the array.

    Parameters
    ----------
    u, v : numpy.ndarray, shape (M, P)
        Body-frame velocity at the P field points [m/s] (row-major order of
        ``mask`` on a grid).
    speed, alpha : numpy.ndarray, shape (M,), optional
        Flow condition of each snapshot: free-stream speed [m/s] and angle of
        attack [rad].  Both or neither.
    x, y : numpy.ndarray, shapes (nx,), (ny,), optional
        Field-grid coordinates [m] (structured points).
    mask : numpy.ndarray of bool, shape (ny, nx), optional
        True at fluid points (inside the body is False); all True by default.
    probe_theta : numpy.ndarray, shape (S,), optional
        Surface parameter of the probes on the body [rad]: the circle-plane
        polar angle of a conformal body, 2 pi times the arc-length fraction
        otherwise.  No probes by default.
    probe_u, probe_v : numpy.ndarray, shape (M, S), optional
        Velocity at the probes [m/s] (zeros on a no-slip wall).
    attrs : dict, optional
        Metadata: ``source``, ``body``, ``no_slip`` (True for viscous data
        whose wall velocity is zero), ``density_kg_m3``...
    field_points : numpy.ndarray, shape (P,) complex or (P, 2), optional
        Scattered field points ``x + iy`` [m] (instead of a grid).
    weights : numpy.ndarray, shape (P,), optional
        Quadrature weight of each field point [m^2 in 2-D]: cell areas or a
        mass-matrix diagonal; they define the POD inner product.
    p : numpy.ndarray, shape (M, P), optional
        Pressure at the field points [Pa], relative to the free stream.
    times : numpy.ndarray, shape (M,), optional
        Time of each snapshot [s], increasing.
    probe_p : numpy.ndarray, shape (M, S), optional
        Pressure at the probes [Pa] (same reference as ``p``).
    probe_z : numpy.ndarray of complex, shape (S,), optional
        Probe positions ``x + iy`` [m] (e.g. wall face centres).
    probe_arc : numpy.ndarray, shape (S,), optional
        Arc length of each probe along the wall from its start [m].

    Examples
    --------
    >>> import numpy as np
    >>> import lateralline as ll
    >>> body = ll.make_body(ll.Scenario().body)
    >>> grid = ll.FieldGrid(-0.2, 0.2, -0.1, 0.1, nx=21, ny=11)
    >>> speed, alpha = np.meshgrid([0.2, 0.3], np.radians([-4, 0, 4]))   # six flow conditions [m/s], [rad]
    >>> lib = ll.generate_library(body, grid, speed.ravel(), alpha.ravel(), probe_theta=np.radians([160, 200]))
    >>> print(lib.u.shape, np.degrees(lib.alpha))
    (6, 222) [-4. -4.  0.  0.  4.  4.]
    """

    speed: np.ndarray | None = None
    alpha: np.ndarray | None = None
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    mask: np.ndarray | None = None
    u: np.ndarray | None = None
    v: np.ndarray | None = None
    probe_theta: np.ndarray | None = None
    probe_u: np.ndarray | None = None
    probe_v: np.ndarray | None = None
    attrs: dict = field(default_factory=dict)
    field_points: np.ndarray | None = None
    weights: np.ndarray | None = None
    p: np.ndarray | None = None
    times: np.ndarray | None = None
    probe_p: np.ndarray | None = None
    probe_z: np.ndarray | None = None
    probe_arc: np.ndarray | None = None

    def __post_init__(self):
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731 (frozen)
        for name in ("u", "v"):
            if getattr(self, name) is None:
                raise ModelFileError(f"snapshot array {name!r} is missing")
            put(name, _as_array(name, getattr(self, name)))
            if getattr(self, name).ndim != 2:
                raise ModelFileError(f"snapshot array {name!r} has shape {getattr(self, name).shape}, expected (M, P)")
        m, p = self.u.shape
        structured = self.x is not None or self.y is not None or self.mask is not None
        if structured == (self.field_points is not None):
            raise ModelFileError("a snapshot set needs either a grid (x, y, mask) or scattered field_points, not both or neither")
        if structured:
            if self.x is None or self.y is None:
                raise ModelFileError("snapshot array 'x' and 'y' are both needed for a grid")
            put("x", _as_array("x", self.x).ravel())
            put("y", _as_array("y", self.y).ravel())
            mask = np.ones((self.y.size, self.x.size), bool) if self.mask is None else np.asarray(self.mask, bool)
            put("mask", mask)
            if mask.shape == (self.y.size, self.x.size) and not mask.any():
                raise ConfigError("the field grid leaves no fluid points (every point is inside the body)")
        else:
            pts = np.asarray(self.field_points)
            if pts.dtype.kind != "c":
                pts = _as_array("field_points", pts)
                if pts.ndim != 2 or pts.shape[1] != 2:
                    raise ModelFileError(f"snapshot array 'field_points' has shape {pts.shape}, expected (P,) complex or (P, 2)")
                pts = pts[:, 0] + 1j * pts[:, 1]
            put("field_points", pts.astype(complex).ravel())
        if (self.speed is None) != (self.alpha is None):
            raise ModelFileError("snapshot arrays 'speed' and 'alpha' go together: give both or neither")
        for name in ("speed", "alpha", "times", "weights", "probe_arc"):
            if getattr(self, name) is not None:
                put(name, _as_array(name, getattr(self, name)))
        s = 0 if self.probe_theta is None else np.size(self.probe_theta)
        put("probe_theta", np.zeros(0) if self.probe_theta is None else _as_array("probe_theta", self.probe_theta).ravel())
        for name in ("probe_u", "probe_v"):
            put(name, np.zeros((m, s)) if getattr(self, name) is None else _as_array(name, getattr(self, name)))
        for name in ("p", "probe_p"):
            if getattr(self, name) is not None:
                put(name, _as_array(name, getattr(self, name)))
        if self.probe_z is not None:
            put("probe_z", np.asarray(self.probe_z).astype(complex).ravel())
        checks = {
            "speed": (m,), "alpha": (m,), "times": (m,), "v": (m, p), "p": (m, p), "weights": (p,),
            "probe_u": (m, s), "probe_v": (m, s), "probe_p": (m, s), "probe_z": (s,), "probe_arc": (s,),
        }
        if structured:
            checks["mask"] = (self.y.size, self.x.size)
        for name, want in checks.items():
            value = getattr(self, name)
            if value is not None and value.shape != want:
                raise ModelFileError(f"snapshot array {name!r} has shape {value.shape}, expected {want}")
        want_p = int(self.mask.sum()) if structured else self.field_points.size
        if p != want_p:
            where = "fluid points of the mask" if structured else "field_points"
            raise ModelFileError(f"snapshot array 'u' has shape {self.u.shape}, expected ({m}, {want_p}) for the {want_p} {where}")
        if self.weights is not None and (np.any(~np.isfinite(self.weights)) or np.any(self.weights < 0)):
            raise ModelFileError("snapshot array 'weights' must hold finite non-negative quadrature weights")

    @property
    def n_snapshots(self):
        """Number of snapshots M."""
        return self.u.shape[0]

    @property
    def n_points(self):
        """Number of fluid points P."""
        return self.u.shape[1]

    @property
    def is_structured(self):
        """True for points on a regular grid (:meth:`to_image` works)."""
        return self.field_points is None

    @property
    def has_pressure(self):
        """True if the field pressure ``p`` is given."""
        return self.p is not None

    @property
    def speed_field(self):
        """Local speed ``|u|`` at the fluid points, shape (M, P) [m/s]."""
        return np.hypot(self.u, self.v)

    def points(self):
        """Fluid points as complex ``x + iy``, shape (P,) [m]."""
        if self.field_points is not None:
            return self.field_points
        grid = self.x[None, :] + 1j * self.y[:, None]
        return grid[self.mask]

    def to_image(self, values):
        """Scatter per-fluid-point values, shape (..., P), onto the grid, shape (..., ny, nx), NaN inside.

        Parameters
        ----------
        values : array_like, shape (..., P)
            One value per fluid point.

        Returns
        -------
        numpy.ndarray, shape (..., ny, nx)

        Raises
        ------
        ConfigError
            For scattered points, which have no image.
        """
        if not self.is_structured:
            raise ConfigError("scattered snapshot points have no image grid; interpolate them onto a grid first")
        values = np.asarray(values)
        out = np.full(values.shape[:-1] + self.mask.shape, np.nan, dtype=values.dtype if values.dtype.kind == "c" else float)
        out[..., self.mask] = values
        return out


def generate_library(body: Body, grid: FieldGrid, speed, alpha, probe_theta, circulation=0.0):
    """Potential-flow snapshots over the given flow conditions.

    Parameters
    ----------
    body : ConformalBody
    grid : FieldGrid
    speed, alpha : array_like, shape (M,)
        Flow conditions [m/s, rad].
    probe_theta : array_like, shape (S,)
        Polar angles of the surface probes [rad].
    circulation : float
        Fixed circulation for a body without a trailing edge [m^2/s].

    Returns
    -------
    SnapshotSet

    Examples
    --------
    >>> import numpy as np
    >>> import lateralline as ll
    >>> body = ll.make_body(ll.Scenario().body)
    >>> grid = ll.FieldGrid(-0.2, 0.2, -0.1, 0.1, nx=21, ny=11)
    >>> speed, alpha = np.meshgrid([0.2, 0.3], np.radians([-4, 0, 4]))   # six flow conditions [m/s], [rad]
    >>> lib = ll.generate_library(body, grid, speed.ravel(), alpha.ravel(), probe_theta=np.radians([160, 200]))
    >>> print(lib.n_snapshots, "snapshots of", lib.n_points, "fluid points")
    6 snapshots of 222 fluid points
    """
    speed = np.asarray(speed, dtype=float)
    alpha = np.asarray(alpha, dtype=float)
    if np.any(~np.isfinite(speed)) or np.any(speed < 0):
        raise ConfigError(f"flow speeds must be non-negative, got min {speed.min()!r} m/s")
    pts = grid.points()
    mask = ~body.contains(pts)
    if not mask.any():
        raise ConfigError("the field grid leaves no fluid points (every point is inside the body)")
    probe_theta = np.asarray(probe_theta, dtype=float)
    w = combine_basis(basis_fields(body, pts[mask]), speed, alpha, circulation)
    wp = surface_complex_velocity(body, probe_theta, speed, alpha, circulation)
    return SnapshotSet(
        speed=speed, alpha=alpha, x=grid.x, y=grid.y, mask=mask, u=w.real, v=-w.imag,
        probe_theta=probe_theta, probe_u=wp.real, probe_v=-wp.imag,
        attrs={"source": "potential flow", "body": body.name, "circulation": float(circulation)},
    )
