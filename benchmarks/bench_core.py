"""Benchmark: snapshot-library build, POD fit, filter update, mapping, control step and the sensor-placement sweeps.

Run:  pytest benchmarks/bench_core.py [--smoke]     (or: python benchmarks/bench_core.py [--smoke])
For the default Joukowski scenario (231 snapshots, ~9400 fluid points), with
two configurations: ``components``, 2 modes, 151^2 grid, and ``speed``, 4
modes, 31^4 grid.  The POD fit is measured against numpy's thin SVD of the
same matrix (the default ``auto`` method picks it: a ratio of about 1); the
filter against nothing yet (its plain reference is in bench_filters.py).
Smoke mode: a 41 x 21 field grid, 31^2 and 9^4 filter grids, a 10 deg
placement grid.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.bodies import make_body
from lateralline.control import PIDController, RotationDynamics
from lateralline.offline import build_layout, build_library, build_mapping, build_model, build_pod
from lateralline.sensors import difference_matrix

CONFIGS = {
    "components, 2 modes": (["pod.formulation=components", "pod.n_modes=2"], 151, 31),
    "speed, 4 modes": (["pod.formulation=speed", "pod.n_modes=4"], 31, 9),
}
SMOKE_FIELD = ["field.nx=41", "field.ny=21", "mapping.restarts=1"]


@pytest.fixture(scope="module", params=list(CONFIGS))
def setup(request, smoke):
    overrides, points, smoke_points = CONFIGS[request.param]
    grid = smoke_points if smoke else points
    sc = load_scenario("joukowski", overrides + [f"filter.grid_points={grid}"] + (SMOKE_FIELD if smoke else []))
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    snaps = build_library(sc, body, layout)
    model = build_model(sc)
    return {"label": f"{request.param}, {grid}^{sc.pod.n_modes} grid", "sc": sc, "body": body, "layout": layout, "snaps": snaps,
            "model": model}


def test_library_build(compare, setup):
    s = setup
    out = compare(lambda: build_library(s["sc"], s["body"], s["layout"]), rounds=5, label=f"[{s['label']}] snapshot library build")
    out["info"].update(snapshots=s["snaps"].n_snapshots, points=s["snaps"].n_points)


def test_pod_fit(compare, setup):
    s = setup
    pod = build_pod(s["sc"], s["snaps"])
    x = pod.field_vectors(s["snaps"].u, s["snaps"].v).T
    out = compare(lambda: build_pod(s["sc"], s["snaps"]), reference=lambda: np.linalg.svd(x, full_matrices=False), rounds=5,
                  label=f"[{s['label']}] POD fit (auto), against numpy's thin SVD of the {x.shape[0]} x {x.shape[1]} matrix")
    out["info"].update(method=out["result"].method_)


def test_filter_setup(compare, setup):
    compare(setup["model"].make_filter, rounds=3, label=f"[{setup['label']}] filter set-up")


def test_filter_step(compare, setup):
    s = setup
    filt = s["model"].make_filter()
    rng = np.random.default_rng(0)
    z = difference_matrix(s["layout"].n_sensors) @ rng.normal(0, 5, s["layout"].n_sensors)

    def step():
        filt.predict(0.05)
        filt.update(z)

    compare(step, rounds=50, label=f"[{s['label']}] filter predict + update, per sample")


def test_mapping_fit(compare, setup):
    s = setup
    model = s["model"]
    out = compare(lambda: build_mapping(s["sc"], model.pod, s["snaps"]), rounds=3,
                  label=f"[{s['label']}] MLP mapping fit ({s['sc'].mapping.hidden} hidden, {s['sc'].mapping.restarts} restarts)")
    out["info"].update(hidden=s["sc"].mapping.hidden, restarts=s["sc"].mapping.restarts)


def test_posterior_summaries(compare, setup):
    s = setup
    model = s["model"]
    filt = model.make_filter()
    compare(lambda: model.make_parameters(filt), rounds=3, label=f"[{s['label']}] posterior push-forward set-up")


def test_mapping_of_the_map(compare, setup):
    model = setup["model"]
    est = model.make_filter().estimate()
    compare(lambda: model.mapping.predict(est.map), rounds=50, label=f"[{setup['label']}] mapping of the MAP, one sample")


def test_alpha_q_marginals(compare, setup):
    model = setup["model"]
    filt = model.make_filter()
    params = model.make_parameters(filt)
    compare(lambda: params.summarise(filt.posterior_points()), rounds=20, label=f"[{setup['label']}] alpha/Q marginals + intervals, one sample")


def test_control_step(compare):
    sc = load_scenario("joukowski")
    dyn = RotationDynamics(sc.control.inertia_kg_m2)
    pid = PIDController(1.0, 0.02, dt=0.05)
    state = np.array([np.radians(5.0), 0.0])
    compare(lambda: dyn.advance(state, pid.step(-state[0]), 0.3, 0.05), rounds=50,
            label="PID step + ODE integration over one 50 ms sample (LSODA)")


@pytest.fixture(scope="module")
def placement(smoke):
    from lateralline.studies.placement import nominal_coefficients, placement_sensitivities

    sc = load_scenario("joukowski", SMOKE_FIELD if smoke else [])
    body = make_body(sc.body)
    snaps = build_library(sc, body, build_layout(sc, body))
    pod = build_pod(sc, snaps)
    coeffs = nominal_coefficients(sc, body, snaps, pod)
    step = 10.0 if smoke else 1.0
    ring = np.arange(0.0, 360.0, step)
    return sc, placement_sensitivities(sc, pod, coeffs, ring), step


RUNS = (("nominal", "nominal", "gramian"), ("envelope, mean Gramian", "envelope", "gramian"), ("envelope, mean index", "envelope", "cost"))


@pytest.mark.parametrize("lo", [90.0, 0.0])
@pytest.mark.parametrize("run", RUNS, ids=[r[0] for r in RUNS])
def test_placement_sweep(compare, placement, lo, run):
    from lateralline.placement import sweep_symmetric

    sc, sens, step = placement
    label, key, average = run
    s = sens[key]
    gamma = np.arange(lo, 180.0 + step / 2, step)
    sweep_symmetric(s, gamma[:5], 3.0)  # warm-up (pair table)
    out = compare(lambda: sweep_symmetric(s, gamma, 3.0, average=average), rounds=3,
                  label=f"[placement] symmetric sweep gamma in [{lo:g}, 180] deg, {step:g} deg grid, {label}, all 7 indices")
    out["info"].update(placements=gamma.size**2, operating_points=s.coefficients.shape[0])


@pytest.mark.parametrize("run", RUNS, ids=[r[0] for r in RUNS])
def test_placement_optimiser(compare, placement, run):
    from lateralline.placement import COSTS, optimise_placement, placement_costs

    sc, sens, step = placement
    label, key, average = run
    s = sens[key]
    arc = np.arange(90.0, 270.0 + step / 2, step)
    idx = s.index_of(arc)
    cost = COSTS[sc.placement.criterion]
    out = compare(lambda: optimise_placement(lambda i: placement_costs(s, idx[i], average=average, thesis=False)[cost], arc, 4, 3.0,
                                             rng=np.random.default_rng(0)), rounds=1,
                  label=f"[placement] free optimiser, 4 sensors on [90, 270] deg ({label}, {cost})")
    out["info"].update(evaluations=out["result"].evaluations, method=out["result"].method)


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-q", "-p", "no:cacheprovider", *sys.argv[1:]]))
