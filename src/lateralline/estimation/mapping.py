"""From POD coefficients to the flow parameters (angle of attack, speed) (thesis section 3.2).

Two mappings with the same interface, ``fit(coefficients, alpha, speed)``
returning ``self`` and ``predict(coefficients) -> (alpha, speed)``:

* :class:`MLPMapping`, the thesis' network: one hidden layer of tanh units,
  linear output, inputs and outputs scaled to [-1, 1], trained by
  Levenberg-Marquardt (``scipy.optimize.least_squares(method="lm")``, i.e.
  MINPACK) with a train / validation / test split, early stopping on the
  validation error and several random restarts;
* :class:`InterpolationMapping`, an exact baseline for a library on a regular
  (Q, alpha) grid: cubic splines give the coefficients as a function of
  (Q, alpha), and a query is mapped back by Gauss-Newton least squares on
  that surface (exact inverse when the surface has as many dimensions as the
  coefficients, the nearest point of the surface otherwise).

Both save to and load from netCDF (no pickle); :func:`load_mapping` checks
that the file belongs to the POD model it is used with.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import xarray as xr
from scipy.interpolate import RectBivariateSpline
from scipy.optimize import least_squares

from .errors import ConfigError, ModelFileError

__all__ = ["MLPMapping", "InterpolationMapping", "pod_fingerprint", "load_mapping", "rmse_report"]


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


class _StopTraining(Exception):
    """Raised inside the residual function to end a Levenberg-Marquardt run early."""


class _Scaler:
    """Affine map of each column from [lo, hi] to [-1, 1] (MATLAB's mapminmax)."""

    def __init__(self, lo, hi):
        self.lo = np.asarray(lo, dtype=float)
        self.hi = np.asarray(hi, dtype=float)
        self.half = np.where(self.hi > self.lo, 0.5 * (self.hi - self.lo), 1.0)
        self.mid = 0.5 * (self.hi + self.lo)

    def forward(self, x):
        return (x - self.mid) / self.half

    def inverse(self, y):
        return y * self.half + self.mid


class _Saveable:
    """``save`` for the mappings (each defines ``kind``, ``_arrays`` and ``_attrs``)."""

    def save(self, path, pod=None):
        """Write to netCDF; see :func:`load_mapping`.

        Parameters
        ----------
        path : str or pathlib.Path
        pod : POD, optional
            The model the mapping was trained on; its fingerprint is stored so
            that loading with another model fails.
        """
        _save(self, path, pod)


class MLPMapping(_Saveable):
    """One-hidden-layer tanh network from O coefficients to (alpha, speed).

    Parameters
    ----------
    hidden : int
        Hidden units (the thesis: 10).
    restarts : int
        Random initialisations; the one with the lowest validation error is kept.
    validation_fraction, test_fraction : float
        Shares of the training data held out (MATLAB's defaults: 0.15 each).
    max_epochs : int
        Upper limit on Levenberg-Marquardt iterations per restart.
    patience : int
        Stop after this many epochs without a lower validation error
        (MATLAB's ``max_fail``: 6).
    seed : int
        Seeds the split and the initial weights.

    Attributes
    ----------
    weights_ : dict of numpy.ndarray
        ``W1`` (H, O), ``b1`` (H,), ``W2`` (2, H), ``b2`` (2,), acting on scaled data.
    input_range_, output_range_ : numpy.ndarray, shape (2, O) and (2, 2)
        Rows: minimum and maximum used for the [-1, 1] scaling; outputs are
        (alpha [rad], speed [m/s]).
    split_ : dict of numpy.ndarray of int
        Indices of the ``train``, ``validation`` and ``test`` samples.
    errors_ : dict of dict
        RMS errors per split (see :func:`rmse_report`).
    epochs_ : int
        Epochs of the kept restart (at its best validation error).
    """

    kind = "mlp"

    def __init__(self, hidden=10, *, restarts=5, validation_fraction=0.15, test_fraction=0.15, max_epochs=500, patience=6, seed=0):
        if int(hidden) < 1:
            raise ConfigError(f"the hidden layer needs at least one unit, got {hidden!r}")
        if int(restarts) < 1:
            raise ConfigError(f"restarts must be at least 1, got {restarts!r}")
        if not (0 < validation_fraction < 1 and 0 <= test_fraction < 1 and validation_fraction + test_fraction < 0.9):
            raise ConfigError(
                f"validation and test fractions must leave at least 10 % for training, got {validation_fraction!r}, {test_fraction!r}"
            )
        if int(max_epochs) < 1 or int(patience) < 1:
            raise ConfigError(f"max_epochs and patience must be positive, got {max_epochs!r}, {patience!r}")
        self.hidden = int(hidden)
        self.restarts = int(restarts)
        self.validation_fraction = float(validation_fraction)
        self.test_fraction = float(test_fraction)
        self.max_epochs = int(max_epochs)
        self.patience = int(patience)
        self.seed = int(seed)

    # -- the network -------------------------------------------------------
    def _unpack(self, theta, o):
        h = self.hidden
        w1 = theta[: h * o].reshape(h, o)
        b1 = theta[h * o : h * o + h]
        w2 = theta[h * o + h : h * o + h + 2 * h].reshape(2, h)
        b2 = theta[h * o + 3 * h :]
        return w1, b1, w2, b2

    def _forward(self, theta, x):
        w1, b1, w2, b2 = self._unpack(theta, x.shape[1])
        act = np.tanh(x @ w1.T + b1)
        return act @ w2.T + b2, act

    def _residuals(self, theta, x, y):
        return (self._forward(theta, x)[0] - y).ravel()

    def _jacobian(self, theta, x, y):
        m, o = x.shape
        h = self.hidden
        w1, _, w2, _ = self._unpack(theta, o)
        _, act = self._forward(theta, x)
        dact = 1.0 - act**2  # (M, H)
        jac = np.zeros((m, 2, theta.size))
        for k in range(2):
            g = dact * w2[k]  # d out_k / d pre-activation, (M, H)
            jac[:, k, : h * o] = (g[:, :, None] * x[:, None, :]).reshape(m, h * o)
            jac[:, k, h * o : h * o + h] = g
            jac[:, k, h * o + h + k * h : h * o + h + (k + 1) * h] = act
            jac[:, k, h * o + 3 * h + k] = 1.0
        return jac.reshape(2 * m, theta.size)

    def _initial(self, rng, o):
        h = self.hidden
        w1 = rng.uniform(-1.0, 1.0, (h, o)) * np.sqrt(3.0 / o)
        b1 = rng.uniform(-1.0, 1.0, h)
        w2 = rng.uniform(-1.0, 1.0, (2, h)) * np.sqrt(3.0 / h)
        return np.concatenate([w1.ravel(), b1, w2.ravel(), np.zeros(2)])

    def _train_once(self, theta, xs, ys, train, val):
        """One uninterrupted Levenberg-Marquardt run with early stopping on the validation error.

        MINPACK keeps its damping across iterations; every evaluation that
        lowers the training cost below its best so far is an accepted
        iterate (an *epoch*), at which the validation error is checked.
        After ``patience`` epochs without a lower validation error, or
        ``max_epochs`` epochs, the run is stopped from inside the residual
        function; the weights of the lowest validation error are kept.
        """
        x_t, y_t, x_v, y_v = xs[train], ys[train], xs[val], ys[val]
        st = {"train": np.inf, "val": np.inf, "best": theta.copy(), "epoch": 0, "best_epoch": 0, "stall": 0}

        def residuals(th):
            r = self._residuals(th, x_t, y_t)
            cost = float(r @ r)
            if cost < st["train"] * (1.0 - 1e-12):
                st["train"] = cost
                st["epoch"] += 1
                err = float(np.mean((self._forward(th, x_v)[0] - y_v) ** 2))
                if err < st["val"] * (1.0 - 1e-9):
                    st.update(val=err, best=th.copy(), best_epoch=st["epoch"], stall=0)
                else:
                    st["stall"] += 1
                if st["stall"] >= self.patience or st["epoch"] >= self.max_epochs:
                    raise _StopTraining
            return r

        try:
            least_squares(residuals, theta, jac=lambda th: self._jacobian(th, x_t, y_t), method="lm",
                          max_nfev=50 * self.max_epochs)
        except _StopTraining:
            pass
        return st["best"], st["val"], st["best_epoch"]

    def fit(self, coefficients, alpha, speed, progress=None):
        """Train on library coefficients and their flow parameters.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (M, O)
            POD coefficients of the training snapshots.
        alpha : numpy.ndarray, shape (M,)
            Their angles of attack [rad].
        speed : numpy.ndarray, shape (M,)
            Their flow speeds [m/s].
        progress : callable, optional
            Called as ``progress(r, restarts)`` after each restart.

        Returns
        -------
        MLPMapping
            ``self``, fitted.
        """
        c, a, q = _check_training(coefficients, alpha, speed)
        m, o = c.shape
        n_val = max(1, int(round(self.validation_fraction * m)))
        n_test = int(round(self.test_fraction * m))
        if m - n_val - n_test < 2:
            raise ConfigError(f"{m} training samples are too few for a train / validation / test split")
        n_weights = self.hidden * (o + 3) + 2
        n_train = m - n_val - n_test
        if 2 * n_train < n_weights:
            raise ConfigError(
                f"a network of {self.hidden} hidden units has {n_weights} weights but the {n_train} training samples give only "
                f"{2 * n_train} residuals (Levenberg-Marquardt needs at least as many): use fewer hidden units "
                f"(at most {max(1, (2 * n_train - 2) // (o + 3))}) or a finer library"
            )
        rng = np.random.default_rng(self.seed)
        perm = rng.permutation(m)
        split = {"validation": np.sort(perm[:n_val]), "test": np.sort(perm[n_val : n_val + n_test]), "train": np.sort(perm[n_val + n_test :])}
        y = np.stack([a, q], axis=1)
        self._in = _Scaler(c.min(axis=0), c.max(axis=0))
        self._out = _Scaler(y.min(axis=0), y.max(axis=0))
        xs, ys = self._in.forward(c), self._out.forward(y)
        best = (None, np.inf, 0)
        for r in range(self.restarts):
            trial = self._train_once(self._initial(rng, o), xs, ys, split["train"], split["validation"])
            if trial[1] < best[1]:
                best = trial
            if progress is not None:
                progress(r + 1, self.restarts)
        theta, _, self.epochs_ = best
        self._set(theta, o)
        self.split_ = split
        self.errors_ = {name: rmse_report(*self.predict(c[idx]), a[idx], q[idx]) for name, idx in split.items() if idx.size}
        return self

    def _set(self, theta, o):
        self._theta = np.asarray(theta, dtype=float)
        self.n_inputs_ = int(o)
        w1, b1, w2, b2 = self._unpack(self._theta, o)
        self.weights_ = {"W1": w1, "b1": b1, "W2": w2, "b2": b2}
        self.input_range_ = np.stack([self._in.lo, self._in.hi])
        self.output_range_ = np.stack([self._out.lo, self._out.hi])

    def predict(self, coefficients):
        """Flow parameters of coefficient vectors.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (..., O)

        Returns
        -------
        alpha : numpy.ndarray, shape (...)
            Angle of attack [rad].
        speed : numpy.ndarray, shape (...)
            Flow speed [m/s].
        """
        c = _check_query(coefficients, self.n_inputs_)
        flat = c.reshape(-1, self.n_inputs_)
        out = self._out.inverse(self._forward(self._theta, self._in.forward(flat))[0])
        return out[:, 0].reshape(c.shape[:-1]), out[:, 1].reshape(c.shape[:-1])

    def _arrays(self):
        return {"theta": self._theta, "input_range": self.input_range_, "output_range": self.output_range_}

    def _attrs(self):
        return {"hidden": self.hidden, "epochs": int(self.epochs_), "seed": self.seed}

    @classmethod
    def _from_arrays(cls, arrays, attrs):
        obj = cls(hidden=int(attrs["hidden"]), seed=int(attrs["seed"]))
        obj._in = _Scaler(*arrays["input_range"])
        obj._out = _Scaler(*arrays["output_range"])
        obj.epochs_ = int(attrs["epochs"])
        obj.split_, obj.errors_ = {}, {}
        o = arrays["input_range"].shape[1]
        if arrays["theta"].shape != (obj.hidden * (o + 3) + 2,):
            raise ModelFileError(f"mapping weights have {arrays['theta'].size} values, expected {obj.hidden * (o + 3) + 2}")
        obj._set(arrays["theta"], o)
        return obj


class InterpolationMapping(_Saveable):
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

    def predict(self, coefficients):
        """Flow parameters of coefficient vectors.

        Parameters
        ----------
        coefficients : numpy.ndarray, shape (..., O)

        Returns
        -------
        alpha : numpy.ndarray, shape (...)
            Angle of attack [rad], within the library's range.
        speed : numpy.ndarray, shape (...)
            Flow speed [m/s], within the library's range.
        """
        c = _check_query(coefficients, self.n_inputs_)
        target = c.reshape(-1, self.n_inputs_) / self._scale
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
        return a.reshape(c.shape[:-1]), q.reshape(c.shape[:-1])

    def _arrays(self):
        return {"speed_axis": self.speed_axis_, "alpha_axis": self.alpha_axis_, "grid_coefficients": self.grid_coefficients_}

    def _attrs(self):
        return {"iterations": self.iterations}

    @classmethod
    def _from_arrays(cls, arrays, attrs):
        obj = cls(iterations=int(attrs["iterations"]))
        g = arrays["grid_coefficients"]
        if g.ndim != 3 or g.shape[:2] != (arrays["speed_axis"].size, arrays["alpha_axis"].size):
            raise ModelFileError(f"interpolation grid of shape {g.shape} does not match its axes")
        obj._set(arrays["speed_axis"], arrays["alpha_axis"], g)
        obj.errors_ = {}
        return obj


_KINDS = {"mlp": MLPMapping, "interpolation": InterpolationMapping}


def _dataset(mapping, pod):
    data = {}
    for name, arr in mapping._arrays().items():
        arr = np.asarray(arr, dtype=float)
        data[name] = ([f"{name}_{i}" for i in range(arr.ndim)], arr)
    attrs = {"lateralline_mapping": mapping.kind, "n_inputs": int(mapping.n_inputs_), **mapping._attrs()}
    if pod is not None:
        data["pod_fingerprint"] = (["fingerprint"], pod_fingerprint(pod, mapping.n_inputs_))
        attrs["pod_formulation"] = pod.formulation
    return xr.Dataset(data, attrs=attrs)


def _save(mapping, path, pod):
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    try:
        _dataset(mapping, pod).to_netcdf(tmp, engine="h5netcdf")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def load_mapping(path, pod=None):
    """Read a mapping written by ``save``; never executes code from the file.

    Parameters
    ----------
    path : str or pathlib.Path
    pod : POD, optional
        If given, the file's stored fingerprint must match this model's first
        modes (same formulation, singular values and probe values).

    Returns
    -------
    MLPMapping or InterpolationMapping

    Raises
    ------
    ModelFileError
        If the file is unreadable, is not a mapping, or does not match ``pod``.
    """
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except (OSError, ValueError) as exc:
        raise ModelFileError(f"cannot read mapping file {str(path)!r}: {exc}") from None
    kind = ds.attrs.get("lateralline_mapping")
    if kind not in _KINDS:
        raise ModelFileError(f"{str(path)!r} is not a lateralline mapping file (kind {kind!r})")
    arrays = {name: np.asarray(ds[name].values, dtype=float) for name in ds.data_vars if name != "pod_fingerprint"}
    try:
        mapping = _KINDS[kind]._from_arrays(arrays, ds.attrs)
    except KeyError as exc:
        raise ModelFileError(f"mapping file {str(path)!r} lacks {exc}") from None
    if pod is not None:
        if "pod_fingerprint" not in ds:
            raise ModelFileError(f"mapping file {str(path)!r} does not record the POD model it was trained on")
        if ds.attrs.get("pod_formulation") != pod.formulation:
            raise ModelFileError(
                f"mapping file {str(path)!r} was trained on a {ds.attrs.get('pod_formulation')!r} POD, "
                f"the model is {pod.formulation!r}"
            )
        if mapping.n_inputs_ > pod.n_available:
            raise ModelFileError(f"mapping file {str(path)!r} uses {mapping.n_inputs_} modes, the model has {pod.n_available}")
        ref = pod_fingerprint(pod, mapping.n_inputs_)
        stored = np.asarray(ds["pod_fingerprint"].values, dtype=float)
        if stored.shape != ref.shape or not np.allclose(stored, ref, rtol=1e-6, atol=1e-12 * np.abs(ref).max()):
            raise ModelFileError(f"mapping file {str(path)!r} was trained on a different POD model (fingerprint mismatch)")
    return mapping
