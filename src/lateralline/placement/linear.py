"""Empirical observability of sensors whose readings are affine in the coefficients (viscous data), with or without dynamics.

A joint velocity-pressure POD (:class:`~lateralline.sensors.PressureTaps`)
makes every wall pressure affine in the coefficients, ``p_a = b_a + h_a . c``,
instead of the potential-flow model's quadratic Bernoulli form.  The
placement machinery of :mod:`~lateralline.placement.gramian` needs only the
pressures at ``Lambda_0 +- eps_i e_i`` (a
:class:`~lateralline.placement.gramian.SurfaceSensitivity`), so the same
indices, sweeps and optimiser apply once those pressures come from the
affine rows.

Static map (steady library)
    The operating points are the given coefficient sets.  The full-vector
    Gramian ``G^T (I - 11^T/N) G / sigma^2`` no longer depends on the point
    (the map is linear); the thesis' ``|.|`` indices still do.
Dynamic map (a time-resolved wake)
    With linear dynamics ``c_{k+1} = A c_k + b`` fitted to the coefficients,
    each perturbed initial state ``c_0 +- eps_i e_i`` is propagated ``steps``
    samples and every sample is one "operating point": the Gramian averaged
    over them is the empirical observability Gramian of the discrete system
    (Lall, Marsden & Glavaski 2002) over that horizon, divided by the number
    of steps, ``(1/K) sum_k (A^k)^T G^T (I - 11^T/N) G A^k / sigma^2``.  It
    credits sensors that see a state only through its effect on later
    samples (two taps observe a shedding mode pair, one reading per sample,
    because the dynamics rotate the pair).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .gramian import SurfaceSensitivity

__all__ = ["linear_sensitivity"]


def linear_sensitivity(rows, theta_deg, coefficients, epsilon, sigma_pa, matrix=None, offset=None, steps=1):
    """Perturbed pressures of affine sensors at candidate angles, optionally propagated by linear dynamics.

    Parameters
    ----------
    rows : array_like, shape (A, 1 + O)
        ``p_a = rows[a] @ [1, c_1, ..., c_O]`` at each candidate [Pa].
    theta_deg : array_like, shape (A,)
        Candidate polar angles [deg].
    coefficients : array_like, shape (R, O) or (O,)
        Operating points ``Lambda_0`` (initial states with dynamics).
    epsilon : array_like, shape (O,) or float
        Perturbation of each coefficient, positive.
    sigma_pa : float
        Noise standard deviation of each sensor [Pa], positive.
    matrix : array_like, shape (O, O), optional
        ``A`` of ``c_{k+1} = A c_k + b``; without it the map is static.
    offset : array_like, shape (O,), optional
        ``b`` (zeros by default).
    steps : int
        Samples ``K`` each perturbed state is propagated (``k = 0 ... K - 1``;
        1 without dynamics).

    Returns
    -------
    SurfaceSensitivity
        ``R * K`` operating points (point-major), ``pressure_plus/minus`` of
        shape (R K, A, O): the pressures at ``A^k (Lambda_0 +- eps_i e_i) + ...``,
        mean-free terms included (differences cancel the common level).

    Raises
    ------
    ConfigError
        On shapes that do not agree, a non-positive perturbation, noise or step count.
    """
    rows = np.asarray(rows, float)
    theta_deg = np.atleast_1d(np.asarray(theta_deg, float))
    lam = np.atleast_2d(np.asarray(coefficients, float))
    o = lam.shape[1]
    if rows.ndim != 2 or rows.shape != (theta_deg.size, 1 + o):
        raise ConfigError(f"sensor rows must have shape ({theta_deg.size}, {1 + o}) for {theta_deg.size} angles and {o} coefficients, "
                          f"got {rows.shape}")
    eps = np.broadcast_to(np.asarray(epsilon, float), (o,)).copy()
    steps = int(steps)
    if np.any(~(eps > 0)) or not sigma_pa > 0 or steps < 1:
        raise ConfigError(f"perturbations, noise and steps must be positive, got eps={eps.tolist()}, sigma={sigma_pa!r} Pa, steps={steps}")
    a = np.eye(o) if matrix is None else np.asarray(matrix, float)
    b = np.zeros(o) if offset is None else np.asarray(offset, float)
    if a.shape != (o, o) or b.shape != (o,):
        raise ConfigError(f"dynamics need A ({o}, {o}) and b ({o},), got {a.shape} and {b.shape}")
    if matrix is None and steps != 1:
        raise ConfigError("a static map has one step; give the dynamics' matrix to propagate")
    h, c0 = rows[:, 1:], rows[:, 0]
    pressures = []
    for sign in (1.0, -1.0):
        start = (lam[:, None, :] + sign * np.diag(eps)[None]).reshape(-1, o)  # (R O, O): point-major, then perturbation
        traj = _trajectory(start, a, b, steps).reshape(lam.shape[0], o, steps, o)  # (R, perturbation, k, state)
        traj = traj.transpose(0, 2, 1, 3).reshape(-1, o, o)  # (R K, perturbation, state)
        pressures.append(c0[None, :, None] + np.einsum("ai,rji->raj", h, traj))
    return SurfaceSensitivity(theta_deg, _trajectory(lam, a, b, steps), eps, pressures[0], pressures[1], float(sigma_pa))


def _trajectory(start, a, b, steps):
    """States ``A^k x_0 + ...`` for k = 0 ... steps - 1 of each start, shape (S steps, O), start-major."""
    out, x = [], start
    for _ in range(steps):
        out.append(x)
        x = x @ a.T + b
    return np.stack(out, axis=1).reshape(-1, start.shape[1])
