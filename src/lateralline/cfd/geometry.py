"""Body outlines for the CFD meshes: checks, resampling and a few standard shapes.

An outline is a closed polygon in the body frame [m] (x from head to tail),
given as a complex array ``x + iy`` or an ``(N, 2)`` array, the closing point
not repeated (a repeated one is dropped). Everything here works on plain
numpy arrays so that the CFD code does not depend on the package's body types.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from lateralline.bodies.contour import _find_crossing
from lateralline.errors import GeometryError

__all__ = [
    "as_outline",
    "polygon_area",
    "polygon_centroid",
    "resample_outline",
    "circle_outline",
    "joukowski_outline",
    "naca4_outline",
    "read_outline",
    "points_inside",
]


def polygon_area(xy):
    """Signed area of a closed polygon (shoelace formula).

    Parameters
    ----------
    xy : ndarray, shape (N, 2)
        Vertices [m], closing point not repeated.

    Returns
    -------
    float
        Area [m^2]; positive for a counter-clockwise polygon.
    """
    x, y = xy[:, 0], xy[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def polygon_centroid(xy):
    """Area centroid of a closed polygon.

    Parameters
    ----------
    xy : ndarray, shape (N, 2)
        Vertices [m], closing point not repeated, non-zero area.

    Returns
    -------
    ndarray, shape (2,)
        Centroid (x, y) [m].
    """
    x, y = xy[:, 0], xy[:, 1]
    xn, yn = np.roll(x, -1), np.roll(y, -1)
    cr = x * yn - xn * y
    a = 0.5 * cr.sum()
    return np.array([((x + xn) * cr).sum(), ((y + yn) * cr).sum()]) / (6.0 * a)


def as_outline(outline, name="outline"):
    """Check an outline and return it as a counter-clockwise ``(N, 2)`` array.

    Parameters
    ----------
    outline : array_like, complex shape (N,) or real shape (N, 2)
        Closed polygon [m] in the body frame; either orientation (a clockwise
        one is reversed); the closing point may be repeated.
    name : str
        Name used in error messages.

    Returns
    -------
    ndarray, shape (N, 2)
        Counter-clockwise vertices, float64, closing point not repeated,
        consecutive duplicates removed.

    Raises
    ------
    GeometryError
        Fewer than 3 distinct points, non-finite values, zero area or a
        self-intersecting polygon.
    """
    arr = np.asarray(outline)
    if np.iscomplexobj(arr):
        arr = np.column_stack([arr.real, arr.imag]) if arr.ndim == 1 else arr
    arr = np.asarray(arr, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise GeometryError(f"{name}: expected a complex (N,) or real (N, 2) array of points, got shape {np.shape(outline)}")
    if not np.all(np.isfinite(arr)):
        raise GeometryError(f"{name}: outline has non-finite coordinates")
    keep = np.ones(len(arr), bool)
    keep[1:] = np.any(np.diff(arr, axis=0) != 0.0, axis=1)
    arr = arr[keep]
    if len(arr) > 1 and np.all(arr[0] == arr[-1]):
        arr = arr[:-1]
    if len(arr) < 3:
        raise GeometryError(f"{name}: outline needs at least 3 distinct points, got {len(arr)}")
    hit = _find_crossing(arr[:, 0] + 1j * arr[:, 1])
    if hit is not None:
        i, j = hit
        raise GeometryError(
            f"{name}: outline intersects itself (edge {i} at ({arr[i, 0]:.4g}, {arr[i, 1]:.4g}) m "
            f"crosses edge {j} at ({arr[j, 0]:.4g}, {arr[j, 1]:.4g}) m); it cannot be meshed")
    area = polygon_area(arr)
    scale = np.ptp(arr, axis=0).max()
    if abs(area) <= 1e-12 * scale**2:
        raise GeometryError(f"{name}: outline encloses no area (area {area:.3g} m^2)")
    if area < 0:
        arr = arr[::-1].copy()
    return arr


def _arc(xy):
    seg = np.hypot(*np.diff(np.vstack([xy, xy[:1]]), axis=0).T)
    return np.concatenate([[0.0], np.cumsum(seg)])


def resample_outline(xy, n, sharp_te=False, length=None, spline=True, le_weight=1.0, te_weight=4.0):
    """Redistribute ``n`` wall nodes along an outline, denser where it is curved.

    The outline is interpolated in arc length (a periodic cubic spline for a
    smooth body; for a sharp trailing edge a non-periodic spline starting and
    ending at the trailing edge, so the corner is kept). Node density is
    ``1 + le_weight * sqrt(|curvature| * length)`` plus, for a sharp trailing
    edge, ``te_weight`` decaying over 2 % of the length from it.

    Parameters
    ----------
    xy : ndarray, shape (M, 2)
        Counter-clockwise outline [m] (see :func:`as_outline`).
    n : int
        Number of nodes wanted (>= 8).
    sharp_te : bool
        The body has a sharp trailing edge at its largest-``x`` vertex.
    length : float, optional
        Characteristic length L [m] (chord or diameter); default the ``x``
        extent.
    spline : bool
        Interpolate with a cubic spline (True) or along the straight edges.
    le_weight, te_weight : float
        Weights of the curvature and trailing-edge terms of the density.

    Returns
    -------
    ndarray, shape (n, 2)
        Counter-clockwise nodes [m]; with ``sharp_te`` node 0 is the trailing
        edge.
    """
    from scipy.interpolate import CubicSpline

    if n < 8:
        raise GeometryError(f"resample_outline: n = {n} wall nodes is too few (need >= 8)")
    length = float(np.ptp(xy[:, 0])) if length is None else float(length)
    if sharp_te:
        xy = np.roll(xy, -int(np.argmax(xy[:, 0])), axis=0)
    closed = np.vstack([xy, xy[:1]])
    s = _arc(xy)
    total = s[-1]
    if spline:
        cs = CubicSpline(s, closed, bc_type="not-a-knot" if sharp_te else "periodic")
    else:
        cs = None
    fine = np.linspace(0.0, total, max(20 * n, 4000))
    if cs is not None:
        d1, d2 = cs(fine, 1), cs(fine, 2)
        kappa = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) / np.maximum(np.hypot(*d1.T), 1e-300) ** 3
        kappa = np.convolve(np.minimum(kappa * length, 1e4), np.ones(9) / 9, mode="same")
        w = 1.0 + le_weight * np.sqrt(kappa)
    else:
        w = np.ones_like(fine)
    if sharp_te:
        dist = np.minimum(fine, total - fine)
        w = w + te_weight * np.exp(-dist / (0.02 * length))
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(fine))])
    targets = np.linspace(0.0, cum[-1], n + 1)[:-1]
    snew = np.interp(targets, cum, fine)
    if cs is not None:
        out = cs(snew)
    else:
        out = np.column_stack([np.interp(snew, s, closed[:, 0]), np.interp(snew, s, closed[:, 1])])
    return as_outline(out, "resampled outline")


def circle_outline(diameter=1.0, n=256, centre=(0.0, 0.0)):
    """A circle as a regular polygon.

    Parameters
    ----------
    diameter : float
        Diameter D [m].
    n : int
        Number of vertices.
    centre : tuple of float
        Centre (x, y) [m].

    Returns
    -------
    ndarray, shape (n, 2)
        Counter-clockwise vertices [m], vertex 0 at the tail (largest x).
    """
    th = 2.0 * np.pi * np.arange(n) / n
    return np.column_stack([centre[0] + 0.5 * diameter * np.cos(th), centre[1] + 0.5 * diameter * np.sin(th)])


def joukowski_outline(chord=0.192, thickness=0.038, n=400):
    """Symmetric Joukowski foil ``z = zeta + a^2/zeta``, circle centre ``-eps a``, radius ``a(1+eps)``.

    ``(a, eps)`` are solved so that the foil has the given chord and maximum
    thickness; the frame is that of the map (trailing edge at ``z = 2a``).

    Parameters
    ----------
    chord : float
        Chord c [m].
    thickness : float
        Maximum thickness [m] (0 < thickness < chord).
    n : int
        Vertices (uniform in the circle-plane angle).

    Returns
    -------
    xy : ndarray, shape (n, 2)
        Counter-clockwise vertices [m], vertex 0 the trailing edge (a cusp).
    a : float
        Map parameter [m].
    eps : float
        Thickness parameter (dimensionless).
    """
    from scipy.optimize import brentq

    if not 0.0 < thickness < chord:
        raise GeometryError(f"joukowski_outline: thickness {thickness!r} m must be between 0 and the chord {chord!r} m")
    th = np.linspace(0.0, 2.0 * np.pi, 4001)

    def shape(a, eps):
        zeta = -eps * a + a * (1.0 + eps) * np.exp(1j * th)
        z = zeta + a * a / zeta
        return np.ptp(z.real), np.ptp(z.imag)

    eps = brentq(lambda e: shape(1.0, e)[1] / shape(1.0, e)[0] - thickness / chord, 1e-6, 5.0, xtol=1e-14)
    a = chord / shape(1.0, eps)[0]
    t = 2.0 * np.pi * np.arange(n) / n
    zeta = -eps * a + a * (1.0 + eps) * np.exp(1j * t)
    z = zeta + a * a / zeta
    return np.column_stack([z.real, z.imag]), float(a), float(eps)


def naca4_outline(code="0012", chord=1.0, n_side=201, closed_te=True):
    """NACA 4-digit section (:func:`lateralline.bodies.naca4`) as a mesher's outline, leading edge at the origin.

    Parameters
    ----------
    code : str
        Four digits, optionally prefixed by "NACA" (e.g. "NACA0012", "2412").
    chord : float
        Chord [m].
    n_side : int
        Points per surface (cosine spacing in x).
    closed_te : bool
        Use the x^4 coefficient -0.1036 (sharp, closed trailing edge) instead
        of the standard -0.1015 (small blunt trailing edge).

    Returns
    -------
    ndarray, shape (2 n_side - 2, 2)
        Counter-clockwise vertices [m] from the trailing edge over the upper
        surface (closing point not repeated; ``2 n_side - 1`` with an open
        trailing edge).
    """
    from lateralline.bodies.contour import naca4

    z = np.asarray(naca4(code, closed_te=closed_te, n_side=int(n_side)).points, dtype=complex) * float(chord)
    if closed_te and abs(z[-1] - z[0]) <= 1e-12 * float(chord):
        z = z[:-1]
    return np.column_stack([z.real, z.imag])


def read_outline(path):
    """Read an outline from a text file of ``x y`` (or ``x,y``) rows.

    Lines that do not start with two numbers (a Selig-style title, a CSV
    header, ``#`` comments) are skipped.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    ndarray, shape (N, 2)
        Points as read [m] (not yet checked: pass to :func:`as_outline`).

    Raises
    ------
    GeometryError
        The file is missing or has fewer than 3 coordinate rows.
    """
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise GeometryError(f"cannot read outline file {str(p)!r}: {exc.strerror or exc}") from None
    rows = []
    num = re.compile(r"^\s*([-+]?[\d.]+(?:[eE][-+]?\d+)?)[\s,;]+([-+]?[\d.]+(?:[eE][-+]?\d+)?)")
    for line in text.splitlines():
        mm = num.match(line)
        if mm:
            try:
                rows.append((float(mm.group(1)), float(mm.group(2))))
            except ValueError:
                continue
    if len(rows) < 3:
        raise GeometryError(f"outline file {str(p)!r} has {len(rows)} coordinate rows; need at least 3 'x y' rows")
    return np.array(rows)


def points_inside(xy, px, py):
    """Which points lie inside a closed polygon.

    Parameters
    ----------
    xy : ndarray, shape (N, 2)
        Polygon vertices [m].
    px, py : ndarray, shape (M,)
        Query points [m].

    Returns
    -------
    ndarray of bool, shape (M,)
        True inside the polygon.
    """
    from matplotlib.path import Path as MplPath

    return MplPath(np.vstack([xy, xy[:1]]), closed=True).contains_points(np.column_stack([np.ravel(px), np.ravel(py)]))
