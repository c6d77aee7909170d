"""The thesis' coefficient -> (alpha, Q) network (section 3.2), trained by Levenberg-Marquardt.

One hidden layer of tanh units, linear output, inputs and outputs scaled to
[-1, 1] (MATLAB's ``mapminmax``), trained by Levenberg-Marquardt
(``scipy.optimize.least_squares(method="lm")``, i.e. MINPACK) with a train /
validation / test split, early stopping on the validation error and several
random restarts.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from .._docstrings import fill
from ..errors import ConfigError, ModelFileError
from .base import LIBRARY_PARAMETERS
from .mapping import FittedMapping, _check_training, rmse_report

__all__ = ["MLPMapping"]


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


class MLPMapping(FittedMapping):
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

    @classmethod
    def from_settings(cls, section, hidden=None):
        """The network a scenario's ``mapping`` section describes.

        Parameters
        ----------
        section : lateralline.scenario.sections.MappingSection
            ``hidden``, ``restarts``, ``validation_fraction``, ``test_fraction``,
            ``max_epochs``, ``patience`` and ``seed``.
        hidden : int, optional
            Replaces ``section.hidden``.

        Returns
        -------
        MLPMapping
            Not fitted.
        """
        return cls(
            hidden or section.hidden, restarts=section.restarts, validation_fraction=section.validation_fraction,
            test_fraction=section.test_fraction, max_epochs=section.max_epochs, patience=section.patience, seed=section.seed,
        )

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

    @fill(library=LIBRARY_PARAMETERS)
    def fit(self, coefficients, alpha, speed, progress=None):
        """Train on library coefficients and their flow parameters.

        {library}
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

    def _predict(self, flat):
        out = self._out.inverse(self._forward(self._theta, self._in.forward(flat))[0])
        return out[:, 0], out[:, 1]

    def to_arrays(self):
        """The fitted network as plain arrays and attributes.

        Returns
        -------
        arrays : dict of numpy.ndarray
            ``theta`` (all weights, flattened), ``input_range`` (2, O) and
            ``output_range`` (2, 2).
        attrs : dict
            ``hidden``, ``epochs`` and ``seed``.
        """
        arrays = {"theta": self._theta, "input_range": self.input_range_, "output_range": self.output_range_}
        return arrays, {"hidden": self.hidden, "epochs": int(self.epochs_), "seed": self.seed}

    @classmethod
    def from_arrays(cls, arrays, attrs):
        """The fitted network back from :meth:`to_arrays`.

        Parameters
        ----------
        arrays : dict of numpy.ndarray
            ``theta`` (H (O + 3) + 2,), ``input_range`` (2, O), ``output_range`` (2, 2).
        attrs : dict
            ``hidden`` (H), ``epochs``, ``seed``.

        Returns
        -------
        MLPMapping

        Raises
        ------
        ModelFileError
            If the number of weights does not match the sizes.
        """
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
