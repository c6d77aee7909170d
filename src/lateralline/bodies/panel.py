"""Potential flow past any 2-D contour: a linear-strength vortex panel method.

The body surface is a polygon of ``N`` panels between ``N + 1`` nodes,
counter-clockwise from the trailing edge (or the tail of a blunt body),
carrying a vortex sheet whose strength ``g`` (counter-clockwise positive) is
linear on each panel (Katz & Plotkin, *Low-Speed Aerodynamics*, ch. 11).  The
boundary condition is the stream-function (Dirichlet) form used by XFOIL:
the stream function takes one unknown value ``psi_0`` at every node, so the
fluid inside the body is at rest and the surface velocity just outside is the
sheet strength itself, ``u_t = g`` along the counter-clockwise tangent.  The
last equations depend on the body:

* **sharp trailing edge** (first node = last node): Kutta condition
  ``g_0 + g_N = 0`` (equal speeds leaving both sides) and, replacing the
  repeated node's equation, zero velocity along the trailing-edge bisector at
  a point just inside the corner (as XFOIL does);
* **blunt trailing edge** (a small gap between the first and last node): the
  node equations at every node and the Kutta condition; as in XFOIL, the gap
  is a panel with a uniform source and vortex set by the mean speed leaving
  the two corners, which stands for the thin dead-air wake behind the base;
* **blunt body** (no trailing edge): ``g_0 = g_N`` and a prescribed
  circulation ``Gamma = -sum of g ds`` (clockwise positive, as in
  :mod:`lateralline.flow.potential`).

Linearity: the solution is a combination of basis solutions for a unit
free stream along ``x``, along ``y`` and, for a blunt body, a unit clockwise
circulation, exactly as :func:`lateralline.flow.potential.basis_fields`; one LU
factorisation and three right-hand sides give every flow condition.

Surface parameter: ``theta = 2 pi s / S``, the arc length ``s`` along the
panels from the first node counter-clockwise over the perimeter ``S``, so that
``theta`` plays the role of the polar angle of :class:`ConformalBody` (0 at
the tail, ``pi`` near the head of a symmetric body) in sensor layouts and
snapshot probes.  For a circle the two coincide.

Units: whatever the contour's (metres in the pipeline), velocities per unit
free-stream speed in the basis, ``w = u - i v``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import GeometryError
from .contour import Contour, load_contour
from .panel_kernels import _CHUNK, _chain_terms, _solve_basis, _te_base, vortex_panel_velocity

__all__ = ["PanelBody", "PanelSolution", "panel_body", "vortex_panel_velocity"]

#: Accepted distance of a point given by coordinates from the panels, as a fraction of the body length.
SURFACE_TOLERANCE = 1e-3


@dataclass(frozen=True, eq=False)
class PanelSolution:
    """Surface flow of one condition: what ``lateralline cp`` reports.

    Parameters
    ----------
    alpha : float
        Angle of attack [rad].
    z : numpy.ndarray of complex, shape (N + 1,)
        Panel nodes (the surface points) [length units of the body].
    theta : numpy.ndarray, shape (N + 1,)
        Surface parameter of the nodes [rad].
    w : numpy.ndarray of complex, shape (N + 1,)
        ``u - i v`` at the nodes per unit free-stream speed.
    cp : numpy.ndarray, shape (N + 1,)
        Pressure coefficient ``1 - |w|^2`` at the nodes.
    circulation : float
        Clockwise circulation per unit free-stream speed [length units].
    cl : float
        Lift coefficient from Kutta-Joukowski, ``2 Gamma / (Q c)``.
    cl_pressure : float
        Lift coefficient from integrating ``-cp n`` over the panels.
    chord : float
        Reference length ``c`` (the body's extent in x).
    """

    alpha: float
    z: np.ndarray
    theta: np.ndarray
    w: np.ndarray
    cp: np.ndarray
    circulation: float
    cl: float
    cl_pressure: float
    chord: float

    def summary(self, name, kutta, alpha_deg):
        """The solution as a JSON-ready dict (what ``lateralline cp --json`` prints).

        Parameters
        ----------
        name : str
            The contour's name.
        kutta : bool
            Whether the body has a trailing edge.
        alpha_deg : float
            The angle of attack as requested [deg] (``alpha`` is in radians).

        Returns
        -------
        dict
            ``contour``, ``alpha_deg``, ``n_panels``, ``trailing_edge``, the
            lists ``x``, ``y``, ``cp`` and the numbers ``cl``, ``cl_pressure``.
        """
        return {
            "contour": name, "alpha_deg": alpha_deg, "n_panels": self.z.size - 1,
            "trailing_edge": bool(kutta), "x": self.z.real.tolist(), "y": self.z.imag.tolist(), "cp": self.cp.tolist(),
            "cl": self.cl, "cl_pressure": self.cl_pressure,
            "note": "x, y chord-normalised (x/c from 0 at the head to 1 at the tail); cp = 1 - |u|^2/Q^2 at the panel nodes, "
                    "counter-clockwise from the trailing edge; cl from Kutta-Joukowski, cl_pressure from integrated cp",
        }


@dataclass(frozen=True, eq=False)
class PanelBody:
    """A body given by panels, with its solved basis flows; duck-types :class:`ConformalBody`.

    Build with :func:`panel_body`.  Provides what the pipeline uses of a body
    (``name``, ``length``, ``kutta``, ``surface_point``, ``contains``,
    ``outline``, ``angles_from_coordinates``, ``field_basis``,
    ``surface_basis``), with ``theta`` the arc-length surface parameter.

    Parameters
    ----------
    name : str
        Shown in reports.
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Panel nodes, counter-clockwise from the trailing edge or tail; the
        last equals the first unless there is a trailing-edge gap.
    gamma : numpy.ndarray, shape (3, N + 1)
        Node sheet strengths of the basis solutions: unit free stream along x,
        along y (with the Kutta circulation if ``kutta``) and unit clockwise
        circulation (zero if ``kutta``).
    kutta : bool
        Whether the Kutta condition fixes the circulation (trailing edge).
    length : float
        Extent in x (chord), the reference length.
    """

    name: str
    nodes: np.ndarray
    gamma: np.ndarray
    kutta: bool
    length: float

    # --------------------------------------------------------------- geometry
    @property
    def n_panels(self):
        """Number of panels N."""
        return self.nodes.size - 1

    @property
    def panel_lengths(self):
        """Panel lengths, shape (N,)."""
        return np.abs(np.diff(self.nodes))

    @property
    def perimeter(self):
        """Wetted perimeter ``S`` (sum of panel lengths)."""
        return float(self.panel_lengths.sum())

    @property
    def node_theta(self):
        """Surface parameter of the nodes, shape (N + 1,), from 0 to ``2 pi`` [rad]."""
        s = np.concatenate([[0.0], np.cumsum(self.panel_lengths)])
        return 2.0 * np.pi * s / s[-1]

    @property
    def node_tangent(self):
        """Unit counter-clockwise tangent at the nodes, shape (N + 1,), complex."""
        z = self.nodes
        d = np.empty_like(z)
        d[1:-1] = z[2:] - z[:-2]
        if self.kutta:
            d[0], d[-1] = z[1] - z[0], z[-1] - z[-2]
        else:
            d[0] = d[-1] = z[1] - z[-2]
        return d / np.abs(d)

    @property
    def trailing_edge_angle(self):
        """Surface parameter of the trailing edge (0) [rad], or None for a blunt body."""
        return 0.0 if self.kutta else None

    def _locate(self, theta):
        theta = np.asarray(theta, dtype=float)
        f = np.mod(theta / (2.0 * np.pi), 1.0)
        f = np.where((f == 0) & (theta > 0), 1.0, f)
        t = self.node_theta
        k = np.clip(np.searchsorted(t, 2.0 * np.pi * f, side="right") - 1, 0, self.n_panels - 1)
        lam = (2.0 * np.pi * f - t[k]) / (t[k + 1] - t[k])
        return k, lam

    def surface_point(self, theta):
        """Surface point at surface parameter ``theta``.

        Parameters
        ----------
        theta : array_like of float, shape (...)
            ``2 pi`` times the arc-length fraction from the trailing edge (or
            tail), counter-clockwise [rad]; taken modulo ``2 pi``.

        Returns
        -------
        numpy.ndarray of complex, shape as ``theta``
            Points on the panels.
        """
        k, lam = self._locate(theta)
        return self.nodes[k] + lam * (self.nodes[k + 1] - self.nodes[k])

    def outline(self, n=400):
        """Closed outline: ``n + 1`` points uniform in ``theta`` merged with the nodes, shape (m,), complex."""
        theta = np.union1d(np.linspace(0.0, 2.0 * np.pi, int(n) + 1), self.node_theta)
        z = self.surface_point(theta)
        return np.concatenate([z, z[:1]]) if z[-1] != z[0] else z

    def contains(self, z):
        """Boolean mask, True for points strictly inside the panel polygon, shape as ``z``."""
        z = np.asarray(z, dtype=complex)
        flat = z.ravel()
        a = self.nodes
        b = np.roll(a, -1) if self.nodes[-1] != self.nodes[0] else a[1:]
        a = a if self.nodes[-1] != self.nodes[0] else a[:-1]
        inside = np.zeros(flat.size, dtype=bool)
        step = max(1, _CHUNK // a.size)
        for i in range(0, flat.size, step):
            p = flat[i:i + step, None]
            cond = (a.imag > p.imag) != (b.imag > p.imag)
            with np.errstate(divide="ignore", invalid="ignore"):
                xcross = a.real + (p.imag - a.imag) * (b.real - a.real) / (b.imag - a.imag)
            inside[i:i + step] = np.sum(cond & (p.real < xcross), axis=1) % 2 == 1
        return inside.reshape(z.shape)

    def angles_from_coordinates(self, z, tol=SURFACE_TOLERANCE):
        """Surface parameters of points given by coordinates that must lie on the panels.

        Parameters
        ----------
        z : array_like of complex, shape (n,)
            Coordinates.
        tol : float
            Accepted distance from the panels as a fraction of ``length``.

        Returns
        -------
        numpy.ndarray, shape (n,)
            Surface parameters [rad] of the nearest points on the panels.

        Raises
        ------
        GeometryError
            If a point is farther than ``tol * length`` from the surface.
        """
        z = np.atleast_1d(np.asarray(z, dtype=complex))
        a, d = self.nodes[:-1], np.diff(self.nodes)
        t = np.clip(((z[:, None] - a) * np.conj(d)).real / np.abs(d) ** 2, 0.0, 1.0)
        dist = np.abs(z[:, None] - (a + t * d))
        k = np.argmin(dist, axis=1)
        rows = np.arange(z.size)
        inside = self.contains(z)
        for point, r, ins in zip(z, dist[rows, k], inside):
            if r > tol * self.length:
                where = "inside the body" if ins else "off the body surface"
                raise GeometryError(
                    f"sensor at ({point.real:.5g}, {point.imag:.5g}) m is {where} "
                    f"({r:.3g} m from it, must be within {tol * self.length:.3g} m)"
                )
        th = self.node_theta
        return th[k] + t[rows, k] * (th[k + 1] - th[k])

    # ------------------------------------------------------------------ flow
    def field_basis(self, z):
        """The three basis complex-velocity fields at points off the body.

        Parameters
        ----------
        z : array_like of complex, shape (...)
            Field points outside the body (inside, the flow is about zero);
            at a panel node, the surface velocity of :meth:`surface_basis`.

        Returns
        -------
        numpy.ndarray of complex, shape (3, ...)
            ``w_x``, ``w_y`` (unit free stream along x or y, with the Kutta
            circulation for a body with a trailing edge) and ``w_Gamma`` (unit
            clockwise circulation, zero with a trailing edge), as
            :func:`lateralline.flow.potential.basis_fields`.
        """
        z = np.asarray(z, dtype=complex)
        flat = z.ravel()
        ga, gb = self.gamma[:, :-1], self.gamma[:, 1:]
        out = np.empty((3, flat.size), dtype=complex)
        step = max(1, _CHUNK // self.n_panels)
        on_node = np.zeros(flat.size, dtype=bool)
        for i in range(0, flat.size, step):
            chunk = flat[i:i + step]
            hit = np.min(np.abs(chunk[:, None] - self.nodes), axis=1) < 1e-12 * self.length
            on_node[i:i + step] = hit
            # sum of ga ca + gb cb with ca = E - R + k, cb = R - k (see vortex_panel_velocity)
            with np.errstate(divide="ignore", invalid="ignore"):
                e, r, k = _chain_terms(np.where(hit, chunk + self.length, chunk), self.nodes)
            const = np.array([1.0, -1j, 0.0]) + (ga - gb) @ k
            out[:, i:i + step] = (const + e @ ga.T + r @ (gb - ga).T).T
        base = _te_base(self.nodes)
        if base is not None:
            ends, cv, cs, _ = base
            strength = (cv + 1j * cs) * (self.gamma[:, -1] - self.gamma[:, 0])  # vortex + i source
            for i in range(0, flat.size, _CHUNK):
                with np.errstate(divide="ignore", invalid="ignore"):
                    e, _, _ = _chain_terms(flat[i:i + _CHUNK], ends)
                out[:, i:i + _CHUNK] += strength[:, None] * e[:, 0]
        if on_node.any():  # the panel sums are singular at a node: use the surface velocity there
            out[:, on_node] = self.surface_basis(self.angles_from_coordinates(flat[on_node]))
        return out.reshape((3,) + z.shape)

    def surface_basis(self, theta):
        """The three basis complex velocities on the surface.

        Parameters
        ----------
        theta : array_like of float, shape (...)
            Surface parameters [rad].

        Returns
        -------
        numpy.ndarray of complex, shape (3, ...)
            ``w = u - i v`` just outside the surface (tangential velocity
            ``g`` along the tangent), interpolated linearly between nodes.
        """
        k, lam = self._locate(theta)
        wn = self.gamma * np.conj(self.node_tangent)
        return (1.0 - lam) * wn[:, k] + lam * wn[:, k + 1]

    def circulation(self, speed, alpha, circulation=0.0):
        """Clockwise circulation of a flow condition [length x velocity].

        Parameters
        ----------
        speed : float or numpy.ndarray
            Free-stream speed ``Q``.
        alpha : float or numpy.ndarray
            Angle of attack [rad].
        circulation : float
            Prescribed circulation of a blunt body (ignored with a trailing edge).

        Returns
        -------
        float or numpy.ndarray
            ``-sum(g ds)``: the Kutta circulation, or ``circulation``.
        """
        lengths = self.panel_lengths
        weights = np.zeros(self.nodes.size)
        weights[:-1] += 0.5 * lengths
        weights[1:] += 0.5 * lengths
        base = _te_base(self.nodes)
        if base is not None:  # the base panel's vortex, cv (g_N - g_0) over the gap
            gap = abs(self.nodes[0] - self.nodes[-1])
            weights[-1] += base[1] * gap
            weights[0] -= base[1] * gap
        gx, gy, gg = -(self.gamma @ weights)
        return speed * np.cos(alpha) * gx + speed * np.sin(alpha) * gy + circulation * gg

    def solve(self, alpha, circulation=0.0):
        """Surface velocity, pressure coefficient and lift for a unit free stream at ``alpha``.

        Parameters
        ----------
        alpha : float
            Angle of attack [rad].
        circulation : float
            Clockwise circulation per unit speed for a blunt body (ignored
            with a trailing edge).

        Returns
        -------
        PanelSolution
        """
        g = np.cos(alpha) * self.gamma[0] + np.sin(alpha) * self.gamma[1] + circulation * self.gamma[2]
        w = g * np.conj(self.node_tangent)
        cp = 1.0 - np.abs(w) ** 2
        gam = float(self.circulation(1.0, alpha, circulation))
        cp_mid = 0.5 * (cp[:-1] + cp[1:])
        force = np.sum(1j * cp_mid * np.diff(self.nodes))  # -cp n ds with outward n = -i tau
        lift_dir = 1j * np.exp(1j * alpha)
        return PanelSolution(
            alpha=float(alpha), z=self.nodes.copy(), theta=self.node_theta, w=w, cp=cp, circulation=gam,
            cl=2.0 * gam / self.length, cl_pressure=float((np.conj(lift_dir) * force).real) / self.length,
            chord=self.length,
        )


def panel_body(contour, n_panels=200, chord=None, spacing=None, name=None):
    """Resample a contour, solve the panel method's basis flows, and return the body.

    Parameters
    ----------
    contour : Contour or str
        A checked contour, or a string for :func:`lateralline.bodies.contour.load_contour`
        (file path, NACA code, ``circle``, ``joukowski``, ``fish``).
    n_panels : int
        Number of panels N (at least 8).
    chord : float, optional
        Scale the body to this extent in x [m] with the chord's midpoint at
        the origin; default: keep the contour's own coordinates.
    spacing : {"cosine", "uniform"}, optional
        Node spacing (see :meth:`Contour.resample`).
    name : str, optional
        Replaces the contour's name.

    Returns
    -------
    PanelBody

    Raises
    ------
    GeometryError
        If the contour is invalid or the panel equations are singular.
    """
    if not isinstance(contour, Contour):
        contour = load_contour(contour)
    if chord is not None:
        contour = contour.placed(chord)
    nodes = contour.resample(n_panels, spacing).points
    gamma = _solve_basis(nodes, contour.trailing_edge)
    return PanelBody(
        name=name or contour.name, nodes=nodes, gamma=gamma, kutta=contour.trailing_edge,
        length=float(np.ptp(nodes.real)),
    )
