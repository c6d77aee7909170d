"""The cost of a scenario before anything is allocated: memory and time of each part of the offline and live stages.

:func:`estimate_cost` predicts, from the settings alone, the peak memory and
the run time of the snapshot library and its POD (the field grid), the probe
ring, the panel solve, the filter grid (per update and over the simulated
run) and the placement sweep.  :func:`check_budget` refuses a scenario whose
largest part exceeds the budget, ``run.memory_limit_gb`` (default 4 GB) and
``run.time_limit_s`` (default 3600 s): one line naming the part, its cost,
the keys that set it and the key that raises the budget.  The constants
were measured on one core of a 2020s x86-64 machine (the default scenario:
0.37 GB and about 10 s); they are accurate to a factor of about three, which
is enough to refuse a field grid of 1e5 x 1e5 points or 1e5 panels at once,
instead of a MemoryError minutes later.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import ConfigError
from .sections import filter_kind

__all__ = ["Cost", "estimate_cost", "check_budget"]

_GB = 1e9
#: measured: bytes per (snapshot x field point) of the library, its SVD and the error maps (components)
_LIBRARY_BYTES = 130.0
#: measured: seconds per (snapshot^2 x field point) of the thin SVD, and per (snapshot x point) of the fields
_SVD_SECONDS, _FIELD_SECONDS = 5e-9, 2e-7
#: measured: seconds per filter node and update (likelihood, prediction, posterior summary)
_NODE_SECONDS = 4.5e-7
#: bytes per filter node: nodes, predictions and whitened predictions, densities, the mapping at each node
_NODE_BYTES = 8.0
_FLOPS = 1e9  # dense linear algebra, one core


@dataclass(frozen=True)
class Cost:
    """The predicted cost of one part of a scenario.

    Parameters
    ----------
    part : str
        ``"library"``, ``"probes"``, ``"panels"``, ``"filter"``, ``"run"`` or ``"placement"``.
    bytes : float
        Peak memory [bytes].
    seconds : float
        Run time [s].
    keys : str
        The settings that set it, for the message.
    detail : str
        The sizes behind it (``"231 snapshots x 9.9e+03 points"``).
    """

    part: str
    bytes: float
    seconds: float
    keys: str
    detail: str


def _count(lo, hi, step):
    return int(math.floor((hi - lo) / step + 1e-9)) + 1


def _sensors(sc):
    s = sc.sensors
    return len(s.coordinates_m or s.arc_fractions or s.angles_deg)


def _hypotheses(sc):
    """How many points the filter of ``filter.kind`` evaluates per update (its largest set)."""
    fs, o = sc.filter, sc.pod.n_modes
    kind = filter_kind(fs.kind, o)[0]
    if kind in ("grid", "moving_grid"):  # the moving grid's first update is on the dense lattice
        return math.inf if o * math.log10(max(fs.grid_points, 1)) > 300 else float(fs.grid_points) ** o
    if kind == "particle":
        return 20.0 * fs.particles  # the first, broad update uses a cloud 20 times larger
    return 2.0 * o + 1.0  # the Gaussian filters: sigma points


def estimate_cost(sc, parts=("library", "probes", "panels", "filter", "run")):
    """Predicted memory and time of the parts of a scenario, from its settings alone.

    Parameters
    ----------
    sc : Scenario
        Read (bounds checked), not necessarily resolved.
    parts : sequence of str
        Which parts to estimate (``"placement"`` as well for ``place-sensors``).

    Returns
    -------
    list of Cost
    """
    lib, f, fs = sc.library, sc.field, sc.filter
    m = _count(lib.speed_min_m_s, lib.speed_max_m_s, lib.speed_step_m_s) * _count(lib.alpha_min_deg, lib.alpha_max_deg, lib.alpha_step_deg)
    p = float(f.nx) * float(f.ny)
    n = _sensors(sc)
    k = n * (n - 1) // 2
    o = sc.pod.n_modes
    nodes = _hypotheses(sc)
    samples = max(sc.motion.duration_s * sc.motion.sample_rate_hz, sc.control.duration_s * sc.motion.sample_rate_hz) + 1
    probes = 360.0 / lib.probe_step_deg + n
    panels = float(sc.body.n_panels) if sc.body.kind == "contour" else 0.0
    out = []
    if "library" in parts:
        out.append(Cost("library", _LIBRARY_BYTES * m * p, _SVD_SECONDS * m * m * p + _FIELD_SECONDS * m * p * (1 + panels / 200.0),
                        "field.nx, field.ny and the library steps", f"{m} snapshots x {p:.3g} field points"))
    if "probes" in parts:
        out.append(Cost("probes", 64.0 * m * probes, 1e-7 * m * probes * (1 + panels / 50.0),
                        "library.probe_step_deg", f"{m} snapshots x {probes:.3g} probes"))
    if "panels" in parts and panels:
        out.append(Cost("panels", 64.0 * panels * panels, panels**3 / _FLOPS + 3e-8 * panels * p,
                        "body.n_panels", f"{panels:.3g} panels"))
    per_node = 4 * o + 3 * k + 4 * sc.mapping.hidden + 40
    if "filter" in parts:
        out.append(Cost("filter", _NODE_BYTES * per_node * nodes, _NODE_SECONDS * nodes,
                        "filter.grid_points", f"{fs.grid_points}^{o} = {nodes:.3g} nodes"))
    if "run" in parts:
        out.append(Cost("run", 8.0 * samples * (k + 3 * o + 60) + _NODE_BYTES * per_node * nodes, _NODE_SECONDS * nodes * samples,
                        "motion.duration_s, motion.sample_rate_hz and filter.grid_points", f"{samples:.3g} samples on {nodes:.3g} nodes"))
    if "placement" in parts:
        pl = sc.placement
        gammas = _count(pl.gamma_min_deg, pl.gamma_max_deg, pl.angle_step_deg)
        arcs = _count(pl.arc_min_deg, pl.arc_max_deg, pl.angle_step_deg)
        envelope = m / pl.envelope_stride
        sweep = gammas * gammas * (envelope + 1) * 4 * o * 2e-7 * 3
        mc = (pl.mc_seeds * (4 + pl.mc_random)) * _NODE_SECONDS * nodes * (sc.motion.duration_s * sc.motion.sample_rate_hz + 1)
        out.append(Cost("placement", 8.0 * gammas * gammas * 12 + 8.0 * arcs * envelope * (2 * o + 1) * 4,
                        sweep + mc + arcs * pl.n_sensors * envelope * 1e-5,
                        "placement.angle_step_deg, placement.envelope_stride and placement.mc_seeds",
                        f"{gammas}^2 symmetric placements over {envelope:.3g} flow conditions, {pl.mc_seeds} Monte Carlo seeds"))
    return out


def _fit_grid_points(sc, limit_bytes, limit_seconds):
    o = sc.pod.n_modes
    n = _sensors(sc)
    per_node = 4 * o + 3 * (n * (n - 1) // 2) + 4 * sc.mapping.hidden + 40
    nodes = min(limit_bytes / (_NODE_BYTES * per_node), limit_seconds / _NODE_SECONDS)
    return max(3, int(math.floor(nodes ** (1.0 / o))))


def check_budget(sc, parts=("library", "probes", "panels", "filter", "run")):
    """Refuse a scenario that would need more memory or time than its budget allows.

    Parameters
    ----------
    sc : Scenario
        Read (bounds checked).
    parts : sequence of str
        As :func:`estimate_cost`.

    Raises
    ------
    ConfigError
        ``"<part> of <sizes> needs about <x> GB/s, over run.memory_limit_gb = <b> ..."``,
        naming the keys that set the cost and the one that raises the budget.
    """
    mem, sec = sc.run.memory_limit_gb * _GB, sc.run.time_limit_s
    for cost in estimate_cost(sc, parts):
        over_mem = cost.bytes > mem
        if not (over_mem or cost.seconds > sec):
            continue
        if over_mem:
            need = f"about {cost.bytes / _GB:.3g} GB of memory, over run.memory_limit_gb = {sc.run.memory_limit_gb:g}"
        else:
            need = f"about {cost.seconds:.3g} s, over run.time_limit_s = {sc.run.time_limit_s:g}"
        hint = ""
        if cost.part in ("filter", "run") and "nodes" in cost.detail:
            fit = _fit_grid_points(sc, mem, sec if cost.part == "filter" else sec / max(1.0, cost.seconds / (_NODE_SECONDS * _hypotheses(sc))))
            hint = f"; set filter.grid_points to at most {fit} for {sc.pod.n_modes} modes"
        what = f"filter grid of {cost.detail} is too large" if cost.part == "filter" else f"the {cost.part} ({cost.detail}) is too large"
        raise ConfigError(f"{what}: it needs {need} (reduce {cost.keys}{hint}, or raise the budget)")
