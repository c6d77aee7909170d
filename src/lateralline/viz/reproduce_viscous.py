"""The rest of ``lateralline reproduce``'s "Beyond the thesis: viscous flow": study C and placement in viscous flow.

Two report items of issue 13 beside the gap table (:func:`~lateralline.viz.reproduce._viscous_items`),
each its own study group of the reproduction (a worker process of its own):

- :func:`wake_items`: study C, the OpenFOAM cylinder wake at Re = 100 tracked
  from N wall pressure taps placed by observability, by the leading pair's
  bound and evenly (:func:`~lateralline.studies.wake_taps.run_wake_taps_study`);
- :func:`placement_items`: the placement study on the viscous Joukowski
  library beside the potential-flow one, the potential-flow optimum against
  the viscous optimum (:func:`~lateralline.studies.placement_viscous.run_viscous_placement_study`).

Both use only the CFD files shipped in ``lateralline/data`` (no OpenFOAM).  The
full settings are those of the headline rows of docs/results/viscous_wake.md
(``scripts/viscous_wake_tables.py``); ``quick`` runs a subset.
"""

from __future__ import annotations

from ..offline import load_scenario
from ..studies.placement_viscous import run_viscous_placement_study
from ..studies.wake_taps import run_wake_taps_study
from .report import Figure, Table, figure_png
from .wake_taps import plot_viscous_placement, plot_wake_taps, plot_wake_taps_series

__all__ = ["WAKE_QUICK", "PLACEMENT_QUICK", "PLACEMENT_FULL", "wake_items", "placement_items"]

#: Study C's settings of the quick path (the full path: the study's defaults, N = 2 ... 8, three noise levels, 5 seeds).
WAKE_QUICK = {"n_taps": (2, 4), "noise": (0.01,), "seeds": (0, 1), "picture": (2, 0.01)}
#: Placement in viscous flow, quick path: one seed and two samples of the leave-one-out check.
PLACEMENT_QUICK = {"mc_seeds": 1, "mc_samples": 2, "potential_mc": False}
#: Full path: the docs page's comparison and viscous Monte Carlo (5 seeds, 20 samples); the potential-flow Monte Carlo of the
#: same layouts (about 2 minutes more, 5 chapter-4 runs per layout) is left to scripts/viscous_wake_tables.py.
PLACEMENT_FULL = {"potential_mc": False}


def _fmt(x, digits=3):
    return "–" if x is None else f"{x:.{digits}g}"


def wake_items(quick, results):
    """Study C as report items; its summary (with each layout's lead over the even one) goes to ``results["viscous_wake"]``.

    Parameters
    ----------
    quick : bool
        N in {2, 4}, noise 1 % of ``rho U^2 / 2``, seeds 0 and 1 (:data:`WAKE_QUICK`);
        else the study's defaults (the docs page's tables).
    results : dict
        Receives ``"viscous_wake"``: :meth:`~lateralline.studies.wake_taps.WakeTapStudy.summary`.

    Returns
    -------
    tuple
        Text, tables and figures.
    """
    st = run_wake_taps_study(**(WAKE_QUICK if quick else {}))
    results["viscous_wake"] = st.summary()
    sh = st.strouhal
    stro = Table(("Strouhal number St = fD/U", "value", "against the CFD record's lift", "against Williamson's 0.165"),
                 tuple((label, f"{sh[k]:.4f}", f"{100 * (sh[k] / sh['cfd'] - 1):+.2f} %", f"{100 * (sh[k] / 0.165 - 1):+.2f} %")
                       for label, k in (("CFD record (lift force spectrum)", "cfd"), ("wall pressure spectrum", "wall_pressure"),
                                        ("fitted dynamics, leading eigenvalue pair", "dynamics"))),
                 "Study C: the shedding frequency three ways (a check of the data and of the fitted dynamics)")
    order = ("observability", "leading pair", "even")
    lay = Table(("N", "layout", "tap angles [deg]", "log tr W⁻¹", "found by"),
                tuple((str(n), kind, ", ".join(f"{a:.1f}" for a in v.angles_deg), f"{v.cost:.2f}", v.method)
                      for (kind, n), v in sorted(st.layouts.items(), key=lambda kv: (kv[0][1], order.index(kv[0][0])))),
                "Study C: the tap layouts (angles from the rear stagnation point, counter-clockwise; σ = ½ρU²)")
    s = st.settings
    rows = tuple((f"{100 * lv:g}", str(n), kind, f"{cm:.1f} ± {cs:.1f}", f"{pm:.2f} ± {ps:.2f}", f"{em:.3f} ± {es:.3f}")
                 for kind, n, lv, cm, cs, pm, ps, em, es in st.table())
    table = Table(("noise [% of ½ρU²]", "N", "layout", "coefficient error [%]", "phase error, leading pair [deg]", "median Ē [%]"), rows,
                  f"Study C: the Re = 100 cylinder wake (OpenFOAM) tracked from N wall pressure taps by a Kalman filter with fitted "
                  f"linear dynamics, {s['n_modes']} joint POD modes, test samples never trained on; mean ± SD over seeds "
                  f"{', '.join(map(str, s['seeds']))} (the full study: docs/results/viscous_wake.md)")
    note = (f"Trained on the first {s['train_samples']} samples (t = {s['t_train'][0]:.2f} … {s['t_train'][1]:.2f} s), tested on the "
            f"last {s['test_samples']}; projection floor Ē {st.floor_ebar:.3f} %. Observability: minimise log tr W⁻¹ of the empirical "
            "observability Gramian of the fitted dynamics over one shedding period; leading pair: the leading pair's block only; even: "
            "N taps symmetric about the wake axis.")
    n, lv = s["picture"]
    return (note, stro, lay, table,
            Figure(figure_png(plot_wake_taps(st), dpi=80), "Study C: errors against the number of taps, and the layouts"),
            Figure(figure_png(plot_wake_taps_series(st), dpi=80),
                   f"Study C: the leading coefficient pair over the test, N = {n}, noise {100 * lv:g} % of ½ρU²"))


def placement_items(quick, results):
    """The potential-flow against the viscous optimal sensor angles as report items; numbers to ``results["viscous_placement"]``.

    Parameters
    ----------
    quick : bool
        The nominal scoring's rows only, a one-seed, two-sample leave-one-out
        check (:data:`PLACEMENT_QUICK`); else every scoring and the docs page's
        viscous Monte Carlo (5 seeds, 20 samples; :data:`PLACEMENT_FULL`).  Neither
        runs the potential-flow Monte Carlo (its column reads "–"; the numbers:
        docs/results/viscous_wake.md).
    results : dict
        Receives ``"viscous_placement"``: the comparison rows, the free optimisers, the
        Monte Carlo rows and the settings (:meth:`~lateralline.studies.placement_viscous.ViscousPlacementStudy.summary`).

    Returns
    -------
    tuple
        Text, tables and the figure.
    """
    st = run_viscous_placement_study(load_scenario("joukowski"), subtract_mean=False, **(PLACEMENT_QUICK if quick else PLACEMENT_FULL))
    summ = st.summary()
    if quick:
        summ["comparison"] = [r for r in summ["comparison"] if r["scoring"] == "nominal"]
    results["viscous_placement"] = summ

    def pair(b):
        return "+∞ everywhere" if b is None else f"{b[0]:g}° / {b[1]:g}°"

    rows = tuple((r["scoring"], r["index"], pair(r["potential_best"]), pair(r["viscous_best"]),
                  "–" if r["potential_best_in_viscous"] is None else f"{r['potential_best_in_viscous']:.1f} %",
                  "–" if r["viscous_best_in_potential"] is None else f"{r['viscous_best_in_potential']:.1f} %") for r in summ["comparison"])
    s = st.settings
    comp = Table(("scoring", "index", "potential optimum γ₁/γ₂", "viscous optimum γ₁/γ₂", "potential optimum's percentile in viscous",
                  "viscous optimum's percentile in potential"), rows,
                 f"Sensor placement in viscous flow: the potential-flow placement study beside the same sweeps on a {s['n_modes']}-mode joint "
                 f"(u, v, p) POD (no mean subtracted) of the {s['cases']} converged cases of the SST Joukowski library; percentile = share "
                 "of symmetric placements scoring strictly better in the other world's map")
    opt = summ["optimiser"]
    pot = summ["potential_optimiser"]
    def ms(r, key):  # one seed has no spread to show
        return f"{r[key + '_mean']:.2f}" + (f" ± {r[key + '_sd']:.2f}" if len(s["seeds"]) > 1 else "")

    mc = Table(("sensors [deg]", "why", "viscous, held-out CFD taps: Ē [%]", "viscous, noise only: Ē [%]", "potential, chapter-4 run: Ē [%]"),
               tuple((", ".join(f"{a:g}" for a in r["angles_deg"]), r["label"], ms(r, "viscous_ebar"), ms(r, "noise_only_ebar"),
                      ms(r, "potential_ebar") if "potential_ebar_mean" in r else "–")
                     for r in sorted(summ["monte_carlo"], key=lambda r: r["noise_only_ebar_mean"])),
               f"The Monte Carlo check of the layouts: each converged case left out in turn (seeds {', '.join(map(str, s['seeds']))}, "
               f"{s['samples']} samples per case and seed; leave-one-out projection floor {st.floor:.2f} %)")
    note = (f"Free optimiser ({s['criterion']}, N = 4): viscous {', '.join(f'{a:g}' for a in opt['nominal'])} (nominal), "
            f"potential {', '.join(f'{a:g}' for a in pot['nominal'])}. Noise {_fmt(s['sigma_pa'])} Pa per tap; "
            f"{len(st.dropped)} library cases not converged, left out.")
    return (comp, note, mc, Figure(figure_png(plot_viscous_placement(st), dpi=80),
                                   "log tr W⁻¹ at the nominal point, potential flow (left) and viscous (right); o: potential optimum, x: viscous"))
