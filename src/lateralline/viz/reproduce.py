"""Every study of the thesis, end to end, as one report (``lateralline reproduce``).

Runs Table 3.1 / Fig. 3.1 (POD error), Fig. 5.2 (modes), Tables 4.1 / 4.2 and
Figs. 4.2 / 4.3 (estimation), the section 3.2 mapping comparison, Fig. 3.4
(sensor placement indices), Fig. 5.4 (alpha tracking) and Fig. 5.5 (closed
loop, with our model and with the thesis' four speed modes), and beyond the
thesis the estimator against the shipped viscous libraries, study C (the
cylinder wake from wall pressure taps) and sensor placement in viscous flow
(those two in :mod:`~lateralline.viz.reproduce_viscous`), each timed, and
returns a :class:`~lateralline.viz.report.Report` beside the raw results.  No
files are written here: the CLI writes what this returns.

The offline stage is built once per scenario (:func:`~lateralline.offline.build_model`)
and reused by every study of that scenario: the Joukowski foil's library, POD
and mapping serve the POD, estimation, mapping, placement and closed-loop
studies.  The studies fall into independent groups (one per scenario: the
Joukowski foil, the circle, the thesis' four speed modes, the viscous gap table,
study C, viscous placement), which run in
parallel worker processes when more than one core is available; each group
computes exactly what it computes in a serial run, so the numbers are the same.
"""

from __future__ import annotations

import os
import platform
import time
from dataclasses import dataclass, field

import numpy as np

from .. import viz as plotting
from ..errors import ConfigError, WorkerError
from ..io.results import control_dataset, estimation_dataset
from ..offline import build_model, load_scenario
from ..scenario import scenario_to_toml
from ..studies import (
    GAP_ROWS,
    run_control_study,
    run_estimation_study,
    run_mapping_study,
    run_placement_study,
    run_pod_study,
    run_viscous_study,
    shipped_viscous_bodies,
)
from ..studies.thesis import THESIS
from ..version import __version__
from .report import Figure, Report, Section, Table, figure_png
from .reproduce_viscous import placement_items, wake_items

__all__ = ["Reproduction", "run_reproduction"]

SPEED4 = ["pod.formulation='speed'", "pod.n_modes=4", "filter.kind='grid'", "filter.grid_points=31", "filter.diffusion=[0.002, 0.04, 0.04, 0.04]"]
QUICK = [
    "field.nx=61", "field.ny=31", "motion.duration_s=3", "mapping.restarts=1", "mapping.compare_hidden=[2, 10]",
    "mapping.test_points=100", "control.duration_s=8",
]


@dataclass(frozen=True, eq=False)
class Reproduction:
    """What :func:`run_reproduction` produced.

    Parameters
    ----------
    report : Report
        The HTML report's content.
    results : dict
        JSON-ready numbers of every study.
    datasets : dict of str to xarray.Dataset
        Raw time series (estimation and closed-loop runs), for netCDF files.
    """

    report: Report
    results: dict
    datasets: dict


def _fmt(x, digits=3):
    if x is None or (isinstance(x, float) and not np.isfinite(x)):
        return "–" if x is None else str(x)
    return f"{x:.{digits}g}"


def _at(times, values, t):
    k = int(np.argmin(np.abs(times - t)))
    return float(values[k]) if abs(times[k] - t) < 1e-9 else None


def _versions():
    import matplotlib
    import scipy
    import xarray

    return {
        "lateralline": __version__, "python": platform.python_version(), "numpy": np.__version__, "scipy": scipy.__version__,
        "xarray": xarray.__version__, "matplotlib": matplotlib.__version__,
        "machine": f"{platform.machine()}, {__import__('os').cpu_count()} cores, {platform.system()}",
    }


def _pod_section(sc, model, results, settings):
    speed = run_pod_study(sc, "speed", model=model)
    comp = run_pod_study(sc, "components", model=model)
    rows = []
    for k in range(1, 5):
        e_s = speed.ebar_mean[k - 1] if k <= speed.n_modes.size else None
        e_c = comp.ebar_mean[k - 1] if k <= comp.n_modes.size else None
        rows.append((str(k), f"{THESIS['table_3_1'][k]:.2f}", _fmt(e_s), "exact (no further mode)" if e_c is None else _fmt(e_c)))
    results["table_3_1"] = {"modes": [1, 2, 3, 4], "thesis_percent": list(THESIS["table_3_1"].values()),
                            "speed_percent": speed.ebar_mean[:4].tolist(), "components_percent": comp.ebar_mean.tolist()}
    settings["POD and estimation (Joukowski)"] = scenario_to_toml(sc)
    return (
        Table(("modes", "thesis Ē [%]", "ours, speed |u| Ē [%]", "ours, components (u, v) Ē [%]"), tuple(rows),
              "Table 3.1: POD modelling error, mean over the 231 library snapshots"),
        "The thesis' values are consistent with a POD of the speed |u|; (u, v) snapshots of potential flow span exactly "
        "two dimensions. Ē depends strongly on the grid extent (docs/results/thesis.md: on a ±5 chord grid the one-mode speed error is 2.3 %).",
        Figure(figure_png(plotting.plot_pod_error_maps(speed)), "Fig. 3.1 equivalent: speed reconstruction error maps (speed POD)"),
        Figure(figure_png(plotting.plot_pod_convergence([speed, comp])), "Ē and energy fraction against the number of modes"),
        Figure(figure_png(plotting.plot_modes(speed, 4)), "Fig. 5.2 equivalent: the four leading speed modes"),
    )


def _estimation_section(kind, sc, model, results, datasets):
    st = run_estimation_study(sc, model=model)
    run = st.run
    key = "table_4_1" if kind == "circle" else "table_4_2"
    rows = []
    for t, ref in THESIS[key].items():
        ours = _at(run.times, run.ebar, t)
        rows.append((f"{t:g}", f"{ref:g}", _fmt(ours)))
    med = run.median_ebar(1.0)
    results[key] = {"times_s": list(THESIS[key]), "thesis_percent": list(THESIS[key].values()),
                    "ours_percent": [_at(run.times, run.ebar, t) for t in THESIS[key]], "median_after_1s_percent": med,
                    "alpha_rmse_deg": None if run.alpha_rmse() is None else float(np.degrees(run.alpha_rmse()))}
    datasets[f"estimate_{kind}"] = estimation_dataset(st)
    fig_no = "4.2" if kind == "circle" else "4.3"
    items = [
        Table(("t [s]", "thesis Ē [%]", "ours Ē [%]"), tuple(rows),
              f"Table {key[-3:].replace('_', '.')}: estimation error, {kind} robot rotating ±5° at 0.2 Hz, 10 % noise, seed 0"),
        f"Median Ē over t ≥ 1 s: {_fmt(med)} %.",
        Figure(figure_png(plotting.plot_estimated_fields(st), dpi=80), f"Fig. {fig_no} equivalent: true and estimated speed fields"),
        Figure(figure_png(plotting.plot_estimation_timeseries(st), dpi=80), "Ē(t) and coefficient tracking"),
    ]
    return st, items


def _tracking_items(st, results):
    run = st.run
    rmse = np.degrees(run.alpha_rmse(1.0)) if run.alpha_rmse(1.0) is not None else None
    sel = run.times >= 1.0
    cover = float(((run.alpha_true >= run.alpha_interval[:, 0]) & (run.alpha_true <= run.alpha_interval[:, 1]))[sel].mean()) if sel.any() else None
    results["fig_5_4"] = {"alpha_rmse_deg": rmse, "interval_coverage": cover, "amplitude_deg": st.scenario.motion.amplitude_deg}
    return (
        Table(("quantity", "value"), (("α RMSE, t ≥ 1 s [deg]", _fmt(rmse)), ("motion amplitude [deg]", _fmt(st.scenario.motion.amplitude_deg)),
                                      ("true α inside the 95 % credible interval", _fmt(cover))), "Fig. 5.4: tracking α"),
        Figure(figure_png(plotting.plot_alpha_tracking(st)), "Fig. 5.4 equivalent: true and estimated α over the posterior density"),
    )


def _mapping_items(sc, model, results):
    comp = run_mapping_study(sc, model=model)
    rows = tuple(
        (name, _fmt(e["validation"]["alpha_deg"]), _fmt(e["off_library"]["alpha_deg"]), _fmt(e["validation"]["speed_m_s"]),
         _fmt(e["off_library"]["speed_m_s"]))
        for name, e in comp.errors.items()
    )
    results["mapping"] = comp.errors
    return (
        Table(("mapping", "validation α [deg]", "off-library α [deg]", "validation Q [m/s]", "off-library Q [m/s]"), rows,
              f"Section 3.2: coefficient → (α, Q) mappings, {comp.formulation} POD, {comp.n_modes} modes (RMS errors; the thesis gives none)"),
        Figure(figure_png(plotting.plot_mapping_comparison(comp)), "Mapping errors by hidden-layer size and the interpolation baseline"),
    )


def _placement_items(extra, model, results):
    # Fig. 3.4 only: no Monte Carlo and no free optimiser (n_sensors <= n_modes), both in `lateralline place-sensors`
    st = run_placement_study(load_scenario("joukowski", extra + ["placement.mc_seeds=0", "placement.n_sensors=2"]), model=model)
    nominal = st.sweeps["nominal"]
    rows = []
    for name in ("I1", "I2", "I3"):
        best = nominal.best.get(name)
        ours = "infinite everywhere" if best is None else f"{best[0]:g} / {best[1]:g}"
        env = st.sweeps["envelope_W"].best.get(name)
        rows.append((name, "{:.2f} / {:.2f}".format(*THESIS["fig_3_4"][name]), ours, "–" if env is None else f"{env[0]:g} / {env[1]:g}"))
    results["fig_3_4"] = {"thesis": THESIS["fig_3_4"], "nominal": {k: None if v is None else list(v[:2]) for k, v in nominal.best.items()}}
    marks = {k: THESIS["fig_3_4"][k] for k in ("I1", "I2", "I3")}
    return (
        Table(("index", "thesis γ₁ / γ₂ [deg]", "ours, Q = 0.3 m/s, α = 0", "ours, Gramian averaged over the library"), tuple(rows),
              "Fig. 3.4: optimal symmetric sensor angles (our reasons for the differences: docs/results/placement.md)"),
        "At α = 0 the flow is mirror-symmetric, so the thesis' Δp_sum is even in the second coefficient and I₂ is infinite for "
        "every symmetric layout. The Monte Carlo check of the indices against the filter's error is in `lateralline place-sensors`.",
        Figure(figure_png(plotting.plot_placement_maps({"nominal": nominal}, ["I1", "I2", "I3"], marks)),
               "Fig. 3.4 equivalent: the thesis' indices over (γ₁, γ₂); crosses: the thesis' optima"),
    )


def _control_items(label, sc, model, results, datasets, key):
    st = run_control_study(sc, model=model)
    run = st.run
    c = st.scenario.control
    worst = run.max_abs_error_after(c.settle_after_s)
    settle = run.settling_time(np.radians(c.tolerance_deg))
    results[key] = {"max_abs_alpha_after_deg": None if worst is None else float(np.degrees(worst)), "settling_time_s": settle,
                    "tolerance_deg": c.tolerance_deg, "settle_after_s": c.settle_after_s, "formulation": st.scenario.pod.formulation,
                    "n_modes": st.scenario.pod.n_modes}
    datasets[key] = control_dataset(st)
    row = (label, _fmt(None if worst is None else float(np.degrees(worst))), "never" if settle is None else f"{settle:.2f}",
           "yes" if worst is not None and np.degrees(worst) <= c.tolerance_deg else "no")
    fig = Figure(figure_png(plotting.plot_closed_loop(st)), f"Fig. 5.5 equivalent, {label}: α with its posterior density, and the torque")
    return row, fig


def _viscous_items(quick, results):
    """Beyond the thesis: the gap table on the shipped viscous libraries (no OpenFOAM needed)."""
    items, rows, leave = [], [], []
    seeds = [0] if quick else [0, 1, 2]
    results["viscous"] = {}
    for body, lib in shipped_viscous_bodies().items():
        extra = [f"truth.file={lib!r}"] + (["mapping.restarts=1"] if quick else [])
        st = run_viscous_study(load_scenario(body, extra), seeds=seeds, quick=quick, folds=False)
        results["viscous"][body] = st.summary()
        for r in st.table():
            rows.append((body, r["row"], _fmt(r["median_ebar"][0]), _fmt(r["alpha_rmse_deg"][0]), _fmt(1e3 * r["speed_rmse"][0]),
                         _fmt(r["closed_max_deg"][0] if r["closed_max_deg"] else None), f"{r['settled']}/{len(r['seeds'])}"))
        for ref in ("none", "potential"):
            rs = [x for x in st.leave_out if x["reference"] == ref and x["held_out"] == "alpha pair"]
            if rs:
                leave.append((body, ref, str(len(rs)), _fmt(float(np.median([x["wall_cp_rms"] for x in rs]))),
                              _fmt(float(np.median([x["ebar"] for x in rs])))))
        items.append(Figure(figure_png(plotting.plot_viscous_gap(st)), f"{body}: α error of the rotation, the closed loop and α RMSE per seed"))
    if not rows:
        return ("No viscous library is installed with this version.",)
    head = Table(("body", "estimator, truth", "median Ē [%]", "α RMSE [deg]", "Q RMSE [mm/s]", "closed loop max |α| after 7 s [deg]", "settles"),
                 tuple(rows), f"The model gap: {', '.join(GAP_ROWS)}; median over seeds {seeds} (the full table: docs/results/viscous.md)")
    loo = Table(("body", "interpolated", "held-out cases", "wall C_p RMS error", "Ē [%]"), tuple(leave),
                "The viscous truth between cases: each angle pair left out and rebuilt from its neighbours (8° apart; the library's spacing is 4°)")
    note = ("The truth is a RANS (k-ω SST) library of the same robot from OpenFOAM, shipped with the package; cases that did not "
            "converge are left out. The CFD-trained estimator never saw the cases at α = ±4°.")
    return (note, head, loo, *items)


#: The report's studies in order: (title, group). A group is built and run in one process, in this order.
STUDIES = (
    ("POD modelling error (Table 3.1, Figs. 3.1, 5.2)", "joukowski"),
    ("Estimation, circle (Table 4.1, Fig. 4.2)", "circle"),
    ("Estimation and α tracking, Joukowski foil (Table 4.2, Figs. 4.3, 5.4)", "joukowski"),
    ("Coefficients to α and Q (section 3.2)", "joukowski"),
    ("Sensor placement (Fig. 3.4)", "joukowski"),
    ("Closed loop, components POD, 2 modes (Fig. 5.5)", "joukowski"),
    ("Closed loop, the thesis' 4 speed modes (Fig. 5.5)", "speed4"),
    ("Beyond the thesis: viscous flow", "viscous"),
    ("Beyond the thesis: viscous flow, the cylinder wake from wall pressure taps (study C)", "wake"),
    ("Beyond the thesis: viscous flow, sensor placement", "placement_viscous"),
)


@dataclass
class _GroupOutput:
    """What one group of studies returns to the parent (plain data: it crosses a process boundary)."""

    sections: dict = field(default_factory=dict)  # study index -> (items, seconds)
    results: dict = field(default_factory=dict)
    datasets: dict = field(default_factory=dict)
    settings: dict = field(default_factory=dict)
    control: dict = field(default_factory=dict)  # study index -> table row


def _run_group(group, quick):
    """Build the group's offline model once and run its studies in report order (in a worker process or here)."""
    extra = list(QUICK) if quick else []
    out = _GroupOutput()
    tic = time.perf_counter()

    def done(index, items):
        nonlocal tic
        out.sections[index] = (tuple(items), time.perf_counter() - tic)  # the model build counts to the group's first study
        tic = time.perf_counter()

    if group == "circle":
        sc = load_scenario("circle", extra)
        done(1, _estimation_section("circle", sc, build_model(sc), out.results, out.datasets)[1])
    elif group == "viscous":
        done(7, _viscous_items(quick, out.results))
    elif group == "wake":
        done(8, wake_items(quick, out.results))
    elif group == "placement_viscous":
        done(9, placement_items(quick, out.results))
    elif group == "speed4":
        sc = load_scenario("joukowski", SPEED4)
        row, fig = _control_items("speed, 4 modes (thesis)", sc, build_model(sc), out.results, out.datasets, "control_speed4")
        out.control[6] = row
        done(6, (fig,))
    else:
        sc = load_scenario("joukowski", extra)
        model = build_model(sc)
        done(0, _pod_section(sc, model, out.results, out.settings))
        st, items = _estimation_section("joukowski", sc, model, out.results, out.datasets)
        done(2, (*items, *_tracking_items(st, out.results)))
        done(3, _mapping_items(sc, model, out.results))
        done(4, _placement_items(extra, model, out.results))
        row, fig = _control_items("components, 2 modes", sc, model, out.results, out.datasets, "control_components")
        out.control[5] = row
        done(5, (fig,))
    return out


def default_workers():
    """Worker processes for the study groups: the cores this process may use (1: run in this process).

    Returns
    -------
    int
    """
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


def _run_groups(groups, quick, workers, progress, order):
    """Outputs of every group, in parallel processes when ``workers > 1``; ``progress`` as studies finish."""
    outputs, reported = {}, 0
    n = len(order)

    def report_done():
        nonlocal reported
        finished = {i for o in outputs.values() for i in o.sections}
        while progress is not None and reported < n and order[reported] in finished:
            progress(reported, n, STUDIES[order[reported]][0])
            reported += 1

    if workers <= 1 or len(groups) == 1:
        for g in groups:
            outputs[g] = _run_group(g, quick)
            report_done()
        return outputs
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # fresh interpreters (no state inherited from this process) with one BLAS thread each unless the user set the
    # count: the groups share the cores; a serial run with the same BLAS thread count gives the same numbers
    saved = {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}
    os.environ.update({k: "1" for k, v in saved.items() if v is None})
    try:
        with ProcessPoolExecutor(max_workers=min(workers, len(groups)), mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(_run_group, g, quick): g for g in groups}
            for fut in as_completed(futures):
                try:
                    outputs[futures[fut]] = fut.result()  # a worker's own error (a LateralLineError...) is raised here as it was
                except BrokenProcessPool:
                    raise WorkerError(
                        f"the worker process running the {futures[fut]!r} studies ended abruptly (killed, out of memory, or "
                        "started from a script without an `if __name__ == '__main__':` guard); run in one process: --workers 1"
                    ) from None
                report_done()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return outputs


def run_reproduction(quick=False, progress=None, workers=None):
    """Run every study and assemble the report.

    Parameters
    ----------
    quick : bool
        Reduced grids and durations, one network restart, no four-mode runs
        (a smoke test of the whole chain in well under a minute).
    progress : callable, optional
        Called as ``progress(k, n, title)`` when study ``k`` of ``n`` is done
        (in report order), and ``progress(n, n, "done")`` at the end.
    workers : int, optional
        Processes for the independent study groups (default
        :func:`default_workers`; 1 runs everything in this process).  The
        workers use one BLAS thread each unless ``OPENBLAS_NUM_THREADS`` (or
        ``OMP_NUM_THREADS``, ``MKL_NUM_THREADS``) is set; the results equal
        those of a serial run with the same BLAS thread count (the thread
        count changes the last bits of BLAS sums, which the networks'
        training amplifies to ~1e-4 relative for the smallest ones).

    Returns
    -------
    Reproduction

    Raises
    ------
    ConfigError
        If ``workers`` is not a whole number >= 1.
    WorkerError
        If a worker process ended without returning its results (an error
        raised inside a worker is raised here as it was).
    """
    extra = list(QUICK) if quick else []
    report = Report(
        "lateralline: reproduction of Dang (2018), POD-based flow estimation" + (" (quick)" if quick else ""),
        notes=[
            "Every number and figure below was computed by this run; the thesis' published values are shown beside ours.",
            "Settings: the built-in scenarios (listed at the end) with SI units; noise 10 % of the free-stream dynamic pressure.",
        ],
        versions=_versions(),
    )
    order = [i for i, (_, g) in enumerate(STUDIES) if not (quick and g == "speed4")]
    # the longest group first: with two workers the four-mode closed loop runs beside all the rest
    groups = sorted({STUDIES[i][1] for i in order}, key=("speed4", "viscous", "joukowski", "placement_viscous", "wake", "circle").index)
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, (int, np.integer)) or workers < 1):
        raise ConfigError(f"workers must be a whole number of processes >= 1, got {workers!r}")
    outputs = _run_groups(groups, quick, default_workers() if workers is None else int(workers), progress, order)
    results, datasets, control_rows, sections = {"quick": bool(quick)}, {}, [], {}
    for o in outputs.values():
        sections.update(o.sections)
    parts = {}
    for o in outputs.values():
        parts.update(o.results)
    keys = ["table_3_1", "table_4_1", "table_4_2", "fig_5_4", "mapping", "fig_3_4", "control_components", "control_speed4", "viscous",
            "viscous_wake", "viscous_placement"]
    results.update({k: parts[k] for k in keys if k in parts})  # the serial run's order
    for name in ("estimate_circle", "estimate_joukowski", "control_components", "control_speed4"):
        for o in outputs.values():
            if name in o.datasets:
                datasets[name] = o.datasets[name]
    for i in order:
        items, seconds = sections[i]
        report.sections.append(Section(STUDIES[i][0], items, seconds))
        for o in outputs.values():
            if i in o.control:
                control_rows.append(o.control[i])
        report.settings.update(outputs[STUDIES[i][1]].settings)
    if progress is not None:
        progress(len(order), len(order), "done")
    table = Table(("model", "max |α| for t ≥ 7 s [deg]", "stays within 0.5° from [s]", "within 0.5° after 7 s"), tuple(control_rows),
                  "Closed-loop convergence from 5° (thesis: 'converges to near 0° within 7 seconds')")
    beyond = next((i for i, sec in enumerate(report.sections) if sec.title.startswith("Beyond the thesis")), len(report.sections))
    report.sections.insert(beyond, Section("Closed-loop convergence, summary", (table,), 0.0))
    report.settings["closed loop (Joukowski)"] = scenario_to_toml(load_scenario("joukowski", extra))
    report.settings["circle"] = scenario_to_toml(load_scenario("circle", extra))
    results["seconds"] = {s.title: s.seconds for s in report.sections}
    return Reproduction(report=report, results=results, datasets=datasets)
