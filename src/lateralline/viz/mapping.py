"""Figures of the mapping comparison (section 3.2) and of the panel method's surface pressure."""

from __future__ import annotations

import numpy as np

from .common import panels

__all__ = ["plot_mapping_comparison", "plot_cp"]


def plot_mapping_comparison(comparison, axes=None):
    """Off-library and validation RMS errors of alpha and Q for each network size and the interpolation baseline.

    Parameters
    ----------
    comparison : MappingComparison
        The errors to draw.
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes: alpha and Q errors.

    Returns
    -------
    matplotlib.figure.Figure
    """
    names = list(comparison.errors)
    fig, grid = panels(axes, 1, 2, figsize=(9, 3.5), constrained_layout=True)
    axes = grid[0]
    x = np.arange(len(names))
    for ax, key, label in ((axes[0], "alpha_deg", "α RMS error [deg]"), (axes[1], "speed_m_s", "Q RMS error [m/s]")):
        for off, split in ((-0.2, "validation"), (0.2, "off_library")):
            vals = [comparison.errors[n].get(split, {}).get(key, np.nan) for n in names]
            ax.bar(x + off, np.maximum(vals, 1e-12), width=0.4, label=split.replace("_", "-"))
        ax.set_yscale("log")
        ax.set_xticks(x, names, rotation=30, fontsize=8)
        ax.set_ylabel(label)
        ax.grid(True, axis="y", alpha=0.3)
    axes[0].legend(fontsize=8)
    fig.suptitle(f"coefficient → (α, Q) mapping, {comparison.formulation} POD, {comparison.n_modes} modes", fontsize=10)
    return fig


def plot_cp(solution, name="", axes=None):
    """Surface pressure coefficient against x/c, suction up (the Cp axis is inverted), with the contour below.

    Parameters
    ----------
    solution : PanelSolution
        A panel-method solution whose nodes are chord-normalised (x/c from 0 to 1).
    name : str
        Body name for the title.
    axes : array_like of matplotlib.axes.Axes, optional
        Two axes: Cp, and the contour.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, grid = panels(axes, 2, 1, figsize=(7, 5.2), sharex=True, height_ratios=[3, 1], constrained_layout=True)
    a1, a2 = grid[:, 0]
    z, cp = solution.z, solution.cp
    half = int(np.argmin(z.real))
    a1.plot(z.real[: half + 1], cp[: half + 1], "-", color="C3", label="upper side (trailing edge to head)")
    a1.plot(z.real[half:], cp[half:], "-", color="C0", label="lower side")
    a1.invert_yaxis()
    a1.set_ylabel("pressure coefficient Cp [-] (axis inverted: suction up)")
    a1.axhline(0.0, color="0.6", lw=0.6)
    a1.grid(True, alpha=0.3)
    a1.legend(fontsize=8)
    a1.set_title(f"{name}: α = {np.degrees(solution.alpha):.3g}°, cl = {solution.cl:.4f}, {z.size - 1} panels")
    a2.fill(z.real, z.imag, color="0.35")
    a2.set_aspect("equal")
    a2.set_xlabel("x/c [-]")
    a2.set_ylabel("y/c [-]")
    return fig
