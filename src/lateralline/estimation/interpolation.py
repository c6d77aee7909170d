"""The exact coefficient -> (alpha, Q) baseline: inverting spline surfaces of a regular library.

Cubic splines give the coefficients as a function of (Q, alpha) over the
library's regular grid, and a query is mapped back by Gauss-Newton least
squares on that surface (exact inverse when the surface has as many
dimensions as the coefficients, the nearest point of the surface otherwise).
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import RectBivariateSpline

from ..errors import ConfigError, ModelFileError
from .mapping import FittedMapping, _check_training, rmse_report

__all__ = ["InterpolationMapping"]


class InterpolationMapping(FittedMapping):
    """Exact baseline: invert spline surfaces c_i(Q, alpha) of a regular library.

    Parameters
    ----------
    iterations : int
        Gauss-Newton iterations per query.

    Attributes
    ----------
    speed_axis_, alpha_axis_ : numpy.ndarray, shape (nQ,) and (nA,)
        The library's regular grid [m/s], [rad].
    grid_coefficients_ : numpy.ndarray, shape (nQ, nA, O)
        Library coefficients on that grid.
    """

    kind = "interpolation"

    def __init__(self, iterations=12):
        if int(iterations) < 1:
            raise ConfigError(f"iterations must be at least 1, got {iterations!r}")
        self.iterations = int(iterations)

    @classmethod
    def from_settings(cls, section, hidden=None):
        """The baseline for a scenario's ``mapping`` section (which it does not need).

        Parameters
        ----------
        section : lateralline.scenario.sections.MappingSection
            Unused: the baseline has no training settings.
        hidden : int, optional
            Unused (a network setting).

        Returns
        -------
        InterpolationMapping
            Not fitted.
        """
        return cls()

    def fit(self, coefficients, alpha, speed, progress=None):
        """Fit splines through the library's coefficients over its (Q, alpha) grid.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (M, O)
        alpha : numpy.ndarray, shape (M,)
            [rad]; together with ``speed`` must form a full regular grid.
        speed : numpy.ndarray, shape (M,)
            [m/s]
        progress : callable, optional
            Unused (fitting is immediate); accepted for a common interface.

        Returns
        -------
        InterpolationMapping
            ``self``, fitted.

        Raises
        ------
        ConfigError
            If the samples do not form a regular grid of at least 4 x 4.
        """
        c, a, q = _check_training(coefficients, alpha, speed)
        qs, iq = np.unique(np.round(q, 12), return_inverse=True)
        as_, ia = np.unique(np.round(a, 12), return_inverse=True)
        if qs.size < 4 or as_.size < 4 or qs.size * as_.size != c.shape[0]:
            raise ConfigError(
                f"the interpolation mapping needs the library on a full regular (Q, alpha) grid of at least 4 x 4, "
                f"got {c.shape[0]} samples over {qs.size} speeds and {as_.size} angles"
            )
        grid = np.full((qs.size, as_.size, c.shape[1]), np.nan)
        grid[iq, ia] = c
        if np.isnan(grid).any():
            raise ConfigError("the library repeats a (Q, alpha) pair and misses another: not a regular grid")
        self._set(qs, as_, grid)
        self.errors_ = {"train": rmse_report(*self.predict(c), a, q)}
        return self

    def _set(self, qs, as_, grid):
        self.speed_axis_, self.alpha_axis_, self.grid_coefficients_ = qs, as_, grid
        self.n_inputs_ = grid.shape[2]
        self._splines = [RectBivariateSpline(qs, as_, grid[:, :, i], kx=3, ky=3) for i in range(self.n_inputs_)]
        flat = grid.reshape(-1, self.n_inputs_)
        self._scale = np.where(flat.std(axis=0) > 0, flat.std(axis=0), 1.0)
        self._nodes = flat / self._scale
        self._node_q, self._node_a = np.meshgrid(qs, as_, indexing="ij")

    def _surface(self, q, a):
        val = np.stack([s.ev(q, a) for s in self._splines], axis=-1) / self._scale
        dq = np.stack([s.ev(q, a, dx=1) for s in self._splines], axis=-1) / self._scale
        da = np.stack([s.ev(q, a, dy=1) for s in self._splines], axis=-1) / self._scale
        return val, dq, da

    def _predict(self, flat):
        target = flat / self._scale
        # start from the nearest library node
        near = np.empty(target.shape[0], dtype=int)
        for s in range(0, target.shape[0], 4096):
            blk = target[s : s + 4096]
            d2 = (blk**2).sum(1)[:, None] - 2.0 * blk @ self._nodes.T + (self._nodes**2).sum(1)[None, :]
            near[s : s + 4096] = np.argmin(d2, axis=1)
        q = self._node_q.ravel()[near].copy()
        a = self._node_a.ravel()[near].copy()
        qlo, qhi, alo, ahi = self.speed_axis_[0], self.speed_axis_[-1], self.alpha_axis_[0], self.alpha_axis_[-1]
        for _ in range(self.iterations):
            val, dq, da = self._surface(q, a)
            r = val - target
            # normal equations of the 2-parameter least-squares step, per query
            jqq, jqa, jaa = (dq * dq).sum(-1), (dq * da).sum(-1), (da * da).sum(-1)
            gq, ga = (dq * r).sum(-1), (da * r).sum(-1)
            det = jqq * jaa - jqa**2
            ok = det > 1e-30 * np.maximum(jqq * jaa, 1e-300)
            det = np.where(ok, det, 1.0)
            step_q = np.where(ok, -(jaa * gq - jqa * ga) / det, 0.0)
            step_a = np.where(ok, -(jqq * ga - jqa * gq) / det, 0.0)
            q = np.clip(q + step_q, qlo, qhi)
            a = np.clip(a + step_a, alo, ahi)
        return a, q

    def to_arrays(self):
        """The fitted surfaces as plain arrays and attributes.

        Returns
        -------
        arrays : dict of numpy.ndarray
            ``speed_axis`` (nQ,), ``alpha_axis`` (nA,) and
            ``grid_coefficients`` (nQ, nA, O).
        attrs : dict
            ``iterations``.
        """
        arrays = {"speed_axis": self.speed_axis_, "alpha_axis": self.alpha_axis_, "grid_coefficients": self.grid_coefficients_}
        return arrays, {"iterations": self.iterations}

    @classmethod
    def from_arrays(cls, arrays, attrs):
        """The fitted mapping back from :meth:`to_arrays`.

        Parameters
        ----------
        arrays : dict of numpy.ndarray
            ``speed_axis`` (nQ,), ``alpha_axis`` (nA,), ``grid_coefficients`` (nQ, nA, O).
        attrs : dict
            ``iterations``.

        Returns
        -------
        InterpolationMapping

        Raises
        ------
        ModelFileError
            If the grid does not match its axes.
        """
        obj = cls(iterations=int(attrs["iterations"]))
        g = arrays["grid_coefficients"]
        if g.ndim != 3 or g.shape[:2] != (arrays["speed_axis"].size, arrays["alpha_axis"].size):
            raise ModelFileError(f"interpolation grid of shape {g.shape} does not match its axes")
        obj._set(arrays["speed_axis"], arrays["alpha_axis"], g)
        obj.errors_ = {}
        return obj
