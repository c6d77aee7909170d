"""Kernels of the unsteady panel method: vortex blobs, a uniform vortex patch filling the body, the far-field ray.

See :mod:`lateralline.flow.unsteady` for the method.  These functions work on
complex arrays (body-frame coordinates, length units of the body) and know
nothing of motions or results.  Conventions as in
:mod:`lateralline.bodies.panel_kernels`: ``w = u - i v``, circulation and
vorticity counter-clockwise positive, stream function with
``u = dpsi/dy``, ``v = -dpsi/dx``.
"""

from __future__ import annotations

import numpy as np

from ..bodies.panel_kernels import _CHUNK, _chain_terms, _psi_influence, _xlogx

__all__ = ["blob_velocity", "blob_psi", "patch_velocity", "patch_psi", "sheet_velocity", "ray_rule",
           "body_moments", "multipole_velocity", "local_psi"]

#: Terms of the multipole and local expansions (|ratio| <= 1/4 gives ~1e-12).
ORDER = 20


def blob_velocity(z, zv, gamma, core=0.0):
    """Complex velocity of desingularised point vortices (Krasny blobs).

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Field points [m].
    zv : numpy.ndarray of complex, shape (K,)
        Vortex positions [m].
    gamma : numpy.ndarray, shape (K,)
        Circulations, counter-clockwise positive [m^2/s].
    core : float
        Core radius ``delta`` [m]: the kernel is ``conj(d) / (|d|^2 + delta^2)``
        in place of ``1 / d``; 0 gives point vortices.

    Returns
    -------
    numpy.ndarray of complex, shape (M,)
        ``w = u - i v`` [m/s].
    """
    z = np.asarray(z, dtype=complex)
    out = np.zeros(z.size, dtype=complex)
    if zv.size == 0:
        return out
    step = max(1, _CHUNK // zv.size)
    xv, yv = zv.real, zv.imag
    for i in range(0, z.size, step):
        dx = z.real[i:i + step, None] - xv[None, :]
        dy = z.imag[i:i + step, None] - yv[None, :]
        r2 = dx * dx
        r2 += dy * dy
        r2 += core * core
        with np.errstate(divide="ignore"):
            np.divide(1.0, r2, out=r2)
        r2[~np.isfinite(r2)] = 0.0  # a point vortex does not move itself
        gr = r2 * gamma[None, :]
        # w = -(i / 2 pi) sum Gamma conj(d) / r2 = -(1 / 2 pi) sum Gamma (dy + i dx) / r2
        out[i:i + step] = (-0.5 / np.pi) * (np.einsum("ij,ij->i", gr, dy) + 1j * np.einsum("ij,ij->i", gr, dx))
    return out


def blob_psi(z, zv, gamma, core=0.0):
    """Stream function of desingularised point vortices, ``-Gamma ln(|d|^2 + delta^2) / (4 pi)``.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Field points [m].
    zv : numpy.ndarray of complex, shape (K,)
        Vortex positions [m].
    gamma : numpy.ndarray, shape (K,)
        Circulations, counter-clockwise positive [m^2/s].
    core : float
        Core radius [m], as in :func:`blob_velocity`.

    Returns
    -------
    numpy.ndarray, shape (M,)
        Stream function [m^2/s].
    """
    z = np.asarray(z, dtype=complex)
    if zv.size == 0:
        return np.zeros(z.size)
    d = z[:, None] - zv[None, :]
    return (-0.25 / np.pi) * (np.log(d.real ** 2 + d.imag ** 2 + core * core) @ gamma)


def _edges(nodes):
    """Start points and vectors of the closed polygon through ``nodes`` (closed by the gap if open)."""
    z = np.asarray(nodes, dtype=complex)
    if z[0] != z[-1]:
        z = np.concatenate([z, z[:1]])
    return z[:-1], np.diff(z), z


def patch_velocity(z, nodes):
    """Complex velocity of a uniform unit vorticity filling the polygon ``nodes`` (counter-clockwise).

    From Green's theorem, ``w(z) = -(1 / 4 pi) sum over edges of
    [conj(a - z) + conj(d) (z - a) / d] ln((z - a) / (z - b)) - conj(d)``
    for the edge ``a -> b = a + d``; valid inside, outside and on the polygon.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Field points [m].
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Polygon vertices, counter-clockwise [m].

    Returns
    -------
    numpy.ndarray of complex, shape (M,)
        ``w = u - i v`` per unit vorticity [m].
    """
    z = np.asarray(z, dtype=complex)
    a, d, closed = _edges(nodes)
    out = np.empty(z.size, dtype=complex)
    step = max(1, _CHUNK // a.size)
    for i in range(0, z.size, step):
        p = z[i:i + step]
        with np.errstate(divide="ignore", invalid="ignore"):
            e, _, _ = _chain_terms(p, closed)  # e = k ln((z - a)/(z - b)), k = -i |d| / (2 pi d)
            ell = e / (-1j * np.abs(d) / (2.0 * np.pi * d))
        zl = p[:, None] - a[None, :]
        coef = np.conj(-zl) + np.conj(d) * zl / d
        term = np.where(np.abs(coef) > 0, coef * ell, 0.0) - np.conj(d)
        out[i:i + step] = (-0.25 / np.pi) * term.sum(axis=1)
    return out


def patch_psi(z, nodes):
    """Stream function of a uniform unit vorticity filling the polygon ``nodes``.

    ``psi(z) = -(1 / 2 pi) double integral of ln|z - zeta| dA``, written by the
    divergence theorem as a sum over the edges of ``h_e`` (signed distance of
    ``z`` from the edge's line) times the integral of ``ln(r) / 2 - 1/4``
    along the edge.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Field points [m].
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Polygon vertices, counter-clockwise [m].

    Returns
    -------
    numpy.ndarray, shape (M,)
        Stream function per unit vorticity [m^2].
    """
    z = np.asarray(z, dtype=complex)
    a, d, _ = _edges(nodes)
    length = np.abs(d)
    tau = d / length
    zl = (z[:, None] - a[None, :]) * np.conj(tau)[None, :]  # local X + iY
    h = zl.imag  # (zeta - z) . n with n = -i tau outward is Y
    g0 = _xlogx(-zl) + zl  # G(u) = u ln u - u at u = -Z
    g1 = _xlogx(length - zl) - (length - zl)  # at u = L - Z
    line = 0.5 * (g1 - g0).real - 0.25 * length
    return (-0.5 / np.pi) * np.sum(h * line, axis=1)


def sheet_velocity(z, nodes, g):
    """Complex velocity of the body's linear-vortex sheet with node strengths ``g``.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Field points off the panels [m].
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Panel nodes [m].
    g : numpy.ndarray, shape (N + 1,)
        Sheet strength at the nodes, counter-clockwise positive [m/s].

    Returns
    -------
    numpy.ndarray of complex, shape (M,)
        ``w = u - i v`` [m/s].
    """
    z = np.asarray(z, dtype=complex)
    ga, gb = g[:-1], g[1:]
    out = np.empty(z.size, dtype=complex)
    step = max(1, _CHUNK // (nodes.size - 1))
    for i in range(0, z.size, step):
        with np.errstate(divide="ignore", invalid="ignore"):
            e, r, k = _chain_terms(z[i:i + step], nodes)
        out[i:i + step] = np.dot(ga - gb, k) + e @ ga + r @ (gb - ga)
    return out


def _uniform_panel_psi(z, za, zb):
    """Stream function at ``z`` (M,) of a unit uniform vortex panel ``za -> zb``, shape (M,) [m]."""
    a, b = _psi_influence(np.asarray(z, dtype=complex), np.array([za]), np.array([zb]))
    return (a + b)[:, 0]


def ray_rule(n=64):
    """Quadrature of ``integral_0^inf f(r) dr`` on a ray, for ``f`` log-singular at 0 and ``O(r^-2)`` at infinity.

    Gauss-Legendre in ``u`` on (0, 1) with ``r = u^2 / (1 - u)^2`` (unit
    length scale: multiply ``r`` and the weights by the scale).

    Parameters
    ----------
    n : int
        Number of points.

    Returns
    -------
    r, weights : numpy.ndarray, shape (n,)
        Abscissae and weights (dimensionless).
    """
    x, w = np.polynomial.legendre.leggauss(int(n))
    u = 0.5 * (x + 1.0)
    r = u * u / (1.0 - u) ** 2
    return r, 0.5 * w * 2.0 * u / (1.0 - u) ** 3


_GAUSS_T = np.array([0.5 - 0.5 * np.sqrt(0.6), 0.5, 0.5 + 0.5 * np.sqrt(0.6)])
_GAUSS_W = np.array([5.0, 8.0, 5.0]) / 18.0


def body_moments(nodes, g, vorticity, center, order=ORDER):
    """Complex moments of the body's vorticity (sheet and filling patch) about ``center``.

    ``M_m = integral of g (zeta - c)^m ds + vorticity * area integral of (zeta - c)^m``
    (three-point Gauss on every panel; the area integral by Green's theorem).

    Parameters
    ----------
    nodes : numpy.ndarray of complex, shape (N + 1,)
        Panel nodes, counter-clockwise [m].
    g : numpy.ndarray, shape (N + 1,)
        Node sheet strengths, counter-clockwise positive [m/s].
    vorticity : float
        Uniform vorticity filling the body [1/s].
    center : complex
        Expansion centre [m].
    order : int
        Highest power ``m``.

    Returns
    -------
    numpy.ndarray of complex, shape (order + 1,)
        ``M_0`` (the circulation [m^2/s]) to ``M_order`` [m^(2+m)/s].
    """
    a, d = nodes[:-1], np.diff(nodes)
    t = _GAUSS_T[None, :]
    pts = (a[:, None] + t * d[:, None] - center).ravel()
    gq = ((1.0 - t) * g[:-1, None] + t * g[1:, None]) * (np.abs(d)[:, None] * _GAUSS_W[None, :])
    weight = gq.ravel().astype(complex)
    if vorticity != 0.0:  # (1 / 2i) closed integral of (zeta - c)^m conj(zeta - c) dzeta
        weight = weight + vorticity * (np.conj(pts) * (d[:, None] * _GAUSS_W[None, :]).ravel()) / 2j
    powers = pts[None, :] ** np.arange(order + 1)[:, None]
    return powers @ weight


def multipole_velocity(z, moments, center):
    """Complex velocity ``w = -(i / 2 pi) sum_m M_m / (z - c)^(m + 1)`` of a vorticity distribution far from it.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Points at least twice as far from ``center`` as any vorticity [m].
    moments : numpy.ndarray of complex, shape (p + 1,)
        From :func:`body_moments`.
    center : complex
        Their expansion centre [m].

    Returns
    -------
    numpy.ndarray of complex, shape (M,)
        ``w = u - i v`` [m/s].
    """
    inv = 1.0 / (np.asarray(z, dtype=complex) - center)
    out = np.zeros(inv.size, dtype=complex)
    for m in moments[::-1]:  # Horner in 1/(z - c)
        out = (out + m) * inv
    return (-0.5j / np.pi) * out


def local_psi(z, zv, gamma, center, order=ORDER):
    """Stream function near ``center`` of point vortices far from it (a local expansion).

    ``psi = -(1 / 2 pi) [sum_k Gamma_k ln|c - z_k| - Re sum_m b_m (z - c)^m]``,
    ``b_m = sum_k Gamma_k (z_k - c)^-m / m``.

    Parameters
    ----------
    z : numpy.ndarray of complex, shape (M,)
        Points near the centre [m].
    zv : numpy.ndarray of complex, shape (K,)
        Vortex positions, at least twice as far from ``center`` as any ``z`` [m].
    gamma : numpy.ndarray, shape (K,)
        Circulations, counter-clockwise positive [m^2/s].
    center : complex
        Expansion centre [m].
    order : int
        Number of terms.

    Returns
    -------
    numpy.ndarray, shape (M,)
        Stream function [m^2/s].
    """
    t = np.asarray(z, dtype=complex) - center
    if zv.size == 0:
        return np.zeros(t.size)
    inv = 1.0 / (zv - center)
    m = np.arange(1, order + 1)
    b = (inv[None, :] ** m[:, None]) @ gamma / m
    series = np.zeros(t.size, dtype=complex)
    for bm in b[::-1]:  # Horner: sum_m b_m t^m
        series = (series + bm) * t
    return (-0.5 / np.pi) * (gamma @ np.log(np.abs(center - zv)) - series.real)
