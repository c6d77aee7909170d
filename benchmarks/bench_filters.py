"""Benchmark: every filter, per case: update latency (median, p99), accuracy (Ē, alpha and Q RMSE), memory.

Run the full table:   python benchmarks/bench_filters.py [--seeds 10] [--grid4 41] [--skip-rotation] [--skip-loop]
CI smoke (seconds):   python benchmarks/bench_filters.py --smoke
With pytest-benchmark: pytest benchmarks/bench_filters.py --benchmark-only   (LATERALLINE_BENCH_SMOKE=1 for the smoke cases)

Every filter is timed in the same run as the fair plain reference written
below (:class:`PlainGrid`: the simplest correct dense point-mass step in
numpy/scipy, vectorised, predictions precomputed, a separable Gaussian blur
for the random-walk predict), so each ratio holds on a busy machine.  Two
measurements: :func:`replay` feeds each filter alone the study's
measurements and times its predict + update + estimate per step (CPU time
of the thread, and wall time; on a loaded machine the wall time of a
millisecond step includes other processes' time slices, the CPU time does
not); :func:`table` runs the chapter-4 study (the robot rotating in a
uniform stream) with each filter in the live ``Estimator``, whose latency
(``Estimate.filter_seconds``) also holds the sensor-health test, and gives
the accuracy.  One BLAS thread.
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tracemalloc  # noqa: E402
from dataclasses import fields, replace  # noqa: E402

import numpy as np  # noqa: E402
from scipy.ndimage import gaussian_filter  # noqa: E402

from lateralline import load_scenario  # noqa: E402
from lateralline.estimation import FilterEstimate, OfflineModel, PosteriorPoints, RandomWalk  # noqa: E402
from lateralline.estimation.lattice import lattice_moments, refine_peak  # noqa: E402
from lateralline.estimation.transition import diffuse_axis  # noqa: E402
from lateralline.offline import build_model  # noqa: E402
from lateralline.studies.closed_loop import build_control, simulate_closed_loop  # noqa: E402
from lateralline.studies.estimation import rotation_of, simulate_estimation  # noqa: E402

SMOKE = os.environ.get("LATERALLINE_BENCH_SMOKE", "") not in ("", "0") or "--smoke" in sys.argv
QUICK = ["field.nx=61", "field.ny=31", "mapping.restarts=1"]
SPEED4 = ["pod.formulation='speed'", "pod.n_modes=4", "filter.diffusion=[0.002, 0.04, 0.04, 0.04]"]
KINDS = ("grid", "moving_grid", "particle", "ukf", "ekf")


class PlainGrid:
    """The fair plain reference: the simplest correct dense point-mass step in numpy/scipy, over the whole grid.

    Per step: ``predict`` blurs the posterior with the random walk's separable Gaussian (``scipy.ndimage``
    ``convolve1d`` per axis with the exact-variance discrete kernel, as ``gaussian_filter`` does with a sampled one)
    and normalises; ``update`` takes the whitened predictions of every node (computed once per set of reporting
    sensors), forms the whitened residuals and their squared norms, the log-posterior (floored log prior minus
    half the chi-square), subtracts its maximum, exponentiates, normalises and reports the MAP (the best node and
    its sub-cell quadratic refinement), the mean and covariance (from the marginals) and the misfit.  Vectorised,
    no Python loop over nodes or outputs.
    """

    def __init__(self, model, lower, upper, n_points, diffusion, sampled=False):
        self.model = model
        self.sampled = sampled  # True: scipy.ndimage.gaussian_filter's sampled kernel (its variance is short below a cell)
        self.axes = [np.linspace(lo, hi, n) for lo, hi, n in zip(lower, upper, n_points)]
        self.spacing = (np.asarray(upper) - np.asarray(lower)) / (np.asarray(n_points) - 1)
        self.shape = tuple(int(n) for n in n_points)
        mesh = np.meshgrid(*self.axes, indexing="ij")
        self.nodes = np.stack([m.ravel() for m in mesh], axis=1)
        self.pred = model.predict(self.nodes)  # (G, K), once
        self.white = {}  # whitener and whitened predictions (G, R) per set of reporting outputs
        self.walk = RandomWalk(np.asarray(diffusion))
        self.cell = np.diag(0.5 * self.spacing)
        self.reset()

    def reset(self, prior=None):
        self.post = np.full(self.shape, 1.0 / np.prod(self.shape))

    def predict(self, dt, control=None):
        sigma = self.walk.step(dt).diffusion_cells(self.spacing)
        if self.sampled:
            prior = gaussian_filter(self.post, sigma, mode="constant")
        else:
            prior = self.post
            for axis, s in enumerate(sigma):
                prior = diffuse_axis(prior, s, axis)  # scipy.ndimage.convolve1d, zero outside the grid
        self.post = prior / prior.sum()

    def update(self, z):
        ok = np.isfinite(z)
        key = ok.tobytes()
        if key not in self.white:
            w = self.model.whitener(ok)
            self.white[key] = (w, self.pred @ w.T)
        w, pw = self.white[key]
        resid = pw - w @ np.where(ok, z, 0.0)
        chi2 = np.einsum("gr,gr->g", resid, resid)
        logpost = np.log(np.maximum(self.post.ravel(), 1e-300)) - 0.5 * chi2
        post = np.exp(logpost - logpost.max())
        self.post = (post / post.sum()).reshape(self.shape)
        idx = np.unravel_index(int(np.argmax(post)), self.shape)
        node = np.array([ax[i] for ax, i in zip(self.axes, idx)])
        mean, cov = lattice_moments(self.post, self.axes)
        return FilterEstimate(map=node + refine_peak(self.post, idx) * self.spacing, map_node=node, mean=mean, cov=cov,
                              misfit=float(chi2.min()), dof=int(w.shape[0]))

    def posterior_points(self):
        return PosteriorPoints(self.nodes, self.post.ravel(), self.cell)


class _PlainModel(OfflineModel):
    def make_filter(self):
        return PlainGrid(self.measurement, self.filter_lower, self.filter_upper, self.filter_points, self.filter_diffusion)


def with_filter(model, kind, **settings):
    """The same offline model with another ``filter.kind`` (and settings); ``"plain"`` is the reference above."""
    sc = model.scenario
    if kind == "plain":
        return _PlainModel(**{f.name: getattr(model, f.name) for f in fields(model)})
    return replace(model, scenario=replace(sc, filter=replace(sc.filter, kind=kind, **settings)))


def estimation_case(model, seed, duration=None):
    """One chapter-4 run: latencies [s], median Ē [%], alpha RMSE [deg], Q RMSE [m/s] (t >= 1 s), the MAP series."""
    sc = model.scenario
    m = sc.motion
    run = simulate_estimation(model, rotation_of(sc), speed=m.speed_m_s, duration=duration or m.duration_s,
                              sample_rate=m.sample_rate_hz, rng=np.random.default_rng(seed), field_times=())
    sel = run.times >= 1.0
    q_rmse = float(np.sqrt(np.mean((run.speed_est[sel] - run.speed_true[sel]) ** 2)))
    return run.update_seconds[1:], run.median_ebar(1.0), float(np.degrees(run.alpha_rmse(1.0))), q_rmse, run.coeff_map


def peak_memory(model, steps=5):
    """Peak traced allocation [MB] of building the filter and running a few steps."""
    rng = np.random.default_rng(0)
    z = model.measurement.predict(model.library_coefficients[len(model.library_coefficients) // 2])
    tracemalloc.start()
    filt = model.make_filter()
    for k in range(steps):
        if k:
            filt.predict(0.05)
        filt.update(z + rng.normal(0, 1e-3, z.shape))
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return peak / 1e6


def table(label, model, kinds, seeds, duration=None, settings=None, seeds_for=None):
    """Rows ``(case, kind, median ms, p99 ms, Ē, alpha RMSE, Q RMSE, MB, same MAP as plain)`` for one case."""
    rows, ref_maps = [], None
    for kind in kinds:
        mdl = with_filter(model, kind, **(settings or {}).get(kind, {}))
        lat, eb, ar, qr = [], [], [], []
        same = None
        for seed in (seeds_for or {}).get(kind, seeds):
            t, e, a, q, maps = estimation_case(mdl, seed, duration)
            lat.append(t)
            eb.append(e)
            ar.append(a)
            qr.append(q)
            if seed == seeds[0]:
                if kind == "plain":
                    ref_maps = maps
                elif ref_maps is not None:
                    same = bool(np.allclose(maps, ref_maps, rtol=1e-9, atol=1e-12 * np.abs(ref_maps).max()))
        t = np.concatenate(lat) * 1e3
        rows.append((label, kind, float(np.median(t)), float(np.percentile(t, 99)), float(np.mean(eb)), float(np.mean(ar)),
                     float(np.mean(qr)), peak_memory(mdl), same))
        print(f"  done: {label}, {kind}: median {rows[-1][2]:.3f} ms, Ē {rows[-1][4]:.3f} %", file=sys.stderr, flush=True)
    return rows


def replay(model, seeds, kinds, duration=None, plain_seeds=None):
    """The fair plain step and filters on the same chapter-4 measurements, each a whole run in turn, timed per step.

    Per seed the study's measurements are fed to a fresh filter of each kind ("plain": :class:`PlainGrid`,
    "plain-gaussian_filter": the same with ``scipy.ndimage.gaussian_filter``'s sampled kernel); the order of the
    kinds rotates from seed to seed.  Returns ``{kind: dict(cpu_ms, wall_ms, steps, same_map, full_updates,
    bound)}``: medians over every step but the first, ``same_map`` the MAP of every sample equal to the plain
    step's (rtol 1e-9; None where the plain step did not run on that seed).
    """
    sc = model.scenario
    m = sc.motion
    lo, hi, n = model.filter_lower, model.filter_upper, model.filter_points
    dt = 1.0 / m.sample_rate_hz
    out = {k: {"cpu": [], "wall": [], "same_map": None, "full_updates": 0, "bound": 0.0} for k in kinds}
    for r, seed in enumerate(seeds):
        run = simulate_estimation(model, rotation_of(sc), speed=m.speed_m_s, duration=duration or m.duration_s,
                                  sample_rate=m.sample_rate_hz, rng=np.random.default_rng(seed), field_times=())
        maps = {}
        order = list(kinds[r % len(kinds):]) + list(kinds[:r % len(kinds)])
        for kind in order:
            if kind.startswith("plain") and plain_seeds is not None and seed not in plain_seeds:
                continue
            if kind.startswith("plain"):
                filt = PlainGrid(model.measurement, lo, hi, n, model.filter_diffusion, sampled=kind != "plain")
            else:
                filt = with_filter(model, kind).make_filter()
            series = []
            for k, z in enumerate(run.measurements):
                tic, cpu = time.perf_counter(), time.thread_time()
                if k:
                    filt.predict(dt)
                est = filt.update(z)
                if k:
                    out[kind]["cpu"].append(time.thread_time() - cpu)
                    out[kind]["wall"].append(time.perf_counter() - tic)
                series.append(est.map)
                out[kind]["bound"] = max(out[kind]["bound"], getattr(filt, "outside_bound_", 0.0))
            out[kind]["full_updates"] += getattr(filt, "full_updates_", 0)
            maps[kind] = np.array(series)
        if "plain" in maps:
            ref = maps["plain"]
            for kind, mp in maps.items():
                if kind != "plain":
                    same = bool(np.allclose(mp, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max()))
                    out[kind]["same_map"] = same if out[kind]["same_map"] is None else out[kind]["same_map"] and same
    for o in out.values():
        o["steps"] = len(o["cpu"])
        o["cpu_ms"] = float(np.median(o["cpu"])) * 1e3 if o["cpu"] else float("nan")
        o["wall_ms"] = float(np.median(o["wall"])) * 1e3 if o["wall"] else float("nan")
    return out


def print_replay(label, res, ref="plain"):
    """The replay as a markdown table: CPU and wall medians per step and the ratio to the plain step (CPU)."""
    print(f"\n{label}:\n")
    print("| filter | steps | CPU ms per step (median) | wall ms (median) | CPU time / plain step | same MAP as plain on every sample | whole-grid updates | largest bound on the mass left out |")
    print("|---|---|---|---|---|---|---|---|")
    base = res[ref]["cpu_ms"] if ref in res else float("nan")
    for kind, o in res.items():
        same = "-" if o["same_map"] is None else ("yes" if o["same_map"] else "no")
        print(f"| {kind} | {o['steps']} | {o['cpu_ms']:.4f} | {o['wall_ms']:.4f} | {o['cpu_ms'] / base:.3f} | {same} | "
              f"{o['full_updates']} | {o['bound']:.2g} |", flush=True)


def control_case(model, seed):
    """The chapter-5 loop: per-sample step (filter + mapping + PID) median and p99 [ms], max |alpha| after settle_after_s [deg]."""
    sc = model.scenario
    dyn, pid, _ = build_control(sc)
    c = sc.control
    run = simulate_closed_loop(model, dyn, pid, speed=sc.motion.speed_m_s, alpha0=np.radians(c.alpha0_deg),
                               alpha_desired=np.radians(c.alpha_desired_deg), duration=c.duration_s, rng=np.random.default_rng(seed))
    worst = run.max_abs_error_after(c.settle_after_s)
    ms = run.update_seconds[1:] * 1e3
    return float(np.median(ms)), float(np.percentile(ms, 99)), float(np.degrees(worst))


def print_rows(rows, ref_kind="plain", header=True):
    ref = {r[0]: r[2] for r in rows if r[1] == ref_kind}
    if header:
        print("| case | filter | median ms | p99 ms | speed-up vs plain | Ē % | α RMSE deg | Q RMSE mm/s | peak MB | same MAP as plain |")
        print("|---|---|---|---|---|---|---|---|---|---|")
    for case, kind, med, p99, eb, ar, qr, mb, same in rows:
        ratio = f"{ref[case] / med:.1f}x" if case in ref else "-"
        print(f"| {case} | {kind} | {med:.3f} | {p99:.3f} | {ratio} | {eb:.2f} | {ar:.3f} | {qr * 1e3:.1f} | {mb:.1f} | "
              f"{'-' if same is None else ('yes' if same else 'no')} |", flush=True)


def machine():
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (one BLAS thread), Python {platform.python_version()}, "
            f"numpy {np.__version__}")


def main():
    print("machine:", machine(), "| smoke" if SMOKE else "", "| load average", " ".join(f"{x:.1f}" for x in os.getloadavg()))
    n_seeds = int(sys.argv[sys.argv.index("--seeds") + 1]) if "--seeds" in sys.argv else 10
    seeds2 = (0,) if SMOKE else tuple(range(n_seeds))
    dur = 3.0 if SMOKE else None
    cpu0, wall0 = time.process_time(), time.perf_counter()
    two = build_model(load_scenario("joukowski", QUICK + (["motion.duration_s=3"] if SMOKE else [])))
    print_replay(f"2 modes, 151^2, seeds {seeds2[0]}-{seeds2[-1]}: each filter alone on the study's measurements",
                 replay(two, seeds2, ("plain", "plain-gaussian_filter", "grid", "moving_grid", "particle", "ukf", "ekf"), dur))
    n4 = 15 if SMOKE else (int(sys.argv[sys.argv.index("--grid4") + 1]) if "--grid4" in sys.argv else 41)
    four = build_model(load_scenario("joukowski", QUICK + SPEED4 + [f"filter.grid_points={n4}"]))
    d4 = 2.0 if SMOKE else 5.0
    print_replay(f"4 speed modes, {n4}^4, seeds {seeds2[0]}-{seeds2[-1]} (the plain step on seed 0), {d4:g} s",
                 replay(four, seeds2, ("plain", "grid", "particle", "ukf", "ekf"), d4, plain_seeds=(0,)))
    print("\nIn the live estimator (the chapter-4 study: the filter, the sensor-health test and the (alpha, Q) summary):\n")
    print_rows(table("2 modes, 151^2", two, ("plain",) + KINDS, seeds2, dur), header=True)
    if not SMOKE and "--skip-circle" not in sys.argv:
        circle = build_model(load_scenario("circle", QUICK))
        print_rows(table("circle, 2 modes, 151^2", circle, ("plain",) + KINDS, seeds2[:3]), header=False)
    print_rows(table(f"4 speed modes, {n4}^4", four, ("grid", "particle", "ukf", "ekf"), seeds2, d4), header=False)
    if not SMOKE:
        eight = build_model(load_scenario("joukowski", QUICK + ["pod.formulation='speed'", "pod.n_modes=8", "filter.grid_points=3"]))
        print_rows(table("8 speed modes", eight, ("particle", "ukf", "ekf"), seeds2[:3], 5.0), header=False)
    print()
    wake_rate()
    if not SMOKE:
        if "--skip-rotation" not in sys.argv:
            print(f"\nknown rotation against the random walk (chapter 4, components, 2 modes, {len(seeds2)} seeds):")
            rotation_gain(seeds2)
        if "--skip-loop" not in sys.argv:
            print("\nclosed loop, 4 speed modes (20 Hz: 50 ms per sample):")
            loop = build_model(load_scenario("joukowski", QUICK + SPEED4 + ["filter.grid_points=31"]))
            for kind in ("grid", "moving_grid", "particle", "ukf", "ekf"):
                med, p99, worst = control_case(with_filter(loop, kind), 0)
                print(f"  {kind:12s} step median {med:.2f} ms, p99 {p99:.2f} ms, max |alpha| after 7 s {worst:.2f} deg, "
                      f"real time: {'yes' if p99 < 50 else 'no'}")
    print(f"\nthis run: {time.process_time() - cpu0:.0f} s CPU, {time.perf_counter() - wall0:.0f} s wall, load average now "
          + " ".join(f"{x:.1f}" for x in os.getloadavg()))


def wake_rate(path="/work/shared/data/cylinder-re100-nek5000/cyl_re100_nek_pod.npz"):
    """Eight wake modes (Nek5000 cylinder, Re = 100) from 4 noisy linear probes: KF with fitted dynamics, updates per second."""
    from pathlib import Path

    from lateralline.estimation import KalmanFilter, LinearDynamics

    local = Path(__file__).resolve().parents[2] / "shared" / "data" / "cylinder-re100-nek5000" / "cyl_re100_nek_pod.npz"
    src = local if local.exists() else Path(path)
    if src.exists():
        a = np.load(src, allow_pickle=False)["a"][1500:, :8]
        label = "Nek5000 wake, 8 modes"
    else:  # a synthetic 8-mode linear oscillator (four rotating pairs)
        t = np.arange(1500) * 0.1
        a = np.stack([np.cos(w * t + p) for w in (1.0, 2.0, 3.0, 4.0) for p in (0.0, np.pi / 2)], axis=1)
        label = "synthetic 8-mode oscillator (no Nek5000 data here)"
    dyn = LinearDynamics.fit(a[:750], 0.1)
    rng = np.random.default_rng(0)
    m = rng.normal(size=(4, 8))
    sigma = 0.05 * np.abs(a @ m.T).std(axis=0)

    class Probes:
        n_modes, n_sensors, n_outputs = 8, 4, 4

        def predict(self, c):
            return np.asarray(c) @ m.T

        def jacobian(self, c):
            return m.copy()

        def whitener(self, available=None):
            return np.diag(1.0 / sigma)

    kf = KalmanFilter(Probes(), a.min(axis=0) * 1.2, a.max(axis=0) * 1.2, dyn)
    ts, err = [], []
    for k, truth in enumerate(a[750:]):
        z = truth @ m.T + sigma * rng.normal(size=4)
        tic = time.perf_counter()
        if k:
            kf.predict(0.1)
        est = kf.update(z)
        ts.append(time.perf_counter() - tic)
        err.append(est.mean - truth)
    ts = np.array(ts[1:]) * 1e3
    print(f"{label}: Kalman filter with fitted linear dynamics, 4 probes: median {np.median(ts):.3f} ms "
          f"({1e3 / np.median(ts):.0f} updates/s), p99 {np.percentile(ts, 99):.3f} ms, coefficient RMSE {np.sqrt(np.mean(np.square(err[50:]))):.3g}")


def rotation_gain(seeds=tuple(range(10)), overrides=()):
    """Chapter-4 study, dense grid: the random walk against the known rotation (the robot's turn rate), Ē and alpha RMSE."""
    model = build_model(load_scenario("joukowski", list(overrides)))
    rng_range = model.filter_upper - model.filter_lower
    variants = {
        "random walk, diffusion [0.002, 0.04] (default)": {},
        "known rotation, same diffusion": {"motion": "rotation"},
        "known rotation, diffusion [0.002, 0.002]": {"motion": "rotation", "diffusion": [0.002, 0.002]},
        "known rotation, diffusion [0.0005, 0.0005]": {"motion": "rotation", "diffusion": [0.0005, 0.0005]},
    }
    print("| motion model | median Ē % (mean over seeds) | α RMSE deg | Q RMSE mm/s |")
    print("|---|---|---|---|")
    for label, kw in variants.items():
        mdl = with_filter(model, "grid", **kw)
        if "diffusion" in kw:
            mdl = replace(mdl, filter_diffusion=np.asarray(kw["diffusion"], float) * rng_range)
        res = [estimation_case(mdl, seed)[1:4] for seed in seeds]
        e, a, q = np.mean(res, axis=0)
        print(f"| {label} | {e:.3f} | {a:.3f} | {q * 1e3:.2f} |", flush=True)


# ---------------------------------------------------------------- pytest-benchmark
_MODELS = {}


def _bench_model():
    if "two" not in _MODELS:
        _MODELS["two"] = build_model(load_scenario("joukowski", QUICK + ["motion.duration_s=2"]))
    return _MODELS["two"]


def _steps(model, kind):
    filt = with_filter(model, kind).make_filter()
    rng = np.random.default_rng(0)  # one flow condition, noisy readings (a steady stream, as at the end of the chapter-4 run)
    z0 = model.measurement.predict(model.library_coefficients[115])
    zs = [z0
          + model.measurement.observe(model.noise.sample(np.zeros(model.n_sensors), rng)) for _ in range(10)]
    filt.update(zs[0])
    state = {"k": 0}

    def step():
        state["k"] += 1
        filt.predict(0.05)
        filt.update(zs[state["k"] % len(zs)])

    return step


def _make_bench(kind):
    def test(benchmark):
        model = _bench_model()
        benchmark.pedantic(_steps(model, kind), rounds=20 if SMOKE else 200, iterations=1, warmup_rounds=2)
    test.__name__ = f"test_step_{kind}"
    return test


for _kind in ("plain",) + KINDS:
    globals()[f"test_step_{_kind}"] = _make_bench(_kind)


if __name__ == "__main__":
    main()
