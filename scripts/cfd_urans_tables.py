"""Tables of the shipped URANS runs and steady hold-outs for docs/cfd.md (between its ``generated`` markers).

Run:  python scripts/cfd_urans_tables.py          (reads only shipped files: src/lateralline/data/urans_*.npz,
                                                   steady_holdouts_joukowski.npz, joukowski_viscous_library.npz)

Theodorsen's lift of a flat plate pitching about the axis a semichords behind mid-chord, alpha = alpha0 e^{i w t},
k = w b / U (b the semichord): CL / alpha0 = pi (i k + a k^2) + 2 pi C(k) [1 + i k (1/2 - a)], with
C(k) = H1(k) / (H1(k) + i H0(k)), H the Hankel functions of the second kind. Normalised by the quasi-steady 2 pi;
the URANS amplitude is normalised by the steady RANS lift slope of the same foil and mesh at the same speed.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.special import hankel2

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pages import page, start  # noqa: E402

from lateralline.io.urans import read_steady_holdouts, read_urans_run, urans_runs  # noqa: E402
from lateralline.io.viscous import library_path  # noqa: E402

#: runs continued from another with other settings (one period kept): compared in the convergence table only
BRANCHED = ("thesis_sst_dt2",)


def theodorsen(k):
    """Theodorsen's function C(k) (complex)."""
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def theodorsen_pitch(k, a=0.0):
    """Complex lift per pitch angle over the quasi-steady 2 pi, pitch about x = a semichords behind mid-chord."""
    return (np.pi * (1j * k + a * k * k) + 2 * np.pi * theodorsen(k) * (1 + 1j * k * (0.5 - a))) / (2 * np.pi)


def _slope(holdouts, lib_cl0):
    """Steady RANS lift slope per rad at Q = 0.3 m/s from the hold-out at 2 deg and the library at 0 deg."""
    i = np.flatnonzero((np.isclose(holdouts["speed"], 0.3)) & np.isclose(holdouts["alpha_deg"], 2.0))
    return (float(holdouts["cl"][i[0]]) - lib_cl0) / np.radians(2.0) if len(i) else np.nan


def runs_table(runs):
    print("| run | Q [m/s] | motion | k | model | cells | time step [ms] | periods run / kept | solver wall time [min] "
          "| C_L mean | C_L amplitude | C_L phase vs alpha [deg] | amplitude change, last two periods |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in runs:
        m, f = r.meta["motion"], r.meta["cl_fit"]
        pp = r.meta.get("cl_fit_per_period", [])
        drift = f"{100 * (pp[-1]['amplitude'] / pp[-2]['amplitude'] - 1):+.2f} %" if len(pp) >= 2 else "-"
        mesh = r.meta.get("mesh_resolution", "medium")
        print(f"| {r.name} | {r.meta['speed_m_s']:g} | ±{m['amplitude_deg']:g}° at {m['frequency_hz']:g} Hz | "
              f"{m['reduced_frequency_k']:.3f} | {r.meta['turbulence']} | {r.meta['cells']} ({mesh}) | "
              f"{1e3 * r.meta['time_step_s']:.3g} | {r.meta['settings']['periods']:g} / {f['periods']:g} | "
              f"{r.meta['wall_time_s'] / 60:.1f} (load {r.meta['load_average_at_write'][0]:.1f}) | {f['mean']:+.4f} | "
              f"{f['amplitude']:.4f} | {f['phase_deg']:+.2f} | {drift} |")


def theodorsen_table(runs, slope):
    print(f"Steady RANS lift slope (same mesh and solver, Q = 0.3 m/s): {slope:.3f} per rad "
          f"({slope / (2 * np.pi):.3f} x 2 pi).\n")
    print("| run | amplitude | k | C_L amplitude / (slope x amplitude) | Theodorsen \\|C_L\\| / (2 pi alpha0) | ratio | "
          "phase URANS [deg] | phase Theodorsen [deg] | difference [deg] |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in sorted(runs, key=lambda r: r.meta["motion"]["reduced_frequency_k"]):
        m, f = r.meta["motion"], r.meta["cl_fit"]
        other = abs(r.meta["speed_m_s"] - 0.3) > 1e-9  # normalised by the 0.3 m/s slope all the same (flagged)
        k = m["reduced_frequency_k"]
        th = theodorsen_pitch(k, 0.0)  # the runs pitch about mid-chord
        amp = f["amplitude"] / (slope * np.radians(m["amplitude_deg"]))
        name = f"{r.name} (Q = {r.meta['speed_m_s']:g} m/s; slope of 0.3 m/s)" if other else r.name
        print(f"| {name} | ±{m['amplitude_deg']:g}° | {k:.3f} | {amp:.3f} | {abs(th):.3f} | {amp / abs(th):.3f} | {f['phase_deg']:+.2f} | "
              f"{np.degrees(np.angle(th)):+.2f} | {f['phase_deg'] - np.degrees(np.angle(th)):+.2f} |")


def pair_table(pairs, runs):
    by = {r.name: r for r in runs}
    print("| change | from | to | C_L amplitude change | C_L phase change [deg] | C_L mean change |")
    print("| --- | --- | --- | --- | --- | --- |")
    for what, a, b in pairs:
        if a in by and b in by:
            fa, fb = by[a].meta["cl_fit"], by[b].meta["cl_fit"]
            if b in BRANCHED:  # continued from a's third period for one: against a's own last period
                fa = by[a].meta["cl_fit_per_period"][-1]
            print(f"| {what} | {a} | {b} | {100 * (fb['amplitude'] / fa['amplitude'] - 1):+.2f} % | "
                  f"{fb['phase_deg'] - fa['phase_deg']:+.2f} | {fb['mean'] - fa['mean']:+.4f} |")
        else:
            print(f"| {what} | {a} | {b} | not run | | |")


def holdout_table(h, cl_lib):
    print("| case | converged (iterations) | C_L | C_D | C_m | C_L linear between library neighbours | difference |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for i in range(len(h["speed"])):
        qs, al = h["speed"][i], h["alpha_deg"][i]
        interp = _interp(cl_lib, qs, al)
        print(f"| Q = {qs:g} m/s, alpha = {al:g}° | {bool(h['converged'][i])} ({int(h['iterations'][i])}) | "
              f"{h['cl'][i]:+.4f} | {h['cd'][i]:.4f} | {h['cm'][i]:+.4f} | {interp:+.4f} | {h['cl'][i] - interp:+.4f} |")


def _library_cl():
    from lateralline.io.arrays import read_npz

    d = read_npz(library_path("library:joukowski_viscous"))
    return {(round(float(q), 6), round(float(a), 6)): float(c) for q, a, c in zip(d["speed"], d["alpha_deg"], d["cl"])}


def _interp(cl, q, a):
    speeds = sorted({k[0] for k in cl})
    alphas = sorted({k[1] for k in cl})
    q0 = max(s for s in speeds if s <= q + 1e-9)
    q1 = min(s for s in speeds if s >= q - 1e-9)
    a0 = max(s for s in alphas if s <= a + 1e-9)
    a1 = min(s for s in alphas if s >= a - 1e-9)
    wq = 0.0 if q1 == q0 else (q - q0) / (q1 - q0)
    wa = 0.0 if a1 == a0 else (a - a0) / (a1 - a0)
    return ((1 - wq) * ((1 - wa) * cl[(q0, a0)] + wa * cl[(q0, a1)]) + wq * ((1 - wa) * cl[(q1, a0)] + wa * cl[(q1, a1)]))


def _cell(values, fmt="{:.3g}"):
    v = np.asarray(values, dtype=float)
    return f"{fmt.format(np.median(v))} ({fmt.format(v.min())}–{fmt.format(v.max())})"


def gap(seeds, names=("thesis_sst", "thesis_sstlm")):
    """The unsteady rows of the gap table (docs/results/viscous.md)."""
    import time

    from lateralline import load_scenario
    from lateralline.studies.unsteady_gap import run_urans_gap, scenario_for_run

    sc0 = load_scenario("joukowski", ["truth.file='library:joukowski_viscous'"])
    with page("results/viscous.md"):
        start("viscous-unsteady-gap")
        print("| URANS truth | estimator | α RMSE [deg] | amplitude ratio α̂/α | phase lag of α̂ [deg] | Q RMSE [mm/s] | modes |")
        print("| --- | --- | --- | --- | --- | --- | --- |")
        t0 = time.perf_counter()
        for name in names:
            if name not in urans_runs():
                continue
            run = read_urans_run(name)
            for r in run_urans_gap(scenario_for_run(sc0, run), run, seeds=range(seeds)):
                print(f"| {name} ({run.meta['turbulence']}) | {r['row'].split(', URANS')[0]} | {_cell(r['alpha_rmse_deg'])} | "
                      f"{_cell(r['amplitude_ratio'])} | {_cell(r['phase_lag_deg'])} | "
                      f"{_cell(1e3 * np.asarray(r['speed_rmse_m_s']))} | {r['n_modes']} |")
        print(f"\nSeeds 0–{seeds - 1}; median (min–max) over seeds; {r['duration_s']:g} s per run. Wall time "
              f"{time.perf_counter() - t0:.0f} s. The quasi-steady rows above (viscous truth: steady RANS interpolated in α) "
              "give the same estimators' α RMSE without the unsteadiness.")


def holdout_gap(seeds):
    """The hold-out rows of the gap table: each estimator held at each independent steady case (docs/results/viscous.md)."""
    import time

    from lateralline import load_scenario
    from lateralline.studies.unsteady_gap import run_holdout_gap

    sc = load_scenario("joukowski", ["truth.file='library:joukowski_viscous'"])
    t0 = time.perf_counter()
    rows = run_holdout_gap(sc, read_steady_holdouts(), seeds=range(seeds))
    with page("results/viscous.md"):
        start("viscous-holdouts")
        print("| hold-out (in no library) | estimator | α error: mean α̂ − α [deg] | Q error: mean Q̂ − Q [mm/s] |")
        print("| --- | --- | --- | --- |")
        for r in rows:
            print(f"| Q = {r['speed']:g} m/s, α = {r['alpha_deg']:g}° | {r['row']} | {_cell(r['alpha_error_deg'])} | "
                  f"{_cell(1e3 * np.asarray(r['speed_error_m_s']))} |")
        print(f"\nSeeds 0–{seeds - 1}; median (min–max) over seeds of the mean over t = 1 ... 3 s at 20 Hz (the robot held at "
              f"the case's α and Q). Wall time {time.perf_counter() - t0:.0f} s.")


def main():
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gap", action="store_true", help="also the unsteady gap rows on docs/results/viscous.md")
    ap.add_argument("--holdouts", action="store_true", help="also the steady hold-out rows on docs/results/viscous.md")
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    if args.gap:
        gap(args.seeds)
    if args.holdouts:
        holdout_gap(args.seeds)
    runs = [read_urans_run(n) for n in urans_runs()]
    h = read_steady_holdouts()
    cl_lib = _library_cl()
    slope = _slope(h, cl_lib[(0.3, 0.0)])
    with page("cfd.md"):
        start("urans-runs")
        runs_table(runs)
        start("urans-theodorsen")
        theodorsen_table([r for r in runs if r.meta["turbulence"] == "kOmegaSST" and r.meta.get("mesh_resolution", "medium") == "medium"
                          and r.name not in BRANCHED], slope)
        start("urans-convergence")
        pair_table([("time step / 2", "thesis_sst", "thesis_sst_dt2"), ("fine mesh", "pitch1_k04_sst", "pitch1_k04_sst_fine"),
                    ("SST -> SST-LM", "thesis_sst", "thesis_sstlm")], runs)
        start("steady-holdouts")
        holdout_table(h, cl_lib)


if __name__ == "__main__":
    main()
