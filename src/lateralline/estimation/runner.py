"""One loop over a batch of measurements for every filter: predict over each interval, update, record (filterpy's ``batch_filter``).

The studies call :func:`run_filter` instead of writing the per-sample loop
themselves; what is kept of each sample is named in ``record`` (fields of
:class:`~lateralline.estimation.FilterEstimate`, or a function of the filter
and its estimate, like filterpy's ``Saver`` or the collectors of particles).
"""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError

__all__ = ["run_filter"]


def _intervals(times, n):
    """The step before each sample [s] (the first is unused): from sample times, or one uniform interval."""
    if np.ndim(times) == 0:
        return np.full(n, float(times))
    times = np.asarray(times, dtype=float)
    if times.shape != (n,):
        raise ConfigError(f"need one time per sample ({n}), got shape {times.shape}")
    return np.concatenate([[0.0], np.diff(times)])


def run_filter(filt, readings, times, inputs=None, record=("map", "mean", "cov"), prior=None, independent=False):
    """Run a filter over a batch of measurements, sample by sample, and stack what each sample records.

    Sample ``k`` is predicted over the interval since sample ``k - 1`` with
    ``inputs[k]`` as the known input (:meth:`Filter.predict`), then updated
    with ``readings[k]`` (:meth:`Filter.update`); a row that is None or all
    NaN skips the update.

    Parameters
    ----------
    filt : Filter
        The filter (:class:`~lateralline.estimation.Filter`), reset to
        ``prior`` before the first sample.
    readings : array_like, shape (T, K)
        The measurement model's outputs of each sample (``model.observe`` of
        its readings, e.g. pressure differences [Pa]); NaN entries are missing.
    times : numpy.ndarray, shape (T,), or float
        Sample times [s], increasing; or the one interval between uniformly
        spaced samples [s].  Unused when ``independent``.
    inputs : array_like, shape (T, ...), optional
        The known input over the interval before each sample (e.g. the turn
        rate [rad/s]); the first is unused.  None: no input.
    record : sequence of str or callable
        Attributes of the :class:`~lateralline.estimation.FilterEstimate` to
        keep (``"map"``, ``"mean"``, ``"cov"``, ``"misfit"``, ...), or a
        function ``record(filt, estimate) -> dict`` of the values to keep.
    prior : object, optional
        The prior of :meth:`Filter.reset` (the filter's own default if None).
    independent : bool
        Every sample starts again from ``prior`` (independent snapshots): no
        prediction, each estimate from one sample only.

    Returns
    -------
    dict of str to numpy.ndarray
        Each recorded value stacked over the samples, shape (T, ...).

    Raises
    ------
    ConfigError
        If ``times`` does not have one entry per sample.
    """
    n = len(readings)
    steps = None if independent else _intervals(times, n)
    keep = record if callable(record) else (lambda f, est: {name: getattr(est, name) for name in record})
    out = {}
    filt.reset(prior)
    for k in range(n):
        if independent and k:
            filt.reset(prior)
        elif k:
            filt.predict(steps[k], None if inputs is None else inputs[k])
        row = keep(filt, filt.update(readings[k]))
        for name, value in row.items():
            out.setdefault(name, []).append(value)
    return {name: np.array(values) for name, values in out.items()}
