"""POD at scale: run benchmarks/bench_pod.py and write docs/scale.md with its tables and the cost-growth figure.

Run:  python scripts/scale_tables.py            (full: about 15 minutes on the 2-core development machine)
      python scripts/scale_tables.py --quick    (the benchmark's smoke sizes: checks the script, numbers meaningless)
      python scripts/scale_tables.py --from FILE.json [MORE.json ...]   (format earlier `pytest benchmarks/bench_pod.py
                                       --benchmark-json FILE` runs; a benchmark in a later file replaces the earlier one)

Writes docs/scale.md and docs/img/pod_cost_growth.png (time against points and against snapshots for each
method, log-log, with the fitted exponents beside the theoretical ones).  Every number comes from one run
of the benchmark (so the speed-ups are ratios measured in the same process).
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

from lateralline.io.files import atomic_write, write_text

ROOT = Path(__file__).resolve().parent.parent
DOC = ROOT / "docs" / "scale.md"
FIG = ROOT / "docs" / "img" / "pod_cost_growth.png"

#: Theoretical exponents of the time in the number of points D (M fixed) and of snapshots M (D fixed, D > M).
THEORY = {
    "svd": (1, 2, "O(D M^2): Householder bidiagonalisation of the D x M matrix"),
    "snapshots": (1, 2, "O(D M^2): the M x M Gram matrix, then M x M eigenproblem and one product"),
    "randomized l=20 q=0": (1, 1, "O(D M l), l = rank + oversample fixed: two passes of products with l columns"),
    "randomized l=20 q=1 (default)": (1, 1, "O(D M l): four passes"),
    "randomized l=22": (1, 1, "O(D M l)"),
    "incremental": (1, 1, "O(D M (r + c)^2 / c): one update of the r + c core per chunk of c snapshots"),
}


def run_benchmark(quick):
    out = Path(tempfile.mkdtemp(prefix="lateralline-scale-")) / "bench_pod.json"  # kept: --from it to reformat
    cmd = [sys.executable, "-m", "pytest", str(ROOT / "benchmarks" / "bench_pod.py"), "-q", "-p", "no:cacheprovider",
           f"--benchmark-json={out}"] + (["--smoke"] if quick else [])
    subprocess.run(cmd, check=True, cwd=ROOT, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
    print(f"benchmark results: {out}")
    return json.loads(out.read_text())


def _s(t):
    return "–" if t is None else (f"{t * 1e3:.3g} ms" if t < 1 else f"{t:.3g} s")


def _rows(data, prefix):
    return [b["extra_info"] for b in data["benchmarks"] if b["name"].startswith(prefix)]


def targets(data):
    rows = {r["label"].rsplit(", ", 1)[-1]: r for r in _rows(data, "test_leading_modes")}
    best = min(rows.values(), key=lambda r: r["cpu_min_s"]) if rows else None
    if best is None or "1000000 x 231" not in best["label"]:
        return []
    method = best["label"].rsplit(", ", 1)[-1]
    verdict = "met" if best["cpu_min_s"] < 0.5 else "not met"
    return ["## Target", "",
            f"Issue 14: the 10 leading modes of the 231 x 10^6 matrix in under 0.5 s on one core. Fastest here: `{method}`, "
            f"{_s(best['cpu_min_s'])} of CPU ({_s(best['optimised_s'])} wall on the shared machine), {best['cpu_speedup']:.0f} times "
            f"faster than numpy's SVD in the same run, exact to {best['max_angle_rad']:.0e} rad: target **{verdict}**. "
            "Its cost is one product of the data with a 231 x 22 test matrix (2 D M l = 10^10 flops), the "
            "orthonormalisation of the 22 x 10^6 sketch, and one read for the energy; the second product pass of the "
            "textbook algorithm is replaced by a least-squares solve on ~170 leverage-sampled rows, valid because the "
            "sketch is rank-deficient (the range is exact) and checked by the energy.", ""] + _target_table(data, best, verdict)


def _target_table(data, best, verdict):
    """Issue 14's three POD targets, each with the figure measured and its reference from the same run."""
    rows = [("10 leading modes of a 231 x 10^6 snapshot matrix < 0.5 s (one core)",
             f"{_s(best['cpu_min_s'])} CPU, {_s(best['optimised_s'])} wall (`{best['label'].rsplit(', ', 1)[-1]}`)",
             f"numpy's thin SVD: {_s(best['reference_s'])} wall", verdict)]
    for r in _rows(data, "test_dask_equals_in_memory"):
        rows.append(("dask POD equal to the in-memory one on a local cluster",
                     f"{r['points']:,} x {r['snapshots']}: principal angle {r['max_angle_rad']:.1e} rad, singular values {r['max_rel_sv_error']:.1e}",
                     f"numpy's thin SVD in memory, {_s(r['reference_s'])} (dask: {_s(r['optimised_s'])})",
                     "met" if r["max_angle_rad"] < 1e-8 and r["max_rel_sv_error"] < 1e-10 else "not met"))
    for r in _rows(data, "test_dask_larger_than_worker_memory"):
        rows.append(("shown on a snapshot set larger than the workers' memory",
                     f"{r['store_gb']:.2f} GB store ({r['speed_matrix_gb']:.2f} GB speed matrix) on {r['worker_limit']} workers: "
                     f"{_s(r['optimised_s'])}, peak {r['worker_peak_mib']:.0f} MiB per worker", "–",
                     "met" if r["worker_peak_mib"] < 600 else "not met"))
    return ["| target | measured | reference, same run | reached |", "|---|---|---|---|",
            *[f"| {a} | {b} | {c} | {d} |" for a, b, c, d in rows], ""]


def leading_table(data):
    rows = _rows(data, "test_leading_modes")
    read = _rows(data, "test_one_read")
    mem = {r["label"].rsplit(", ", 1)[-1]: r for r in _rows(data, "test_peak_memory")}
    mem_shape = next(iter(mem.values()))["label"].split(", ")[1] if mem else "–"
    if not rows:
        return []
    shape = rows[0]["label"].split(" of ", 1)[1].split(",")[0]
    lines = [f"## The 10 leading modes of the {shape} speed matrix (one core)", "",
             f"numpy's thin SVD of the same matrix, timed once in the same run: **{_s(rows[0]['reference_s'])}** wall, "
             f"{_s(rows[0]['reference_cpu_s'])} CPU; "
             f"one read of the data (`np.vdot`, {read[0]['gigabytes']:.2f} GB): {_s(read[0]['optimised_s'])}." if read else "", "",
             "| method | wall time (median of 3) | speed-up over numpy's SVD, wall | CPU time (least of 3) | speed-up, CPU | wall time in reads of the data | largest principal angle of the 10 modes [rad] "
             f"| largest relative error of the 10 singular values | peak memory beyond the data ({mem_shape}, a fresh process) |",
             "|---|---|---|---|---|---|---|---|---|"]
    t_read = read[0]["optimised_s"] if read else None
    for r in rows:
        method = r["label"].rsplit(", ", 1)[-1]
        m = mem.get(method)
        peak = "–" if m is None else f"{m['extra_mib']:.0f} MiB (data {m['data_mib']:.0f} MiB)"
        lines.append(f"| {method} | {_s(r['optimised_s'])} | {r['speedup']:.1f}x | {_s(r['cpu_min_s'])} | {r['cpu_speedup']:.1f}x "
                     f"| {r['optimised_s'] / t_read:.1f} | {r['max_angle_rad']:.1e} "
                     f"| {r['max_rel_sv_error']:.1e} | {peak} |")
    svd_mem = mem.get("svd")
    if svd_mem:
        lines.append(f"| svd (numpy, the reference) | {_s(rows[0]['reference_s'])} | 1 | {_s(rows[0]['reference_cpu_s'])} | 1 "
                     f"| {rows[0]['reference_s'] / t_read:.0f} | 0 | 0 "
                     f"| {svd_mem['extra_mib']:.0f} MiB (data {svd_mem['data_mib']:.0f} MiB) |")
    return lines + [""]


def growth(data):
    rows = _rows(data, "test_cost_growth")
    out = {}
    for r in rows:
        out.setdefault((r["method"], r["axis"]), []).append((r["points"] if r["axis"] == "points" else r["snapshots"], r["cpu_min_s"]))
    fits = {}
    for key, pts in out.items():
        pts.sort()
        x, t = np.array(pts, dtype=float).T
        fits[key] = (x, t, float(np.polyfit(np.log(x), np.log(t), 1)[0]) if x.size >= 2 else float("nan"))
    return fits


def growth_table(fits):
    methods = sorted({m for m, _ in fits}, key=list(THEORY).index)
    lines = ["## Cost growth: time against points and snapshots", "",
             "CPU time of each method (the least of 5 rounds: on a shared machine the wall time mostly measures the other "
             "users) against the number of points D (M = 231 snapshots, the thesis' library) and against the "
             "number of snapshots M (D = 20 000 points; beyond 231 the library repeated, each copy of a snapshot scaled by a "
             "seeded random factor 1 ± 1 %, so the rank stays 21), "
             "exponents fitted by least squares on log t against log D and log M:", "",
             "| method | exponent in D: measured | theory | exponent in M: measured | theory | why |", "|---|---|---|---|---|---|"]
    for m in methods:
        d_fit = fits.get((m, "points"), (None, None, float("nan")))[2]
        m_fit = fits.get((m, "snapshots"), (None, None, float("nan")))[2]
        td, tm, why = THEORY[m]
        lines.append(f"| {m} | {d_fit:.2f} | {td} | {m_fit:.2f} | {tm} | {why} |")
    for axis, label in (("points", "D (M = 231)"), ("snapshots", "M (D = 20 000)")):
        keys = [k for k in fits if k[1] == axis]
        if not keys:
            continue
        sizes = fits[keys[0]][0]
        lines += ["", f"Time against {label}:", "", "| method | " + " | ".join(f"{int(v)}" for v in sizes) + " |",
                  "|---|" + "---|" * sizes.size]
        for m in methods:
            if (m, axis) in fits:
                lines.append(f"| {m} | " + " | ".join(_s(t) for t in fits[(m, axis)][1]) + " |")
    return lines + [""]


def growth_figure(fits):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), constrained_layout=True)
    methods = sorted({m for m, _ in fits}, key=list(THEORY).index)
    for ax, axis, xlabel in ((axes[0], "points", "field points D [-] (M = 231 snapshots)"),
                             (axes[1], "snapshots", "snapshots M [-] (D = 20 000 points)")):
        for m in methods:
            if (m, axis) not in fits:
                continue
            x, t, slope = fits[(m, axis)]
            theory = THEORY[m][0 if axis == "points" else 1]
            ax.loglog(x, t, "o-", label=f"{m}: slope {slope:.2f} (theory {theory})")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("decomposition CPU time [s]")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title("time against points")
    axes[1].set_title("time against snapshots")
    FIG.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(FIG, lambda p: fig.savefig(p, dpi=110, format="png"))
    plt.close(fig)


def dask_table(data):
    lines = ["## Dask against the in-memory POD, and out of core", ""]
    for r in _rows(data, "test_dask_equals_in_memory"):
        lines += [
            f"The dask POD (`decompose(x, 'dask')`: TSQR over 8 chunks of points) of the {r['points']:,} x {r['snapshots']} "
            "speed matrix on a local cluster of two worker processes (one thread each) against numpy's thin SVD of the "
            f"same matrix in memory, in the same run: largest principal angle of the 10 leading modes "
            f"**{r['max_angle_rad']:.1e} rad**, largest relative error of the 21 non-zero singular values (the library's rank) "
            f"**{r['max_rel_sv_error']:.1e}**; {_s(r['optimised_s'])} against {_s(r['reference_s'])} for the in-memory SVD "
            "(medians of 3; the cluster's scheduling and transfers included). tests/pod/test_cluster.py checks the same on "
            "a two-worker cluster: modes up to sign and singular values against numpy's SVD and matrices of known SVD.", "",
        ]
    rows = _rows(data, "test_dask_larger_than_worker_memory")
    if not rows:
        return lines + ["(The store larger than the workers' memory: not run, full mode only.)", ""]
    r = rows[0]
    return lines + [
        f"A netCDF store of the library on {r['points']:,} fluid points ({r['snapshots']} snapshots of u and v: "
        f"{r['store_gb']:.2f} GB on disk; the speed matrix alone {r['speed_matrix_gb']:.2f} GB), written band by band "
        f"(`save_snapshot_bands`{', ' + _s(r['store_write_s']) if r['store_write_s'] > 1 else ', cached from an earlier run'}), opened lazily (`open_snapshots_lazy`, 2^14 points per chunk) "
        f"and decomposed by `POD('speed', method='dask', rank=10)` on a local cluster of {r['worker_limit']} workers "
        f"(one thread each): **{_s(r['optimised_s'])}**, the workers' peak resident memory {r['worker_peak_mib']:.0f} MiB "
        f"each, {r['modes']} modes, s₁/s₁₀ = {r['s1_over_s10']:.3g}. Two passes over the store: the TSQR factor R "
        "(exact singular values and right vectors) with the energy, then the ten modes.", "",
    ]


def main():
    args = sys.argv[1:]
    if "--from" in args:  # one or more JSON files; a benchmark in a later file replaces the one of that name before
        files = [a for a in args[args.index("--from") + 1:] if not a.startswith("--")]
        merged, runs = {}, []
        for f in files:
            runs.append(json.loads(Path(f).read_text()))
            merged.update({b["fullname"]: b for b in runs[-1]["benchmarks"]})
        data = {**runs[-1], "benchmarks": list(merged.values())}
    else:
        data = run_benchmark("--quick" in args)
        runs = [data]
    loads = [f"{d['machine_info']['loadavg_at_start'][0]:.1f}" if "loadavg_at_start" in d.get("machine_info", {}) else "not recorded"
             for d in runs]
    load = "load average at the start of the benchmark run" + ("s: " if len(runs) > 1 else ": ") + ", ".join(loads)
    fits = growth(data)
    lines = [
        "# POD at scale", "",
        "<!-- generated by scripts/scale_tables.py from benchmarks/bench_pod.py; do not edit -->", "",
        "`POD(formulation, method=...)` decomposes the snapshot matrix by one of `\"svd\"` (numpy's thin SVD), `\"snapshots\"` "
        "(the M x M Gram matrix), `\"randomized\"` (a range finder with power iterations, for a few leading modes), "
        "`\"incremental\"` (Brand's update, one chunk of snapshots at a time) or `\"dask\"` (TSQR on a dask.distributed "
        "cluster, for stores larger than memory); `\"auto\"` (the default) keeps the exact SVD for every built-in scenario "
        "(up to 2^24 matrix entries) and chooses by size and requested rank beyond (`lateralline.pod.decompose.choose_method`); "
        "in a scenario: `pod.method`. A store larger than memory:", "",
        "```python",
        "from lateralline.io import open_snapshots_lazy, save_snapshot_bands",
        "from lateralline.pod import POD",
        "",
        "save_snapshot_bands(bands, \"big.nc\")            # bands of grid rows, one SnapshotSet at a time",
        "snaps = open_snapshots_lazy(\"big.nc\")           # u, v as dask arrays chunked along the points",
        "pod = POD(\"speed\", method=\"dask\", rank=10, scheduler=\"tcp://host:8786\").fit(snaps)  # no scheduler: a local cluster",
        "```", "",
        "Tests: every method against matrices whose SVD is known by construction and against numpy's SVD "
        "(tests/pod/test_decompose.py), the dask path on a two-worker local cluster equal to the in-memory POD "
        "(tests/pod/test_cluster.py).", "",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores (shared: {load}), "
        f"Python {platform.python_version()}, numpy {np.__version__}, one BLAS thread. Data: the thesis' library (Joukowski foil, "
        "231 flow conditions) of the local speed |u| on a field grid refined to the number of points shown.", "",
        "The speed library has rank 21 exactly (21 angles of attack; the speed scales with Q), so a randomized sketch of "
        "l ≥ 22 columns holds its whole range: `randomized l=22` is exact to rounding and skips its power iteration "
        "(a rank-deficient sketch is detected); the default l = 20 (rank 10 + oversample 10) is one direction short and "
        "needs its power iteration.", "",
    ]
    lines += targets(data) + leading_table(data) + growth_table(fits) + dask_table(data)
    lines += ["![POD time against points and snapshots, per method](img/pod_cost_growth.png)", ""]
    if fits:
        growth_figure(fits)
    write_text(DOC, "\n".join(lines))
    print(f"wrote {DOC} and {FIG}")


if __name__ == "__main__":
    main()
