"""Flow-field snapshots: the :class:`SnapshotSet` container and library generation.

A snapshot holds the body-frame velocity ``(u, v)`` [m/s] at the fluid points
of a regular field grid *and* at probe points on the body surface, for one
flow condition ``(Q, alpha)``.  Probes let the POD modes be evaluated exactly
where sensors sit (see :meth:`lateralline.pod.POD.modes_at`).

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


@dataclass(frozen=True, eq=False)
class SnapshotSet:
    """Velocity snapshots on a masked field grid and at surface probes.

    Parameters
    ----------
    speed, alpha : numpy.ndarray, shape (M,)
        Flow condition of each snapshot [m/s, rad].
    x, y : numpy.ndarray, shapes (nx,), (ny,)
        Field-grid coordinates [m].
    mask : numpy.ndarray of bool, shape (ny, nx)
        True at fluid points (inside the body is False).
    u, v : numpy.ndarray, shape (M, P)
        Velocity at the P fluid points, in row-major order of ``mask`` [m/s].
    probe_theta : numpy.ndarray, shape (S,)
        Circle-plane polar angles of the surface probes [rad].
    probe_u, probe_v : numpy.ndarray, shape (M, S)
        Velocity at the probes [m/s].
    attrs : dict
        Free-form metadata (body description, origin of the data).
    """

    speed: np.ndarray
    alpha: np.ndarray
    x: np.ndarray
    y: np.ndarray
    mask: np.ndarray
    u: np.ndarray
    v: np.ndarray
    probe_theta: np.ndarray
    probe_u: np.ndarray
    probe_v: np.ndarray
    attrs: dict = field(default_factory=dict)

    def __post_init__(self):
        m = self.speed.shape[0]
        p = int(self.mask.sum())
        if p == 0:
            raise ConfigError("the field grid leaves no fluid points (every point is inside the body)")
        checks = {
            "alpha": (self.alpha.shape, (m,)),
            "mask": (self.mask.shape, (self.y.size, self.x.size)),
            "u": (self.u.shape, (m, p)),
            "v": (self.v.shape, (m, p)),
            "probe_u": (self.probe_u.shape, (m, self.probe_theta.size)),
            "probe_v": (self.probe_v.shape, (m, self.probe_theta.size)),
        }
        for name, (got, want) in checks.items():
            if got != want:
                raise ModelFileError(f"snapshot array {name!r} has shape {got}, expected {want}")

    @property
    def n_snapshots(self):
        """Number of snapshots M."""
        return self.speed.shape[0]

    @property
    def n_points(self):
        """Number of fluid points P."""
        return self.u.shape[1]

    @property
    def speed_field(self):
        """Local speed ``|u|`` at the fluid points, shape (M, P) [m/s]."""
        return np.hypot(self.u, self.v)

    def points(self):
        """Fluid points as complex ``x + iy``, shape (P,) [m]."""
        grid = self.x[None, :] + 1j * self.y[:, None]
        return grid[self.mask]

    def to_image(self, values):
        """Scatter per-fluid-point values, shape (..., P), onto the grid, shape (..., ny, nx), NaN inside."""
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
