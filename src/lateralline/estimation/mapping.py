"""From POD coefficients to the flow parameters (angle of attack, speed) (thesis section 3.2): what every mapping shares.

Mappings (:class:`~lateralline.estimation.base.Mapping`) have the interface
``fit(coefficients, alpha, speed)`` returning ``self`` and
``predict(coefficients) -> (alpha, speed)``, and are stored as plain arrays
(``to_arrays`` / ``from_arrays``; files: :mod:`lateralline.io.netcdf`):

* :class:`~lateralline.estimation.mlp.MLPMapping`, the thesis' network;
* :class:`~lateralline.estimation.interpolation.InterpolationMapping`, an
  exact baseline for a library on a regular (Q, alpha) grid.

The registry of kinds is :data:`lateralline.estimation.MAPPINGS`.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError, RequiresFit

__all__ = ["FittedMapping", "pod_fingerprint", "rmse_report", "check_representable"]


def _check_training(coefficients, alpha, speed):
    c = np.asarray(coefficients, dtype=float)
    a = np.asarray(alpha, dtype=float)
    q = np.asarray(speed, dtype=float)
    if c.ndim != 2 or a.shape != (c.shape[0],) or q.shape != (c.shape[0],):
        raise ConfigError(
            f"training data must be coefficients (M, O) with alpha and speed (M,), got {c.shape}, {a.shape}, {q.shape}"
        )
    if not (np.all(np.isfinite(c)) and np.all(np.isfinite(a)) and np.all(np.isfinite(q))):
        raise ConfigError("training data contain non-finite values")
    return c, a, q


def _check_query(coefficients, n_inputs):
    c = np.asarray(coefficients, dtype=float)
    if c.shape[-1:] != (n_inputs,):
        raise ConfigError(f"mapping expects {n_inputs} coefficients in the last axis, got shape {c.shape}")
    return c


def rmse_report(alpha_pred, speed_pred, alpha, speed):
    """Root-mean-square errors of a mapping's predictions.

    Parameters
    ----------
    alpha_pred, speed_pred : numpy.ndarray, shape (M,)
        Predicted angle of attack [rad] and speed [m/s].
    alpha, speed : numpy.ndarray, shape (M,)
        True values, same units.

    Returns
    -------
    dict
        ``alpha_deg`` [deg] and ``speed_m_s`` [m/s] RMS errors.
    """
    da = np.degrees(np.asarray(alpha_pred) - np.asarray(alpha))
    dq = np.asarray(speed_pred) - np.asarray(speed)
    return {"alpha_deg": float(np.sqrt(np.mean(da**2))), "speed_m_s": float(np.sqrt(np.mean(dq**2)))}


def _ambiguous_pair(coefficients, alpha, speed, alpha_step, speed_step, tolerance=1e-3):
    """``(i, j)``: the most different library flows (two steps apart or more) whose coefficients agree within ``tolerance`` of their range, or None."""
    c = np.asarray(coefficients, dtype=float)
    span = np.ptp(c, axis=0)
    c = c / np.where(span > 0, span, 1.0)
    a = np.asarray(alpha, dtype=float) / max(alpha_step, 1e-300)
    q = np.asarray(speed, dtype=float) / max(speed_step, 1e-300)
    far = np.maximum(np.abs(a[:, None] - a[None, :]), np.abs(q[:, None] - q[None, :]))
    near = np.max(np.abs(c[:, None, :] - c[None, :, :]), axis=2) < tolerance
    bad = np.where(near & (far >= 2.0), far, 0.0)
    if not bad.any():
        return None
    i, j = np.unravel_index(int(np.argmax(bad)), bad.shape)
    return int(min(i, j)), int(max(i, j))


def check_representable(coefficients, alpha, speed, alpha_step, speed_step, what):
    """Refuse coefficients that take the same values at two different library flows (no mapping can invert them).

    One ``components`` mode of a symmetric body, for instance, is the same
    at +alpha and -alpha: its alpha estimates would be off by the whole
    range without a word.

    Parameters
    ----------
    coefficients : numpy.ndarray, shape (M, O)
        Library coefficients.
    alpha, speed : numpy.ndarray, shape (M,)
        Their flow conditions [rad], [m/s].
    alpha_step, speed_step : float
        The library's spacing [rad], [m/s].
    what : str
        The setting that chose the coefficients, for the message (``"pod.n_modes = 1 (components POD)"``).

    Raises
    ------
    ConfigError
        Naming ``what``, the two flows and which parameter is lost.
    """
    pair = _ambiguous_pair(coefficients, alpha, speed, alpha_step, speed_step)
    if pair is None:
        return
    a, q = np.degrees(np.asarray(alpha)[list(pair)]), np.asarray(speed)[list(pair)]
    lost = "alpha" if abs(a[0] - a[1]) >= 2 * np.degrees(alpha_step) - 1e-9 else "the speed"
    raise ConfigError(
        f"{what} cannot represent {lost}: its coefficients are the same (within 0.1 % of their range) at "
        f"alpha = {a[0]:g} deg, Q = {q[0]:g} m/s and alpha = {a[1]:g} deg, Q = {q[1]:g} m/s, "
        "so no filter or mapping can tell these flows apart; use more modes"
    )


def pod_fingerprint(pod, n_modes):
    """Numbers that identify a fitted POD model's first modes.

    Parameters
    ----------
    pod : POD
        Fitted model.
    n_modes : int
        Modes the mapping uses.

    Returns
    -------
    numpy.ndarray, shape (2 * n_modes,)
        The singular values and the modes' values summed over the probes.
    """
    n = int(n_modes)
    probe_sum = pod.probe_modes_[:, :n].sum(axis=0)
    return np.concatenate([pod.singular_values_[:n], probe_sum])


class FittedMapping(RequiresFit):
    """What the mappings share: the checked query of :meth:`predict` (subclasses define ``_predict``).

    Attributes
    ----------
    n_inputs_ : int
        Number of coefficients O (set by ``fit`` or ``from_arrays``).
    errors_ : dict
        RMS errors per split of the training data (:func:`rmse_report`).
    """

    kind = ""

    def predict(self, coefficients):
        """Flow parameters of coefficient vectors.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (..., O)
            POD coefficients.

        Returns
        -------
        alpha : numpy.ndarray, shape (...)
            Angle of attack [rad].
        speed : numpy.ndarray, shape (...)
            Flow speed [m/s].

        Raises
        ------
        ConfigError
            If the last axis is not the mapping's O coefficients.
        """
        c = _check_query(coefficients, self.n_inputs_)
        alpha, speed = self._predict(c.reshape(-1, self.n_inputs_))
        return alpha.reshape(c.shape[:-1]), speed.reshape(c.shape[:-1])
