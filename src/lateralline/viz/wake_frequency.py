"""Figure of the cross-wake study: shedding-phase error and Strouhal number, frequency-estimating against fixed filter."""

from __future__ import annotations

import numpy as np

from ..errors import ConfigError
from .common import panels

__all__ = ["plot_wake_frequency"]

_STYLE = {"frequency": ("C0", "-", "s estimated"), "fixed": ("C3", "--", "s = 1 (fixed frequency)")}


def plot_wake_frequency(study, window="transient", n_probes=4, coefficient_std=None, seed=0, axes=None):
    """Phase error, Strouhal number and DNS amplitude over one DNS window, both filters.

    Parameters
    ----------
    study : FrequencyStudy
        From :func:`~lateralline.studies.wake_frequency.run_wake_frequency_study`.
    window : str
        ``"transient"`` or ``"limit cycle"``.
    n_probes : int
        Probe count of the runs drawn.
    coefficient_std : float, optional
        Process noise of the runs drawn (default: the smallest in the study).
    seed : int
        Noise seed of the runs drawn.
    axes : array_like of matplotlib.axes.Axes, optional
        Three axes (stacked); a new figure if None.

    Returns
    -------
    matplotlib.figure.Figure
    """
    q = min(r.coefficient_std for r in study.runs) if coefficient_std is None else coefficient_std
    chosen = [r for r in study.runs if (r.window, r.n_probes, r.coefficient_std, r.seed) == (window, n_probes, q, seed)]
    if not chosen:
        raise ConfigError(f"the study has no run with window {window!r}, N = {n_probes}, process noise {q:g}, seed {seed}")
    fig, ax = panels(axes, 3, 1, figsize=(9, 8))
    ax = np.asarray(ax).ravel()
    for run in chosen:
        colour, ls, label = _STYLE[run.filter]
        ax[0].plot(run.times, run.phase_error_deg, ls, color=colour, lw=1.0, label=label)
        ax[1].plot(run.times, run.strouhal, ls, color=colour, lw=1.2, label=label)
    ax[1].axhline(study.reference_strouhal, color="k", lw=0.8, ls=":", label=f"DNS limit cycle {study.reference_strouhal:.4f} (zero crossings)")
    ax[1].axhline(study.training_strouhal, color="0.5", lw=0.8, ls="-.", label=f"training (OpenFOAM) {study.training_strouhal:.4f}")
    ax[2].plot(chosen[0].times, chosen[0].amplitude, color="k", lw=1.0)
    ax[0].set_ylabel("phase error, estimate − DNS [deg]")
    ax[0].set_ylim(-90, 90)
    ax[1].set_ylabel("Strouhal number fD/U")
    ax[2].set_ylabel("DNS amplitude |(a₁, a₂)|")
    ax[2].set_xlabel("t [D/U]")
    ax[0].set_title(f"trained on OpenFOAM (unconfined), tested on the Nek5000 DNS ({window}): N = {n_probes} probes, seed {seed}", fontsize=9)
    for a in ax:
        a.grid(alpha=0.3)
    ax[0].legend(fontsize=7)
    ax[1].legend(fontsize=7)
    return fig
