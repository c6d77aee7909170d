"""The panel method's kernels: influence of linear-vortex and uniform-source panels, and the assembled system.

See :mod:`lateralline.bodies.panel` for the method; these functions work on
complex node arrays and know nothing of bodies or flows.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg

from ..errors import GeometryError

__all__ = ["vortex_panel_velocity"]

#: Number of (point, panel) pairs evaluated at once in the off-body velocity.
_CHUNK = 1 << 21


def _xlogx(u):
    safe = np.where(u == 0, 1.0, u)
    return np.where(u == 0, 0.0, u * np.log(safe))


def _local(z, za, zb):
    """Panel-frame coordinate ``Z``, panel unit tangent ``tau`` and length ``L``; shapes (M, N)."""
    d = zb - za
    length = np.abs(d)
    tau = d / length
    return (z[:, None] - za[None, :]) * np.conj(tau)[None, :], tau, length


def _psi_influence(z, za, zb):
    """Stream function at ``z`` (M,) of unit sheet strength at each panel's start and end node, (M, N) each."""
    zl, _, length = _local(z, za, zb)
    u0, u1 = zl, zl - length  # u = Z - xi at xi = 0 and xi = L
    x0, x1 = _xlogx(u0), _xlogx(u1)
    i1 = x0 - x1 - length
    # integral over xi in [0, L] of xi ln(Z - xi) = F(u0) - F(u1), F(u) = Z (u ln u - u) - u^2 ln u / 2 + u^2 / 4
    i2 = zl * (x0 - u0 - x1 + u1) - 0.5 * (u0 * x0 - u1 * x1) + 0.25 * (u0 * u0 - u1 * u1)
    k = -1.0 / (2.0 * np.pi)
    return k * (i1 - i2 / length).real, k * (i2 / length).real


def _chain_terms(z, nodes):
    """``E = k ln((z - z_a)/(z - z_b))``, ``R = E (z - z_a)/(z_b - z_a)`` and ``k = -i/(2 pi tau)``.

    For the chain of panels between consecutive ``nodes`` (N + 1,) at points
    ``z`` (M,); E and R have shape (M, N), k shape (N,).  The logarithm is
    assembled from per-node moduli and arguments (half the work of one
    complex log per panel); the argument of the ratio has its branch cut on
    the panel itself.
    """
    d = z[:, None] - nodes[None, :]
    da, db = d[:, :-1], d[:, 1:]
    logmod = np.log(np.abs(d))
    ell = np.empty(da.shape, dtype=complex)
    np.subtract(logmod[:, :-1], logmod[:, 1:], out=ell.real)
    ell.imag = np.angle(da * np.conj(db))
    dn = np.diff(nodes)
    k = -1j * np.abs(dn) / (2.0 * np.pi * dn)
    e = ell * k
    return e, e * da * (1.0 / dn), k


def vortex_panel_velocity(z, nodes):
    """Complex velocity induced by a chain of linear-strength vortex panels.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Field points, not on a panel.
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Panel ends: panel ``j`` runs from ``nodes[j]`` to ``nodes[j + 1]``.

    Returns
    -------
    ca, cb : numpy.ndarray of complex, shape (M, N)
        ``w = u - i v`` at ``z`` for a unit counter-clockwise sheet strength at
        the panel's start (``ca``) or end (``cb``) node, varying linearly to
        zero at the other end.
    """
    e, r, k = _chain_terms(np.asarray(z, dtype=complex), np.asarray(nodes, dtype=complex))
    return e - r + k, r - k


def _source_psi(z, za, zb, cut):
    """Stream function at ``z`` (M,) of a unit uniform source on the panel za -> zb, shape (M,).

    The branch cut of each source point runs along the unit direction ``cut``
    (downstream of a trailing-edge gap), away from the body.
    """
    length = abs(zb - za)
    rot = -np.conj(cut)  # the principal log's cut (negative reals) then lies along +cut
    c = rot * (zb - za) / length
    u0 = rot * (z - za)
    u1 = u0 - c * length
    return ((_xlogx(u0) - u0 - _xlogx(u1) + u1) / c).imag / (2.0 * np.pi)


def _te_base(nodes):
    """The blunt trailing edge's base panel, or None when the first and last node coincide.

    Following XFOIL, the gap panel from the last node to the first carries a
    uniform vortex ``cv (g_N - g_0)`` and a uniform source ``cs (g_N - g_0)``:
    the mean speed leaving the two corners, ``(g_N - g_0) / 2``, projected on
    the panel's tangent and outward normal along the downstream bisector.

    Returns
    -------
    (ends, cv, cs, bisector) or None
        ``ends``: complex array [z_N, z_0]; ``cv``, ``cs``: floats;
        ``bisector``: unit complex, downstream.
    """
    if nodes[0] == nodes[-1]:
        return None
    t0 = (nodes[1] - nodes[0]) / abs(nodes[1] - nodes[0])
    tn = (nodes[-1] - nodes[-2]) / abs(nodes[-1] - nodes[-2])
    bis = (tn - t0) / abs(tn - t0)
    e = (nodes[0] - nodes[-1]) / abs(nodes[0] - nodes[-1])
    return np.array([nodes[-1], nodes[0]]), 0.5 * (np.conj(bis) * e).real, 0.5 * (np.conj(bis) * -1j * e).real, bis


def _assemble(z, kutta):
    """Panel equations ``mat @ [g_0..g_N, psi_0] = rhs`` for the three basis flows."""
    n = z.size - 1
    za, zb = z[:-1], z[1:]
    sharp = kutta and z[0] == z[-1]
    n_eq = n if (sharp or not kutta) else n + 1  # node equations (the repeated node once)
    a, b = _psi_influence(z[:n_eq], za, zb)
    mat = np.zeros((n + 2, n + 2))
    mat[:n_eq, :n] += a
    mat[:n_eq, 1:n + 1] += b
    mat[:n_eq, n + 1] = -1.0
    rhs = np.zeros((n + 2, 3))
    rhs[:n_eq, 0] = -z[:n_eq].imag  # psi of a unit stream along x: y
    rhs[:n_eq, 1] = z[:n_eq].real  # along y: -x
    lengths = np.abs(zb - za)
    base = _te_base(z)
    if base is not None:
        ends, cv, cs, bis = base
        av, bv = _psi_influence(z, ends[:1], ends[1:])
        col = cv * (av + bv)[:, 0] + cs * _source_psi(z, ends[0], ends[1], bis)
        mat[:n_eq, n] += col
        mat[:n_eq, 0] -= col
    if kutta:
        mat[n_eq, 0] = mat[n_eq, n] = 1.0  # Kutta: equal speeds leaving both sides
        if sharp:
            t_up = (z[1] - z[0]) / lengths[0]
            t_lo = (z[-2] - z[-1]) / lengths[-1]
            bis = (t_up + t_lo) / abs(t_up + t_lo)
            p = z[0] + 0.1 * min(lengths[0], lengths[-1]) * bis
            ca, cb = vortex_panel_velocity(np.array([p]), z)
            d = bis  # velocity component along the bisector: Re(conj(d) (u + iv)) = Re(d w)
            mat[n + 1, :n] += (d * ca[0]).real
            mat[n + 1, 1:n + 1] += (d * cb[0]).real
            rhs[n + 1, 0] = -(d * 1.0).real
            rhs[n + 1, 1] = -(d * -1j).real
    else:
        mat[n, 0], mat[n, n] = 1.0, -1.0  # the first and last node are the same point
        mat[n + 1, :n] += 0.5 * lengths
        mat[n + 1, 1:n + 1] += 0.5 * lengths
        rhs[n + 1, 2] = -1.0  # sum g ds = -Gamma (clockwise positive)
    return mat, rhs


def _solve_basis(z, kutta):
    """Node sheet strengths of the three basis flows, shape (3, N + 1)."""
    n = z.size - 1
    mat, rhs = _assemble(z, kutta)
    try:
        sol = scipy.linalg.lu_solve(scipy.linalg.lu_factor(mat, check_finite=True), rhs)
    except (ValueError, scipy.linalg.LinAlgError) as exc:
        raise GeometryError(f"the panel equations cannot be solved for this contour: {exc}") from None
    if not np.all(np.isfinite(sol)):
        raise GeometryError("the panel equations are singular for this contour (degenerate panels?)")
    return sol[:n + 1].T.copy()
