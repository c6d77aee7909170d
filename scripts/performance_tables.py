"""Regenerate docs/performance.md and docs/img/cost_growth.png: the filter benchmark table and the cost growth.

Run: python scripts/performance_tables.py [--bench-output FILE] [--growth-json FILE] [--smoke]
  --bench-output FILE  take the benchmark table from a saved run of benchmarks/bench_filters.py
                       (otherwise it is run here: tens of minutes on 2 shared cores)
  --growth-json FILE   reuse the cost-growth measurements saved there (measured and saved if it is missing)
  --notes FILE         append this markdown (how the run was made, other measured tables)
  --smoke              small scans and the smoke benchmark (a minute; not for publication)

Cost growth: the update latency (predict + update + estimate) of each filter
against the number of modes O (speed-formulation library, up to 8 modes) and,
at two modes, against the number of grid nodes G or particles N, with the
fitted exponents beside the theoretical ones.  One BLAS thread.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import contextlib  # noqa: E402
import importlib.util  # noqa: E402
import io  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from lateralline import load_scenario  # noqa: E402
from lateralline import viz as plotting  # noqa: E402
from lateralline.estimation import (  # noqa: E402
    ExtendedKalmanFilter,
    GridBayesFilter,
    MovingGridFilter,
    ParticleFilter,
    RandomWalk,
    UnscentedKalmanFilter,
)
from lateralline.io.files import atomic_write  # noqa: E402
from lateralline.offline import build_model  # noqa: E402
from lateralline.sensors import PressureDifferences  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
SMOKE = "--smoke" in sys.argv
spec = importlib.util.spec_from_file_location("bench_filters", ROOT / "benchmarks" / "bench_filters.py")
bench = importlib.util.module_from_spec(spec)
spec.loader.exec_module(bench)


def latency(filt, zs, steps):
    """Fastest predict + update (+ estimate) [ms] over ``steps`` samples after one warm-up update."""
    filt.update(zs[0])
    ts = []
    for k in range(1, steps + 1):
        tic = time.perf_counter()
        filt.predict(0.05)
        filt.update(zs[k % len(zs)])
        ts.append(time.perf_counter() - tic)
    return float(np.min(ts) * 1e3)  # the intrinsic cost: a shared machine only ever adds to it


def measurements(model, measurement, o, n=20):
    rng = np.random.default_rng(0)
    base = model.library_coefficients[len(model.library_coefficients) // 2]
    scale = model.noise.sigma.mean()
    pairs = measurement.n_outputs
    return [measurement.predict(base[:o]) + rng.normal(0, scale, pairs) for _ in range(n)]


def builders(o):
    n_grid = {2: 151, 3: 41, 4: 15, 5: 9, 6: 7}
    n_moving = {2: 41, 3: 25, 4: 11, 5: 7, 6: 5}
    return {
        "dense grid (windowed)": (lambda m, lo, hi, w: GridBayesFilter(m, lo, hi, n_grid[o], w)) if o in n_grid else None,
        "plain dense grid": (lambda m, lo, hi, w: bench.PlainGrid(m, lo, hi, [n_grid[o]] * o, w.std_per_sqrt_s)) if o in n_grid else None,
        "moving grid": (lambda m, lo, hi, w: MovingGridFilter(m, lo, hi, w, n_points=n_moving[o], init_points=n_grid.get(o, 5)))
        if o in n_moving else None,
        "particle": lambda m, lo, hi, w: ParticleFilter(m, lo, hi, w, np.random.default_rng(0), n_particles=2000),
        "UKF": lambda m, lo, hi, w: UnscentedKalmanFilter(m, lo, hi, w),
        "EKF (iterated)": lambda m, lo, hi, w: ExtendedKalmanFilter(m, lo, hi, w),
    }


def fit(x, y, log_x=True):
    """Slope of log y against log x (power law) or against x (growth factor per unit)."""
    x, y = np.asarray(x, float), np.log(np.asarray(y, float))
    return float(np.polyfit(np.log(x) if log_x else x, y, 1)[0])


def by_modes(steps):
    model = build_model(load_scenario("joukowski", bench.QUICK + ["pod.formulation='speed'", "pod.n_modes=8", "filter.grid_points=3"]))
    top = 5 if SMOKE else 8
    out = {}
    for o in range(2, top + 1):
        meas = PressureDifferences(model.pod, model.layout, o, model.noise, model.measurement.density)
        lo, hi, walk = model.filter_lower[:o], model.filter_upper[:o], RandomWalk(model.filter_diffusion[:o])
        zs = measurements(model, meas, o)
        for label, make in builders(o).items():
            if make is None:
                continue
            out.setdefault(label, ([], []))
            out[label][0].append(o)
            out[label][1].append(latency(make(meas, lo, hi, walk), zs, steps))
            print(f"  O = {o}: {label} {out[label][1][-1]:.3f} ms", flush=True)
    theory = {"dense grid (windowed)": "", "plain dense grid": "theory: n per mode", "moving grid": "theory: n per mode",
              "particle": "theory O^1-2 (K O^2 forms)", "UKF": "theory O^3", "EKF (iterated)": "theory O^3"}
    res = {}
    for label, (x, y) in out.items():
        if label.startswith(("plain", "moving", "dense")):
            text = f"x{np.exp(fit(x, y, log_x=False)):.1f} per mode ({theory[label] or 'window: posterior-dependent'})"
        else:
            text = f"O^{fit(x, y):.2f} ({theory[label]})"
        res[label] = (np.array(x), np.array(y), text)
    return res


def by_size(steps):
    model = build_model(load_scenario("joukowski", bench.QUICK))
    meas, lo, hi, walk = model.measurement, model.filter_lower, model.filter_upper, RandomWalk(model.filter_diffusion)
    zs = measurements(model, meas, 2)
    scans = {
        "plain dense grid": ([51, 101, 201] if SMOKE else [51, 101, 201, 301, 401],
                             lambda n: bench.PlainGrid(meas, lo, hi, [n, n], walk.std_per_sqrt_s), lambda n: n * n),
        "dense grid (windowed)": ([51, 101, 201] if SMOKE else [51, 101, 201, 301, 401],
                                  lambda n: GridBayesFilter(meas, lo, hi, n, walk), lambda n: n * n),
        "moving grid": ([11, 21, 41] if SMOKE else [11, 21, 41, 61, 81],
                        lambda n: MovingGridFilter(meas, lo, hi, walk, n_points=n, init_points=151), lambda n: n * n),
        "particle": ([500, 2000, 8000] if SMOKE else [500, 1000, 2000, 4000, 8000, 16000, 32000],
                     lambda n: ParticleFilter(meas, lo, hi, walk, np.random.default_rng(0), n_particles=n), lambda n: n),
    }
    theory = {"plain dense grid": "G^1", "dense grid (windowed)": "window, not G", "moving grid": "G^1", "particle": "N^1"}
    res = {}
    for label, (sizes, make, count) in scans.items():
        ys = []
        for n in sizes:
            ys.append(latency(make(n), zs, steps))
            print(f"  {label} n = {n}: {ys[-1]:.3f} ms", flush=True)
        x = [count(n) for n in sizes]
        res[label] = (np.array(x), np.array(ys), f"^{fit(x, ys):.2f} (theory {theory[label]})")
    return res


def bench_table():
    if "--bench-output" in sys.argv:
        return Path(sys.argv[sys.argv.index("--bench-output") + 1]).read_text()
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        bench.main()
    return buf.getvalue()


def markdown(table, modes, sizes):
    lines = [
        "# Filter performance", "",
        "Generated by `python scripts/performance_tables.py` (do not edit by hand). Machine: " + bench.machine() + ".", "",
        "## Benchmark (benchmarks/bench_filters.py)", "",
        "**The reference.** `PlainGrid` in the benchmark is the simplest correct dense point-mass step in numpy/scipy, "
        "vectorised, with nothing slower than it needs: the model's predictions at every node are computed once (and "
        "whitened once per set of reporting sensors). Per step it (1) blurs the posterior with the random walk's "
        "separable Gaussian, `scipy.ndimage.convolve1d` along each axis with the exact-variance discrete kernel "
        "(what `scipy.ndimage.gaussian_filter` does with a sampled kernel, whose variance is short below one cell: "
        "0.07 cells on the first axis here, where `gaussian_filter` does not blur at all), and normalises; (2) forms "
        "the whitened residuals `W D(Λ) − W z` at every node and their squared norms; (3) the log-posterior "
        "(floored log prior minus half the chi-square), subtracts its maximum, exponentiates and normalises; "
        "(4) reports the MAP (the best node and its sub-cell quadratic refinement), the mean and covariance (from "
        "the marginals) and the misfit. The `plain-gaussian_filter` row is the same step with "
        "`scipy.ndimage.gaussian_filter` for (1), timed in the same run: 13 % faster here (its kernel is shorter), and "
        "not the same filter below a cell (its MAP differs), so the ratios to it are given beside those to the plain "
        "step. At 4 modes the 'same MAP' column covers seed 0, the one seed the plain 41⁴ step ran on.", "",
        "**Ratios.** Each filter alone is fed the same chapter-4 measurements (`replay`), and its predict + update + "
        "estimate is timed per step in the same run as the plain step: CPU time of the thread (what the step costs; "
        "on this loaded machine the wall time of a millisecond step also holds other processes' time slices) and "
        "wall time, medians over every step of every seed. 'same MAP': the whole MAP series equals the plain step's "
        "to 1e-9 on every seed. Accuracy: the chapter-4 study with each filter in the live `Estimator` (median Ē and "
        "α, Q RMSE for t ≥ 1 s, averaged over the seeds); that table's latency is the estimator's filter time, "
        "which also holds the sensor-health test over the filter's hypotheses, in wall time.", "",
        table.strip(), "",
        "## Cost growth", "",
        "![cost growth](img/cost_growth.png)", "",
        "Each point is the fastest of the steps timed (a shared machine only ever adds to a step's time). Against the "
        "mode count the grids keep to what fits: the dense grid 151, 41, 15, 9, 7 nodes per axis and the moving grid "
        "41, 25, 11, 7, 5 for 2 to 6 modes, so their growth per mode mixes the node count with the dimension; the "
        "particle filter has 2000 particles throughout. Fitted: the slope of log latency against log size (or, for "
        "the grids against the mode count, the factor per mode); theory: the operation count of the step.", "",
        "| filter | against mode count | against nodes / particles (2 modes) |", "|---|---|---|",
    ]
    for label in sorted(set(modes) | set(sizes)):
        a = modes.get(label, (None, None, "–"))[2]
        b = sizes.get(label, (None, None, "–"))[2]
        lines.append(f"| {label} | {a} | {('G' if 'grid' in label else 'N') + b if b != '–' else b} |")
    lines += ["", "Measured latencies [ms]:", ""]
    for name, data in (("modes", modes), ("nodes or particles", sizes)):
        for label, (x, y, _) in data.items():
            lines.append(f"- {label}, by {name}: " + ", ".join(f"{int(a)}: {b:.3g}" for a, b in zip(x, y)))
    return "\n".join(lines) + "\n"


def growth(steps):
    import json

    cache = Path(sys.argv[sys.argv.index("--growth-json") + 1]) if "--growth-json" in sys.argv else None
    if cache is not None and cache.exists():
        raw = json.loads(cache.read_text())
        return tuple({k: (np.array(x), np.array(y), t) for k, (x, y, t) in part.items()} for part in raw)
    print("cost growth against mode count", flush=True)
    modes = by_modes(steps)
    print("cost growth against nodes / particles", flush=True)
    sizes = by_size(steps)
    if cache is not None:
        raw = [{k: (np.asarray(x).tolist(), np.asarray(y).tolist(), t) for k, (x, y, t) in part.items()} for part in (modes, sizes)]
        atomic_write(cache, lambda p: Path(p).write_text(json.dumps(raw)))
    return modes, sizes


def main():
    modes, sizes = growth(10 if SMOKE else 40)
    table = bench_table()
    fig = plotting.plot_cost_growth(modes, sizes)
    atomic_write(ROOT / "docs" / "img" / "cost_growth.png", lambda p: fig.savefig(p, dpi=100, format="png"))
    text = markdown(table, modes, sizes)
    if "--notes" in sys.argv:
        text += "\n" + Path(sys.argv[sys.argv.index("--notes") + 1]).read_text()
    atomic_write(ROOT / "docs" / "performance.md", lambda p: Path(p).write_text(text))
    print(text)


if __name__ == "__main__":
    main()
