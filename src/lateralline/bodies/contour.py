"""Closed 2-D body contours: reading, generating, checking and resampling.

A :class:`Contour` is a closed polygon traversed **counter-clockwise**,
starting at the trailing edge (or, for a blunt body, at its tail: the point
of largest ``x``), in the body frame of the rest of the library (``x`` from
head to tail).  Sources:

* coordinate files (:func:`read_contour`): the Selig airfoil format (a name
  line, then ``x y`` from the trailing edge over the upper surface to the
  leading edge and back along the lower surface), the Lednicer format (a name
  line, the point counts of the two surfaces, then each surface from leading
  to trailing edge) and plain CSV or whitespace columns of ``x, y`` (an
  optional header line, ``#`` comments);
* NACA 4-digit designations (:func:`naca4`);
* the built-in bodies of :mod:`lateralline.bodies.conformal` (:func:`from_conformal`);
* :func:`load_contour` resolves any of these from a string.

Checking (:func:`make_contour`): consecutive repeated points are dropped and a
clockwise contour is reversed (both unambiguous); a contour whose ends are far
apart (open), that crosses itself, or that has too few points or no area is
rejected with a :class:`~lateralline.errors.GeometryError` that names the
problem.  A small gap between the ends at a wedge-shaped tail (up to
:data:`MAX_TE_GAP` of the chord) is kept as a blunt trailing edge, as in most
published airfoil files; the panel method applies its Kutta condition there.

:meth:`Contour.resample` puts a chosen number of panel nodes on a cubic
spline through the points: cosine spacing on each side (clustered at both
edges) when there is a trailing edge, uniform arc length otherwise.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from ..errors import GeometryError
from .conformal import circle, joukowski_foil

__all__ = [
    "Contour", "make_contour", "read_contour", "naca4", "from_conformal", "load_contour",
    "NACA_TE_OPEN", "NACA_TE_CLOSED", "MAX_TE_GAP",
]

#: x^4 coefficient of the standard NACA thickness formula (finite trailing-edge thickness).
NACA_TE_OPEN = -0.1015
#: x^4 coefficient that closes the trailing edge (thickness exactly 0 at x = 1).
NACA_TE_CLOSED = -0.1036
#: Largest trailing-edge gap kept as a blunt trailing edge, as a fraction of the chord.
MAX_TE_GAP = 0.05
#: Largest interior angle [deg] of a corner taken as a sharp trailing edge.
MAX_TE_ANGLE_DEG = 90.0


@dataclass(frozen=True, eq=False)
class Contour:
    """A checked closed contour, counter-clockwise, starting at the tail.

    Parameters
    ----------
    points : numpy.ndarray of complex, shape (n + 1,)
        ``x + iy``.  With ``te_gap == 0`` the last point repeats the first;
        with a blunt trailing edge the last point is the lower trailing-edge
        corner and the gap segment back to the first point closes the body.
    trailing_edge : bool
        True when the contour starts at a trailing edge (a corner with an
        interior angle below 90 deg, or a small gap at a wedge-shaped tail):
        the panel method then applies the Kutta condition there.
    name : str
        Shown in reports and figures.
    fixes : tuple of str
        Unambiguous repairs made while checking (e.g. a reversed orientation).
    """

    points: np.ndarray
    trailing_edge: bool
    name: str = "contour"
    fixes: tuple = ()

    @property
    def te_gap(self):
        """Distance between the first and last point (0 for a closed trailing edge)."""
        return float(abs(self.points[-1] - self.points[0]))

    @property
    def chord(self):
        """Extent in ``x`` (the chord of an airfoil)."""
        return float(np.ptp(self.points.real))

    @property
    def area(self):
        """Enclosed area (positive: counter-clockwise), in squared units of the points."""
        return _signed_area(self.points)

    @property
    def n_panels(self):
        """Number of segments (panels) ``n``, not counting a trailing-edge gap."""
        return self.points.size - 1

    def normalized(self):
        """This contour scaled and shifted to ``x`` in [0, 1] (chord-normalised), y scaled alike."""
        x0 = self.points.real.min()
        return Contour((self.points - x0) / self.chord, self.trailing_edge, self.name, self.fixes)

    def placed(self, chord):
        """This contour scaled to the given chord [m] with the chord's midpoint at the origin.

        Parameters
        ----------
        chord : float
            Extent in ``x`` of the result [m], positive.

        Returns
        -------
        Contour
            ``x`` in ``[-chord/2, chord/2]``; ``y = 0`` stays at ``y = 0``.
        """
        if not (np.isfinite(chord) and chord > 0):
            raise GeometryError(f"body chord must be positive, got {chord!r} m")
        z = self.normalized().points
        return Contour((z - 0.5) * chord, self.trailing_edge, self.name, self.fixes)

    def resample(self, n_panels, spacing=None):
        """Nodes of ``n_panels`` panels on a cubic spline through the points.

        Parameters
        ----------
        n_panels : int
            Number of panels, at least 8.
        spacing : {"cosine", "uniform"}, optional
            ``"cosine"``: on each side between the trailing and the leading
            edge (the point farthest from the trailing edge), arc length
            ``s = s_side (1 - cos(pi k / n_side)) / 2``, which clusters nodes at
            both edges; ``"uniform"``: equal arc lengths.  Default: cosine with
            a trailing edge, uniform for a blunt body.

        Returns
        -------
        Contour
            With ``n_panels + 1`` points, the same ends (trailing edge or tail)
            and the same ``trailing_edge`` flag.
        """
        n_panels = int(n_panels)
        if n_panels < 8:
            raise GeometryError(f"a body needs at least 8 panels, got {n_panels}")
        spacing = spacing or ("cosine" if self.trailing_edge else "uniform")
        if spacing not in ("cosine", "uniform"):
            raise GeometryError(f"panel spacing must be 'cosine' or 'uniform', got {spacing!r}")
        z = self.points
        closed = self.te_gap == 0.0
        t = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(z)))])
        bc = "periodic" if closed and not self.trailing_edge else "not-a-knot"
        spline = CubicSpline(t, np.stack([z.real, z.imag], axis=1), bc_type=bc)
        # arc length of the spline on a fine sub-grid, to place nodes by true arc length
        tf = np.unique(np.concatenate([t, np.linspace(0.0, t[-1], 20 * t.size)]))
        zf = spline(tf) @ np.array([1.0, 1j])
        sf = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(zf)))])
        total = sf[-1]
        if spacing == "uniform":
            s = np.linspace(0.0, total, n_panels + 1)
        else:
            te = 0.5 * (zf[0] + zf[-1])
            s_le = sf[int(np.argmax(np.abs(zf - te)))]
            n_up = n_panels // 2
            n_lo = n_panels - n_up
            up = s_le * 0.5 * (1.0 - np.cos(np.pi * np.arange(n_up + 1) / n_up))
            lo = s_le + (total - s_le) * 0.5 * (1.0 - np.cos(np.pi * np.arange(1, n_lo + 1) / n_lo))
            s = np.concatenate([up, lo])
        nodes = spline(np.interp(s, sf, tf)) @ np.array([1.0, 1j])
        nodes[0], nodes[-1] = z[0], z[-1]
        return Contour(nodes, self.trailing_edge, self.name, self.fixes)


def _signed_area(z):
    x, y = z.real, z.imag
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _interior_angles_deg(z):
    """Interior angle [deg] at every vertex of the closed polygon z (no repeated last point)."""
    d_in = z - np.roll(z, 1)
    d_out = np.roll(z, -1) - z
    return np.degrees(np.abs(np.angle(-d_in / d_out)))


def _cross(u, v):
    return u.real * v.imag - u.imag * v.real


def _find_crossing(z, block=256):
    """First pair (i, j) of non-adjacent crossing segments of the closed polygon z, or None."""
    n = z.size
    a, d = z, np.roll(z, -1) - z
    j = np.arange(n)
    for i0 in range(0, n, block):
        i = np.arange(i0, min(i0 + block, n))[:, None]
        d1 = _cross(d[i], a[j] - a[i])
        d2 = _cross(d[i], a[j] + d[j] - a[i])
        d3 = _cross(d[j], a[i] - a[j])
        d4 = _cross(d[j], a[i] + d[i] - a[j])
        hit = (d1 * d2 <= 0) & (d3 * d4 <= 0) & ~((d1 == 0) & (d2 == 0))
        hit &= (j > i + 1) & ~((i == 0) & (j == n - 1))  # neighbours share a vertex
        if hit.any():
            r, c = np.argwhere(hit)[0]
            return int(i[r, 0]), int(c)
    return None


def make_contour(x, y, name="contour"):
    """Check a sequence of points and turn it into a :class:`Contour`.

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Coordinates in traversal order (either orientation); the last point
        may repeat the first.
    name : str
        Name of the body.

    Returns
    -------
    Contour
        Counter-clockwise, starting at the trailing edge (the ends of the
        sequence if they meet at a wedge, else the sharpest corner if its
        interior angle is below 90 deg) or, for a blunt body, at the point of
        largest ``x``.

    Raises
    ------
    GeometryError
        If a coordinate is not finite, fewer than 4 distinct points remain,
        the area is zero, the ends are too far apart to be a closed contour or
        a trailing-edge gap (open contour), or the contour crosses itself.
    """
    x = np.asarray(x, dtype=float).ravel()
    y = np.asarray(y, dtype=float).ravel()
    if x.shape != y.shape:
        raise GeometryError(f"contour {name!r}: x and y have different lengths ({x.size} and {y.size})")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise GeometryError(f"contour {name!r} has non-finite coordinates")
    z = x + 1j * y
    fixes = []
    size = float(max(np.ptp(x), np.ptp(y))) if z.size else 0.0
    tol = 1e-9 * max(size, 1e-300)
    if z.size > 1:
        keep = np.concatenate([[True], np.abs(np.diff(z)) > tol])
        if not keep.all():
            fixes.append(f"dropped {int((~keep).sum())} repeated point(s)")
        z = z[keep]
    if z.size < 4 or size == 0.0:
        raise GeometryError(f"contour {name!r} is degenerate: it needs at least 4 distinct points, got {z.size}")
    gap = abs(z[-1] - z[0])
    chord = float(np.ptp(z.real)) or size
    if gap <= tol:
        z, gap = z[:-1], 0.0
    if z.size < 3 or abs(_signed_area(z)) < 1e-10 * size**2:
        raise GeometryError(f"contour {name!r} is degenerate: it encloses no area")
    # a wedge at the ends: the first segment and the reversed last one meet at an acute angle
    wedge = False
    if gap > 0.0:
        d_start = z[1] - z[0]
        d_end = z[-2] - z[-1]
        wedge = np.degrees(abs(np.angle(d_start / d_end))) < MAX_TE_ANGLE_DEG
        spacing = np.abs(np.diff(z)).max()
        if wedge and gap > MAX_TE_GAP * chord:
            raise GeometryError(
                f"contour {name!r} is open: its ends form a trailing edge {100 * gap / chord:.1f} % of its length "
                f"thick, more than the {100 * MAX_TE_GAP:g} % kept as a blunt trailing edge; repeat the first "
                f"point at the end to close it with a base"
            )
        if not wedge and gap <= 2.0 * spacing:
            fixes.append("closed the contour from its last point back to its first")
        elif not wedge:
            raise GeometryError(
                f"contour {name!r} is open: its first point ({z[0].real:.4g}, {z[0].imag:.4g}) and last point "
                f"({z[-1].real:.4g}, {z[-1].imag:.4g}) are {gap:.3g} apart ({100 * gap / chord:.1f} % of its "
                f"length); repeat the first point at the end to close it"
            )
    te_gap = gap if wedge else 0.0
    crossing = _find_crossing(z)
    if crossing is not None:
        i, j = crossing
        raise GeometryError(
            f"contour {name!r} crosses itself: segment {i} near ({z[i].real:.4g}, {z[i].imag:.4g}) "
            f"intersects segment {j} near ({z[j].real:.4g}, {z[j].imag:.4g})"
        )
    if _signed_area(z) < 0:
        fixes.append("reversed a clockwise contour")
        z = z[::-1] if te_gap else np.roll(z[::-1], 1)
    trailing_edge = te_gap > 0.0
    if not trailing_edge:
        angles = _interior_angles_deg(z)
        sharp = int(np.argmin(angles))
        trailing_edge = angles[sharp] < MAX_TE_ANGLE_DEG
        start = sharp if trailing_edge else int(np.argmax(z.real))
        z = np.roll(z, -start)
        z = np.concatenate([z, z[:1]])
    return Contour(z, bool(trailing_edge), str(name), tuple(fixes))


_NUM = re.compile(r"^[\s,;]*[-+]?(\d+\.?\d*|\.\d+)([eEdD][-+]?\d+)?([\s,;]+[-+]?(\d+\.?\d*|\.\d+)([eEdD][-+]?\d+)?)+[\s,;]*$")


def _numbers(line):
    return [float(v.replace("d", "e").replace("D", "e")) for v in re.split(r"[\s,;]+", line.strip()) if v]


def read_contour(path):
    """Read a Selig, Lednicer or CSV coordinate file.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.  A first line that is not numeric is the body's name (Selig,
        Lednicer) or a CSV header such as ``x,y``.  Lednicer is recognised by
        a first numeric line holding the two surfaces' point counts.

    Returns
    -------
    Contour
        As :func:`make_contour` returns it, named after the name line or the
        file's stem.

    Raises
    ------
    GeometryError
        If the file cannot be read, a line is not a pair of numbers, or the
        contour fails the checks of :func:`make_contour`.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise GeometryError(f"cannot read contour file {str(path)!r}: {getattr(exc, 'strerror', None) or exc}") from None
    lines = [ln.split("#", 1)[0].rstrip() for ln in text.splitlines()]
    name = path.stem
    rows = []
    first = True
    for k, ln in enumerate(lines, start=1):
        if not ln.strip():
            continue
        if _NUM.match(ln):
            vals = _numbers(ln)
            if len(vals) != 2:
                raise GeometryError(f"{str(path)!r} line {k}: expected two numbers x, y, got {len(vals)}")
            rows.append(vals)
        elif first:
            header = ln.strip()
            if not re.fullmatch(r"[A-Za-z_ ]+[,;\s]+[A-Za-z_ ]+", header) or not {"x", "y"} <= set(re.split(r"[\s,;]+", header.lower())):
                name = header
        else:
            raise GeometryError(f"{str(path)!r} line {k}: expected two numbers x, y, got {ln.strip()[:40]!r}")
        first = False
    if not rows:
        raise GeometryError(f"contour file {str(path)!r} holds no coordinates")
    xy = np.array(rows)
    nu, nl = xy[0]
    if nu >= 2 and nl >= 2 and float(nu).is_integer() and float(nl).is_integer() and nu + nl == len(rows) - 1:
        upper, lower = xy[1:1 + int(nu)], xy[1 + int(nu):]
        xy = np.concatenate([upper[::-1], lower[1:] if np.allclose(lower[0], upper[0]) else lower])
    return make_contour(xy[:, 0], xy[:, 1], name=name)


def _naca_digits(code):
    m = re.fullmatch(r"\s*(?:naca)?\s*(\d{4})\s*", str(code), re.IGNORECASE)
    if not m:
        raise GeometryError(f"{code!r} is not a NACA 4-digit designation such as NACA0012 or naca2412")
    d = m.group(1)
    return int(d[0]) / 100.0, int(d[1]) / 10.0, int(d[2:]) / 100.0, d


def naca4(code, closed_te=True, n_side=401):
    """A NACA 4-digit airfoil of unit chord.

    Parameters
    ----------
    code : str
        ``"NACA0012"``, ``"naca2412"``, ``"NACA 4415"`` or just ``"0012"``.
    closed_te : bool
        True: x^4 coefficient :data:`NACA_TE_CLOSED` (-0.1036), a sharp
        trailing edge; False: the standard :data:`NACA_TE_OPEN` (-0.1015), a
        trailing-edge gap of about ``0.021 t`` (0.00252 for 12 % thickness),
        as XFOIL's own ``NACA`` command generates.
    n_side : int
        Points per surface before resampling (cosine spacing in ``x``).

    Returns
    -------
    Contour
        Counter-clockwise from the trailing edge over the upper surface,
        leading edge at (0, 0), named ``"NACA dddd"``.

    Raises
    ------
    GeometryError
        If the designation is malformed, the thickness is zero, or there is
        camber without a camber position.
    """
    m, p, t, digits = _naca_digits(code)
    if t <= 0:
        raise GeometryError(f"NACA {digits} has zero thickness")
    if m > 0 and p == 0:
        raise GeometryError(f"NACA {digits} has camber {m:g} but no position of maximum camber (second digit 0)")
    beta = np.linspace(0.0, np.pi, int(n_side))
    x = 0.5 * (1.0 - np.cos(beta))
    a4 = NACA_TE_CLOSED if closed_te else NACA_TE_OPEN
    yt = 5.0 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 + a4 * x**4)
    if m > 0:
        fore = x < p
        yc = np.where(fore, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * ((1 - 2 * p) + 2 * p * x - x**2))
        dyc = np.where(fore, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
    else:
        yc = dyc = np.zeros_like(x)
    th = np.arctan(dyc)
    upper = (x - yt * np.sin(th)) + 1j * (yc + yt * np.cos(th))
    lower = (x + yt * np.sin(th)) + 1j * (yc - yt * np.cos(th))
    z = np.concatenate([upper[::-1], lower[1:]])
    if closed_te:
        z[-1] = z[0]
    return make_contour(z.real, z.imag, name=f"NACA {digits}")


def from_conformal(body, n=1500):
    """The contour of a :class:`~lateralline.bodies.conformal.ConformalBody`, in its own coordinates.

    Parameters
    ----------
    body : ConformalBody
        A circle or Joukowski foil.
    n : int
        Points sampled uniformly in the circle-plane polar angle (dense near a
        cusp, where the map compresses them).

    Returns
    -------
    Contour
        Starting at polar angle 0 (the trailing edge or the circle's tail).
    """
    z = body.surface_point(np.linspace(0.0, 2.0 * np.pi, int(n) + 1))
    z[-1] = z[0]
    return make_contour(z.real, z.imag, name=body.name)


#: Contours shipped with the package, by name.
PACKAGED = {"fish": "fish.csv"}


def load_contour(spec):
    """A contour from a string: a file path, a NACA 4-digit code, or a built-in name.

    Parameters
    ----------
    spec : str or pathlib.Path
        ``"circle"``, ``"joukowski"`` (the default bodies of
        :mod:`lateralline.bodies.conformal`), ``"fish"`` (the fish-like profile
        shipped in ``lateralline/data/fish.csv``), a NACA designation such as
        ``"NACA0012"`` (closed trailing edge), or a coordinate file.

    Returns
    -------
    Contour
        Not normalised: built-in bodies keep their size [m], files and NACA
        airfoils their own units.

    Raises
    ------
    GeometryError
        If the string is none of these or the contour is invalid.
    """
    text = str(spec).strip()
    if text.lower() == "circle":
        return from_conformal(circle(), 720)
    if text.lower() == "joukowski":
        return from_conformal(joukowski_foil())
    if text.lower() in PACKAGED:
        return read_contour(Path(__file__).resolve().parent.parent / "data" / PACKAGED[text.lower()])
    if re.fullmatch(r"\s*naca\s*\d+\s*", text, re.IGNORECASE):
        return naca4(text)
    path = Path(text)
    if not path.is_file():
        raise GeometryError(
            f"contour {text!r} is neither a file, a NACA 4-digit code (e.g. NACA0012), "
            f"nor one of circle, joukowski, {', '.join(PACKAGED)}"
        )
    return read_contour(path)
