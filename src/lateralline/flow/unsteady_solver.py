"""The time loop of the unsteady panel method (see :mod:`lateralline.flow.unsteady` for the method)."""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg

from ..bodies.panel import PanelBody
from ..bodies.panel_kernels import _assemble, vortex_panel_velocity
from ..constants import WATER_DENSITY
from ..errors import ConfigError, GeometryError
from .unsteady import FlowState, RigidMotion, UnsteadyResult
from .unsteady_kernels import (
    _uniform_panel_psi,
    blob_psi,
    blob_velocity,
    body_moments,
    local_psi,
    multipole_velocity,
    patch_psi,
    patch_velocity,
    ray_rule,
    sheet_velocity,
)

__all__ = ["simulate_unsteady"]

#: Beyond this many chords from the body's centre the body and the wake interact through expansions.
NEAR = 2.0


class _System:
    """The body's factorised panel equations and the geometry every step reuses."""

    def __init__(self, body, ray_points):
        z = body.nodes
        self.z, self.n = z, z.size - 1
        self.kutta = bool(body.kutta)
        if self.kutta and z[0] != z[-1]:
            raise GeometryError(
                f"the unsteady panel method needs a sharp (closed) trailing edge; {body.name!r} has a gap of "
                f"{abs(z[0] - z[-1]):.3g} m (use a closed contour, e.g. a NACA code)"
            )
        mat, _ = _assemble(z, self.kutta)
        self.lu = scipy.linalg.lu_factor(mat)
        lengths = np.abs(np.diff(z))
        self.weights = np.zeros(z.size)  # sum g ds (counter-clockwise circulation of the sheet)
        self.weights[:-1] += 0.5 * lengths
        self.weights[1:] += 0.5 * lengths
        self.area = 0.5 * float(np.sum((np.conj(z[:-1]) * z[1:]).imag))
        self.chord = body.length
        self.center = complex(0.5 * (z.real.max() + z.real.min()), 0.5 * (z.imag.max() + z.imag.min()))
        self.psi_patch = patch_psi(z[:self.n], z)
        if self.kutta:
            t_up = (z[1] - z[0]) / lengths[0]
            t_lo = (z[-2] - z[-1]) / lengths[-1]
            self.bis = (t_up + t_lo) / abs(t_up + t_lo)  # into the body, as in _assemble
            self.p = np.array([z[0] + 0.1 * min(lengths[0], lengths[-1]) * self.bis])
            self.w_patch_p = patch_velocity(self.p, z)[0]
            self.downstream = -self.bis
        self.le = int(np.argmin(z.real))
        direction = (z[self.le] - z[0]) / abs(z[self.le] - z[0])  # from the tail to the head: upstream
        r, w = ray_rule(ray_points)
        self.ray = z[self.le] + self.chord * r * direction
        self.ray_w = self.chord * w
        self.ray_dir = direction
        self.w_patch_ray = patch_velocity(self.ray, z)

    def solve(self, vp, omega, pivot, wake, gam, ell, total):
        """Sheet strengths ``g`` (N + 1,) and the wake panel's strength ``gamma_w`` for one time step."""
        z, n = self.z, self.n
        rhs = np.zeros(n + 2)
        zn = z[:n]
        psi_on = -(np.conj(vp) * zn).imag + 0.5 * omega * np.abs(zn - pivot) ** 2
        far = np.abs(wake - self.center) > NEAR * self.chord
        psi_w = blob_psi(zn, wake[~far], gam[~far]) + local_psi(zn, wake[far], gam[far], self.center)
        rhs[:n] = -(psi_on + 2.0 * omega * self.psi_patch + psi_w)
        if not self.kutta:
            rhs[n + 1] = total - 2.0 * omega * self.area
            return scipy.linalg.lu_solve(self.lu, rhs)[:n + 1], 0.0
        d = self.bis
        w_on = np.conj(-(vp + 1j * omega * (self.p[0] - pivot)))
        w_p = w_on + 2.0 * omega * self.w_patch_p + blob_velocity(self.p, wake, gam)[0]
        rhs[n + 1] = -(d * w_p).real
        y1 = scipy.linalg.lu_solve(self.lu, rhs)
        if ell == 0.0:  # the steady Kutta solution (no shedding)
            return y1[:n + 1], 0.0
        te = z[0] + ell * self.downstream
        col = np.zeros(n + 2)
        col[:n] = _uniform_panel_psi(zn, z[0], te)
        col[n] = -1.0  # Kutta: g_0 + g_N - gamma_w = 0
        ca, cb = vortex_panel_velocity(self.p, np.array([z[0], te]))
        col[n + 1] = (d * (ca + cb)[0, 0]).real
        y2 = scipy.linalg.lu_solve(self.lu, col)
        kelvin = total - 2.0 * omega * self.area - gam.sum()
        gw = (kelvin - self.weights @ y1[:n + 1]) / (ell - self.weights @ y2[:n + 1])
        return (y1 - gw * y2)[:n + 1], float(gw)

    def velocity(self, pts, g, omega, gw, ell, wake, gam, core, w_patch=None):
        """Perturbation complex velocity ``w`` at points (M,) off the body (far ones through the body's multipole)."""
        w = blob_velocity(pts, wake, gam, core)
        far = np.abs(pts - self.center) > NEAR * self.chord  # the panel sums lose digits far away
        near = ~far
        w[near] += sheet_velocity(pts[near], self.z, g)
        if omega != 0.0:  # w_patch: the patch's velocity at pts, precomputed for a fixed set of points
            w[near] += 2.0 * omega * (patch_velocity(pts[near], self.z) if w_patch is None else w_patch[near])
        if far.any():
            w[far] += multipole_velocity(pts[far], body_moments(self.z, g, 2.0 * omega, self.center), self.center)
        if gw != 0.0:
            ca, cb = vortex_panel_velocity(pts, np.array([self.z[0], self.z[0] + ell * self.downstream]))
            w = w + gw * (ca + cb)[:, 0]
        return w

    def potential(self, g, vp, omega, pivot, gw, ell, wake, gam):
        """Perturbation potential at the nodes (N + 1,): the ray integral to the head, then along the surface."""
        w = self.velocity(self.ray, g, omega, gw, ell, wake, gam, 0.0, self.w_patch_ray)
        phi_le = -np.sum(self.ray_w * (self.ray_dir * w).real)
        z = self.z
        dz = np.diff(z)
        rho = z - pivot
        dphi = 0.5 * (g[:-1] + g[1:]) * np.abs(dz) + (np.conj(vp) * dz).real + omega * (np.conj(rho[:-1]) * rho[1:]).imag
        phi = np.empty(z.size)
        phi[self.le] = phi_le
        phi[self.le + 1:] = phi_le + np.cumsum(dphi[self.le:])
        phi[:self.le] = phi_le - np.cumsum(dphi[:self.le][::-1])[::-1]
        return phi


def _check(body, motion, dt, n_steps, start, core, far_wake):
    if not isinstance(body, PanelBody):
        raise ConfigError(f"the unsteady panel method needs a PanelBody (bodies.panel_body), got {type(body).__name__}")
    if not isinstance(motion, RigidMotion):
        raise ConfigError(f"motion must be a RigidMotion, got {type(motion).__name__}")
    if not (np.isfinite(dt) and dt > 0):
        raise ConfigError(f"time step dt must be positive and finite, got {dt!r}")
    if int(n_steps) != n_steps or n_steps < 1:
        raise ConfigError(f"n_steps must be a positive integer, got {n_steps!r}")
    if start not in ("rest", "steady"):
        raise ConfigError(f"start must be 'rest' or 'steady', got {start!r}")
    if not (np.isfinite(core) and core >= 0):
        raise ConfigError(f"core must be a non-negative fraction of the chord, got {core!r}")
    if far_wake is not None and not (far_wake > 0):
        raise ConfigError(f"far_wake must be a positive number of chords or None, got {far_wake!r}")


def simulate_unsteady(body, motion, dt, n_steps, *, start="rest", core=0.02, far_wake=20.0, circulation=0.0,
                      density=WATER_DENSITY, ray_points=64, keep=(), progress=None):
    """Time-step the unsteady flow past ``body`` in the rigid ``motion``.

    Parameters
    ----------
    body : PanelBody
        The body (from :func:`~lateralline.bodies.panel.panel_body`); a body
        with a trailing edge needs it sharp (no gap).
    motion : RigidMotion
        Pitch, speed and heave histories and the pivot.
    dt : float
        Time step [s]; ``Q dt / c`` of 0.02-0.05 is typical (see ``docs/unsteady.md``).
    n_steps : int
        Number of steps; results at ``t_n = n dt``, ``n = 1..n_steps``.
    start : {"rest", "steady"}
        ``"rest"``: impulsive start from rest at ``t = 0`` (Wagner's problem);
        ``"steady"``: the flow at ``t = 0`` is the steady (Kutta) flow of the
        kinematics at ``t = 0``, its starting vortex at infinity.
    core : float
        Krasny core radius between wake vortices, fraction of the chord.
    far_wake : float or None
        Wake vortices farther than this many chords from the pivot stop moving
        (they still act on the body); None: all move.
    circulation : float
        Clockwise circulation of a body without trailing edge [m^2/s].
    density : float
        [kg/m^3]
    ray_points : int
        Quadrature points of the ray from the head to infinity upstream.
    keep : sequence of int
        Steps (1..n_steps) whose full flow (:class:`FlowState`) is kept in
        ``states``, to evaluate the field there.
    progress : callable, optional
        Called as ``progress(k, n_steps)`` after each step.

    Returns
    -------
    UnsteadyResult

    Raises
    ------
    ConfigError
        For a bad argument.
    GeometryError
        For a trailing edge with a gap.
    """
    _check(body, motion, dt, n_steps, start, core, far_wake)
    sysm = _System(body, ray_points)
    n_steps, nn, pivot, delta = int(n_steps), body.nodes.size, complex(motion.pivot), core * body.length
    out = {k: np.zeros((n_steps, nn)) for k in ("pressure", "cp", "surface_speed", "potential", "dphi_dt")}
    out.update({k: np.zeros(n_steps) for k in ("lift", "drag", "moment", "circulation", "wake_circulation", "alpha", "speed")})
    out["force"] = np.zeros(n_steps, dtype=complex)
    out["v_pivot"], out["omega"] = np.zeros(n_steps, dtype=complex), np.zeros(n_steps)
    wake_x, wake_g, wake_u = np.zeros(0, complex), np.zeros(0), np.zeros(0, complex)  # inertial positions, ccw, velocity
    alpha, vp, omega, _ = motion.kinematics(0.0)
    total = -circulation if not sysm.kutta else 0.0
    phi_hist = [np.zeros(nn)]
    if start == "steady":
        g0, _ = sysm.solve(vp, omega, pivot, wake_x, wake_g, 0.0, total)
        if sysm.kutta:
            total = float(sysm.weights @ g0 + 2.0 * omega * sysm.area)
        phi_hist = [sysm.potential(g0, vp, omega, pivot, 0.0, 0.0, wake_x, wake_g)] * 2
    x_pivot, t0 = 1j * float(motion.heave.value(0.0)), time.perf_counter()
    keep, states = {int(k) for k in keep}, []
    for i in range(n_steps):
        t_prev, t = i * dt, (i + 1) * dt
        q3 = [float(motion.speed.value(s)) for s in (t_prev, t_prev + 0.5 * dt, t)]
        x_pivot = x_pivot.real - dt * (q3[0] + 4.0 * q3[1] + q3[2]) / 6.0 + 1j * float(motion.heave.value(t))
        alpha, vp, omega, speed = motion.kinematics(t)
        rot = np.exp(-1j * alpha)  # body axes -> inertial
        x_origin = x_pivot - pivot * rot
        wake = (wake_x - x_origin) / rot
        onset_te = vp + 1j * omega * (body.nodes[0] - pivot)
        ell = dt * abs(onset_te) if sysm.kutta else 0.0
        g, gw = sysm.solve(vp, omega, pivot, wake, wake_g, ell, total)
        phi = sysm.potential(g, vp, omega, pivot, gw, ell, wake, wake_g)
        dphi = (phi - phi_hist[-1]) / dt if len(phi_hist) < 2 else (3.0 * phi - 4.0 * phi_hist[-1] + phi_hist[-2]) / (2.0 * dt)
        phi_hist = [phi_hist[-1], phi]
        vb = vp + 1j * omega * (body.nodes - pivot)
        p = density * (0.5 * np.abs(vb) ** 2 - 0.5 * g ** 2 - dphi)
        dz = np.diff(body.nodes)
        f_panel = 1j * 0.5 * (p[:-1] + p[1:]) * dz
        force = f_panel.sum()
        mid = 0.5 * (body.nodes[:-1] + body.nodes[1:]) - pivot
        f_in = force * rot
        row = dict(pressure=p, cp=p / (0.5 * density * speed ** 2), surface_speed=g, potential=phi, dphi_dt=dphi,
                   force=force, lift=f_in.imag, drag=f_in.real, moment=-np.sum((np.conj(mid) * f_panel).imag),
                   circulation=-(sysm.weights @ g + 2.0 * omega * sysm.area), wake_circulation=-(gw * ell + wake_g.sum()),
                   alpha=alpha, speed=speed, v_pivot=vp, omega=omega)
        for k, v in row.items():
            out[k][i] = v
        if i + 1 in keep:
            states.append(FlowState(time=t, nodes=body.nodes, g=g, v_pivot=vp, omega=omega, pivot=pivot,
                                    te_panel=body.nodes[0] + np.array([0.0, ell]) * (sysm.downstream if sysm.kutta else 0.0),
                                    te_strength=gw, wake=wake.copy(), wake_gamma=wake_g.copy(), alpha=alpha, origin=x_origin))
        if progress is not None:
            progress(i + 1, n_steps)
        if not sysm.kutta:
            continue
        # the wake panel becomes a vortex at its midpoint; every wake vortex moves with the local velocity
        wake = np.append(wake, body.nodes[0] + 0.5 * ell * sysm.downstream)
        wake_g = np.append(wake_g, gw * ell)
        wake_x = x_origin + wake * rot
        if i == n_steps - 1:
            break
        moving = np.ones(wake.size, dtype=bool) if far_wake is None else np.abs(wake - pivot) < far_wake * body.length
        u = np.zeros(wake.size, dtype=complex)
        w_body = sysm.velocity(wake[moving], g, omega, 0.0, ell, wake, wake_g, delta)
        u[moving] = np.conj(w_body) * rot
        prev = np.append(wake_u, u[-1])
        prev[~moving] = 0.0
        wake_x = wake_x + dt * (1.5 * u - 0.5 * prev)
        wake_u = u
    seconds = (time.perf_counter() - t0) / n_steps
    return UnsteadyResult(
        times=dt * np.arange(1, n_steps + 1), nodes=body.nodes.copy(), theta=body.node_theta, wake=(wake_x - x_origin) / rot,
        wake_gamma=-wake_g, chord=body.length, density=float(density), seconds_per_step=seconds, pivot=pivot, tangent=body.node_tangent,
        states=tuple(states), **out,
    )
