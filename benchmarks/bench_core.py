"""Benchmark: snapshot-library build, POD fit, filter update, mapping and control-step time.

Run:  python benchmarks/bench_core.py
Prints the median of several repetitions of each step for the default
Joukowski scenario (231 snapshots, ~9400 fluid points) and the machine used.
"""

from __future__ import annotations

import os
import platform
import time

import numpy as np

from lateralline import load_scenario
from lateralline.bodies import make_body
from lateralline.control import PIDController, RotationDynamics
from lateralline.offline import build_layout, build_library, build_mapping, build_model, build_pod
from lateralline.sensors import difference_matrix


def _median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        tic = time.perf_counter()
        fn()
        times.append(time.perf_counter() - tic)
    return float(np.median(times))


def main():
    print(f"machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}, numpy {np.__version__}")
    for overrides, label in (
        ([], "components, 2 modes, 151^2 grid"),
        (["pod.formulation=speed", "pod.n_modes=4", "filter.grid_points=31"], "speed, 4 modes, 31^4 grid"),
    ):
        sc = load_scenario("joukowski", overrides)
        body = make_body(sc.body)
        layout = build_layout(sc, body)
        t_lib = _median_time(lambda: build_library(sc, body, layout), 5)
        snaps = build_library(sc, body, layout)
        t_pod = _median_time(lambda: build_pod(sc, snaps), 5)
        pod = build_pod(sc, snaps)
        model = build_model(sc)
        tic = time.perf_counter()
        filt = model.make_filter()
        t_build = time.perf_counter() - tic
        rng = np.random.default_rng(0)
        z = difference_matrix(layout.n_sensors) @ rng.normal(0, 5, layout.n_sensors)
        steps = []
        for _ in range(50):
            tic = time.perf_counter()
            filt.predict(0.05)
            filt.update(z)
            steps.append(time.perf_counter() - tic)
        print(f"[{label}] library build {t_lib * 1e3:.1f} ms ({snaps.n_snapshots} snapshots x {snaps.n_points} points), "
              f"POD fit {t_pod * 1e3:.1f} ms, filter set-up {t_build * 1e3:.1f} ms, "
              f"filter predict+update median {np.median(steps) * 1e3:.2f} ms")
        t_map = _median_time(lambda: build_mapping(sc, pod, snaps), 3)
        mapping = build_mapping(sc, pod, snaps)
        tic = time.perf_counter()
        params = model.make_parameters(filt)
        t_params = time.perf_counter() - tic
        est = filt.estimate()
        t_pred = _median_time(lambda: mapping.predict(est.map), 50)
        t_sum = _median_time(lambda: params.summarise(filt.posterior_points()), 20)
        print(f"[{label}] MLP mapping fit ({sc.mapping.hidden} hidden, {sc.mapping.restarts} restarts) {t_map:.2f} s, "
              f"posterior push-forward set-up {t_params * 1e3:.0f} ms, mapping of the MAP {t_pred * 1e6:.0f} us, "
              f"alpha/Q marginals per sample {t_sum * 1e3:.2f} ms")
    dyn = RotationDynamics(sc.control.inertia_kg_m2)
    pid = PIDController(1.0, 0.02, dt=0.05)
    state = np.array([np.radians(5.0), 0.0])
    t_ode = _median_time(lambda: dyn.advance(state, pid.step(-state[0]), 0.3, 0.05), 50)
    print(f"PID step + ODE integration over one 50 ms sample (LSODA): {t_ode * 1e3:.2f} ms")


def bench_placement():
    """Symmetric four-sensor sweeps on a 1 deg grid (nominal point and 231-point envelope) and the free optimiser."""
    from lateralline.placement import COSTS, optimise_placement, placement_costs, sweep_symmetric
    from lateralline.studies.placement import nominal_coefficients, placement_sensitivities

    sc = load_scenario("joukowski")
    body = make_body(sc.body)
    snaps = build_library(sc, body, build_layout(sc, body))
    pod = build_pod(sc, snaps)
    coeffs = nominal_coefficients(sc, body, snaps, pod)
    ring = np.arange(0.0, 360.0, 1.0)
    sens = placement_sensitivities(sc, pod, coeffs, ring)
    runs = (("nominal", "nominal", "gramian"), ("envelope, mean Gramian", "envelope", "gramian"), ("envelope, mean index", "envelope", "cost"))
    for lo in (90.0, 0.0):
        gamma = np.arange(lo, 180.5, 1.0)
        for label, key, average in runs:
            s = sens[key]
            sweep_symmetric(s, gamma[:5], 3.0)  # warm-up (pair table)
            t = _median_time(lambda: sweep_symmetric(s, gamma, 3.0, average=average), 3)
            print(f"[placement] symmetric sweep gamma in [{lo:g}, 180] deg, 1 deg grid ({gamma.size ** 2} placements), "
                  f"{label} ({s.coefficients.shape[0]} operating points): {t * 1e3:.0f} ms for all 7 indices")
    arc = np.arange(90.0, 270.5, 1.0)
    cost = COSTS[sc.placement.criterion]
    for label, key, average in runs:
        s = sens[key]
        idx = s.index_of(arc)
        tic = time.perf_counter()
        opt = optimise_placement(lambda i: placement_costs(s, idx[i], average=average, thesis=False)[cost], arc, 4, 3.0,
                                 rng=np.random.default_rng(0))
        print(f"[placement] free optimiser, 4 sensors on [90, 270] deg ({label}, {cost}): {time.perf_counter() - tic:.2f} s, "
              f"{opt.evaluations} placements evaluated, {opt.method}")


if __name__ == "__main__":
    main()
    bench_placement()
