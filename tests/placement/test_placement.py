"""Sensor placement: empirical Gramians, thesis indices, sweeps, optimiser, Monte Carlo, CLI.

Independent references: the analytic Gramian ``H^T R^T R H`` of a linear
model, the rank-one Gramian of a sum of absolute values, the exact Jacobian of
the measurement model (:meth:`PressureDifferences.jacobian`) whitened by
:meth:`PressureDifferences.whitener`, mirror symmetry of the flow past the symmetric
foil, the closed-form optimum of a circle criterion, and brute-force
separation checks.
"""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from lateralline import load_scenario
from lateralline.cli import app
from lateralline.errors import ConfigError
from lateralline.flow import FieldGrid, TrueFlow, generate_library, parameter_grid
from lateralline.placement import (
    SurfaceSensitivity,
    circular_distance_deg,
    empirical_gramian,
    feasible_combinations,
    gramian,
    gramian_measures,
    measure_costs,
    optimise_placement,
    output_gramians,
    placement_costs,
    separation_ok,
    surface_sensitivity,
    sweep_symmetric,
    symmetric_placements,
    thesis_gramians,
    thesis_indices,
)
from lateralline.pod import POD
from lateralline.sensors import NoiseModel, PressureDifferences, SensorLayout
from lateralline.studies.placement import Candidate, MonteCarloTable, rank_correlations, run_monte_carlo

RHO = 1000.0
SIGMA = 4.5
STEP = 5.0
ANGLES = np.arange(0.0, 360.0, STEP)


@pytest.fixture(scope="module")
def lib(foil_library):
    return foil_library  # probes every STEP = 5 deg


@pytest.fixture(scope="module")
def pod(foil_pod):
    return foil_pod


def coefficients_at(foil, lib, pod, speed, alpha_deg):
    u, v = TrueFlow(foil, lib.points(), np.zeros(0)).field(speed, np.radians(alpha_deg))
    return pod.transform(pod.field_vectors(u, v), 2)


@pytest.fixture(scope="module")
def c0(foil, lib, pod):
    return coefficients_at(foil, lib, pod, 0.3, 0.0)


@pytest.fixture(scope="module")
def eps(pod):
    return 0.01 * np.ptp(pod.coefficients_[:, :2], axis=0)


# ------------------------------------------------------------ generic Gramian
def test_linear_model_gramian_is_htr_trh():
    rng = np.random.default_rng(1)
    h = rng.normal(size=(6, 3))
    r = rng.normal(size=(4, 6))
    x0 = rng.normal(size=3)
    for e in (1e-6, 0.3, 10.0):  # exact for any perturbation: the model is linear
        np.testing.assert_allclose(empirical_gramian(lambda x: x @ h.T, x0, e), h.T @ h, rtol=1e-7 if e < 1e-3 else 1e-12)
        np.testing.assert_allclose(empirical_gramian(lambda x: x @ h.T, x0, e, r), h.T @ r.T @ r @ h, rtol=1e-7 if e < 1e-3 else 1e-12)
    with pytest.raises(ConfigError):
        empirical_gramian(lambda x: x @ h.T, x0, 0.0)


def test_sum_of_absolute_values_gives_rank_one_gramian():
    # thesis eq. 3.2 with y = H x: Dp_sum = s^T H x near x0 (s = sign(H x0)), so W = H^T s s^T H
    rng = np.random.default_rng(2)
    h = rng.normal(size=(6, 2))
    x0 = np.array([3.0, -2.0])
    s = np.sign(h @ x0)
    eps = 1e-3 * np.min(np.abs(h @ x0)) / np.abs(h).max()
    w = empirical_gramian(lambda x: np.abs(x @ h.T).sum(-1), x0, eps)
    np.testing.assert_allclose(w, np.outer(h.T @ s, h.T @ s), rtol=1e-9)
    assert abs(np.linalg.det(w)) < 1e-9 * np.trace(w) ** 2


# ----------------------------------------------------- vectorised vs direct
def test_output_gramian_equals_whitened_jacobian_of_the_measurement_model(foil, pod, c0, eps):
    angles = [150.0, 165.0, 200.0, 230.0, 250.0]  # asymmetric, five sensors
    layout = SensorLayout.from_angles(foil, angles)
    model = PressureDifferences(pod, layout, 2, NoiseModel.absolute(SIGMA, 5), RHO)
    whiten = model.whitener()
    jac = whiten @ model.jacobian(c0)
    direct = empirical_gramian(model.predict, c0, eps, whiten)
    np.testing.assert_allclose(direct, jac.T @ jac, rtol=1e-9)
    for scale in (1.0, 100.0):  # central differences of a quadratic model are exact: eps does not matter
        sens = surface_sensitivity(pod, ANGLES, c0, scale * eps, SIGMA, RHO)
        w = output_gramians(sens, sens.index_of(angles)[None])[0]
        np.testing.assert_allclose(w, jac.T @ jac, rtol=1e-9)
    # with equal noise the unwhitened sum over all pairs is N sigma^2 times the whitened Gramian, and the
    # thesis' independent-pairs likelihood (eq. 2.11) N/2 times it: the same ranking for a fixed N
    raw = model.jacobian(c0)
    np.testing.assert_allclose(raw.T @ raw, 5 * SIGMA**2 * jac.T @ jac, rtol=1e-9)
    indep = NoiseModel.absolute(SIGMA, 5).whitener(correlated=False) @ raw
    np.testing.assert_allclose(indep.T @ indep, 5 / 2 * jac.T @ jac, rtol=1e-9)


def test_off_probe_angles_with_sensor_probes_repeating_ring_probes(foil):
    # build_library puts the sensors first and then the ring: 160 deg is a probe twice
    speed, alpha = parameter_grid()
    probes = np.radians(np.concatenate([[160.0, 170.0], ANGLES]))
    lib = generate_library(foil, FieldGrid(-0.192, 0.192, -0.096, 0.096, 21, 11), speed, alpha, probes)
    pod = POD("components").fit(lib)
    c = coefficients_at(foil, lib, pod, 0.3, 0.0)
    gamma = np.array([160.21, 159.39, 123.4])
    sens = surface_sensitivity(pod, gamma, c, 1e-9, SIGMA, RHO)
    zeta = foil.center + foil.radius * np.exp(1j * np.radians(gamma))
    speed = 2 * 0.3 * np.abs(np.sin(np.radians(gamma))) / np.abs(1 - foil.a**2 / zeta**2)
    # the periodic spline through the 5 deg probe ring gives the closed-form pressure between probes
    np.testing.assert_allclose(sens.pressure_plus[0, :, 0], -0.5 * RHO * speed**2, rtol=2e-3)


def test_thesis_gramian_equals_direct_sum_of_absolute_differences(foil, pod, c0, eps):
    angles = [140.0, 160.0, 175.0, 215.0]
    model = PressureDifferences(pod, SensorLayout.from_angles(foil, angles), 2, NoiseModel.absolute(SIGMA, len(angles)), RHO)
    direct = empirical_gramian(lambda c: np.abs(model.predict(c)).sum(-1), c0, eps)
    sens = surface_sensitivity(pod, ANGLES, c0, eps, SIGMA, RHO)
    np.testing.assert_allclose(thesis_gramians(sens, sens.index_of(angles)[None])[0], direct, rtol=1e-9)


def test_envelope_average_is_mean_of_pointwise_gramians(foil, lib, pod, eps, monkeypatch):
    ops = np.array([coefficients_at(foil, lib, pod, q, a) for q, a in ((0.25, -8.0), (0.3, 4.0), (0.38, 16.0))])
    angles = [150.0, 170.0, 195.0, 225.0]
    idx = lambda s: s.index_of(angles)[None]  # noqa: E731
    env = surface_sensitivity(pod, ANGLES, ops, eps, SIGMA, RHO)
    singles = [surface_sensitivity(pod, ANGLES, op, eps, SIGMA, RHO) for op in ops]
    for fn in (output_gramians, thesis_gramians):
        np.testing.assert_allclose(fn(env, idx(env))[0], np.mean([fn(s, idx(s))[0] for s in singles], axis=0), rtol=1e-12)
    # averaging the cost instead: the mean of each point's own costs
    mean_cost = placement_costs(env, idx(env), average="cost")
    for key, value in mean_cost.items():
        assert value[0] == pytest.approx(np.mean([placement_costs(s, idx(s))[key][0] for s in singles]), rel=1e-9), key
    # the pair-table shortcut and the loop over operating points agree
    table = output_gramians(env, idx(env))
    monkeypatch.setattr(gramian, "PAIR_TABLE_LIMIT", 0)
    np.testing.assert_allclose(output_gramians(env, idx(env)), table, rtol=1e-12)


# --------------------------------------------------------------- symmetry
def test_symmetric_placements_give_symmetric_maps_and_unobservable_c2_for_the_thesis(pod, c0, eps):
    sens = surface_sensitivity(pod, ANGLES, c0, eps, SIGMA, RHO)
    sweep = sweep_symmetric(sens, np.arange(100.0, 180.1, STEP), 10.0)
    for name, m in sweep.maps.items():
        np.testing.assert_array_equal(np.isnan(m), np.isnan(m.T), err_msg=name)
        np.testing.assert_allclose(m[~np.isnan(m)], m.T[~np.isnan(m)], rtol=1e-9, err_msg=name)
    # alpha = 0 and a mirror-symmetric layout: Dp_sum is even in c2, so W_22 = 0 and I_2 = +inf ...
    feas = sweep.feasible
    assert np.all(np.isposinf(sweep.maps["I2"][feas])) and sweep.best["I2"] is None
    np.testing.assert_array_equal(sweep.maps["I3"][feas], sweep.maps["I1"][feas])
    # ... while the full vector observes c2 (finite costs) with c1 and c2 decoupled
    assert np.all(np.isfinite(sweep.maps["log_trace_inv"][feas]))
    angles, _ = symmetric_placements(np.array([160.0, 170.0]), 3.0)
    w = output_gramians(sens, sens.index_of(angles[0, 1])[None])[0]
    assert abs(w[0, 1]) < 1e-9 * np.sqrt(w[0, 0] * w[1, 1]) and w[1, 1] > 0


def test_thesis_gramian_at_alpha_zero_is_the_closed_form_pressure_difference(foil, pod, c0, eps):
    # alpha = 0, sensors at g1, g2 and mirrors: Dp_sum = 4 |p(g1) - p(g2)| and p is quadratic in c1 alone,
    # so dDp_sum/dc1 = 8 |p(g1) - p(g2)| / c1 and W_11 = (8 |p(g1) - p(g2)| / c1)^2
    gamma = np.array([100.0, 130.0, 155.0, 170.0])
    zeta = foil.center + foil.radius * np.exp(1j * np.radians(gamma))
    speed = 2 * 0.3 * np.abs(np.sin(np.radians(gamma))) / np.abs(1 - foil.a**2 / zeta**2)
    p = 0.5 * RHO * (0.3**2 - speed**2)
    sens = surface_sensitivity(pod, ANGLES, c0, eps, SIGMA, RHO)
    for i in range(gamma.size):
        for j in range(i):
            w = thesis_gramians(sens, sens.index_of([gamma[i], gamma[j], 360 - gamma[j], 360 - gamma[i]])[None])[0]
            assert w[0, 0] == pytest.approx((8 * abs(p[i] - p[j]) / c0[0]) ** 2, rel=1e-6)
            assert w[1, 1] == 0.0 and w[0, 1] == 0.0


def test_mirrored_placement_at_mirrored_alpha_has_mirrored_gramian(foil, lib, pod, eps):
    plus = surface_sensitivity(pod, ANGLES, coefficients_at(foil, lib, pod, 0.3, 6.0), eps, SIGMA, RHO)
    minus = surface_sensitivity(pod, ANGLES, coefficients_at(foil, lib, pod, 0.3, -6.0), eps, SIGMA, RHO)
    angles = np.array([135.0, 160.0, 185.0, 240.0])
    flip = np.diag([1.0, -1.0])  # c2 (~ Q sin alpha) changes sign under the mirror
    for fn in (output_gramians, thesis_gramians):
        a = fn(plus, plus.index_of(angles)[None])[0]
        b = fn(minus, minus.index_of(360.0 - angles)[None])[0]
        np.testing.assert_allclose(b, flip @ a @ flip, rtol=1e-9, atol=1e-12 * np.abs(a).max())


# ------------------------------------------------------------- separation
def test_separation_across_the_wrap():
    assert circular_distance_deg(359.0, 2.0) == pytest.approx(3.0)
    assert separation_ok([359.0, 2.0, 180.0], 3.0) and not separation_ok([359.0, 1.0, 180.0], 3.0)
    angles, feasible = symmetric_placements(np.arange(0.0, 181.0, 1.0), 4.0)
    d = circular_distance_deg(angles[..., :, None], angles[..., None, :])
    d[..., np.arange(4), np.arange(4)] = np.inf
    np.testing.assert_array_equal(feasible, d.min(axis=(-1, -2)) >= 4.0)
    assert not feasible[179, 179] and not feasible[179, 100]  # 179 is 2 deg from its mirror 181
    assert feasible[178, 100] and not feasible[0, 90]  # 0 deg is its own mirror


def test_every_optimiser_output_honours_the_separation_across_the_wrap():
    cand = np.arange(0.0, 360.0, 2.0)

    def near_zero(idx):  # wants all sensors on top of each other at 0 deg
        return (circular_distance_deg(cand[idx], 0.0) ** 2).sum(-1)

    for method in ("exhaustive", "greedy"):
        opt = optimise_placement(near_zero, cand, 3, 10.0, method=method)
        assert opt.method.startswith(method[:6])
        np.testing.assert_allclose(opt.angles_deg, [0.0, 10.0, 350.0])
        assert separation_ok(opt.angles_deg, 10.0)
    combos = feasible_combinations(cand, 3, 10.0)
    assert np.all(separation_ok(cand[combos], 10.0))
    with pytest.raises(ConfigError, match="do not fit"):
        optimise_placement(near_zero, cand, 40, 10.0)


# -------------------------------------------------------------- optimiser
def circle_sensitivity(angles_deg):
    """Pressure sensitivities g = (cos t, sin t) with unit noise: W = sum g g^T - (sum g)(sum g)^T / N."""
    t = np.radians(angles_deg)
    g = np.stack([np.cos(t), np.sin(t)], axis=-1)[None]
    return SurfaceSensitivity(np.asarray(angles_deg, float), np.zeros((1, 2)), np.ones(2), g, -g, 1.0)


@pytest.mark.parametrize("n, method", [(3, "auto"), (4, "greedy"), (5, "greedy"), (6, "greedy")])
def test_optimiser_finds_the_analytic_optimum(n, method):
    # trace W <= N, so tr(W^-1) >= 4/N and the smallest eigenvalue <= N/2, both reached exactly when
    # sum e^(i t) = sum e^(2 i t) = 0, e.g. by regular polygons (on the 3 deg grid for N = 3...6)
    cand = np.arange(0.0, 360.0, 3.0)
    sens = circle_sensitivity(cand)
    cost = lambda idx: measure_costs(output_gramians(sens, idx))["log_trace_inv"]  # noqa: E731
    opt = optimise_placement(cost, cand, n, 20.0, method=method, rng=np.random.default_rng(0))
    m = gramian_measures(output_gramians(sens, opt.indices[None]))
    assert m["trace_inv"][0] == pytest.approx(4.0 / n, rel=1e-9) and m["min_eig"][0] == pytest.approx(n / 2, rel=1e-9)
    if n <= 4:  # the equilateral triangle and the square are the only optima
        np.testing.assert_allclose(np.diff(opt.angles_deg), 360.0 / n)
    assert separation_ok(opt.angles_deg, 20.0) and opt.method.startswith("exhaustive" if method == "auto" else "greedy")


def test_greedy_matches_exhaustive_on_the_foil(pod, c0, eps):
    cand = np.arange(100.0, 260.1, STEP)
    sens = surface_sensitivity(pod, cand, c0, eps, SIGMA, RHO)
    cost = lambda idx: measure_costs(output_gramians(sens, idx))["log_trace_inv"]  # noqa: E731
    ex = optimise_placement(cost, cand, 3, 5.0, method="exhaustive")
    gr = optimise_placement(cost, cand, 3, 5.0, method="greedy")
    assert ex.evaluations == len(feasible_combinations(cand, 3, 5.0))
    assert gr.cost == pytest.approx(ex.cost, abs=1e-9)


def test_indices_and_measures_by_hand():
    w = np.array([[[4.0, 1.0], [1.0, 2.0]], [[1.0, 0.0], [0.0, 0.0]]])
    idx = thesis_indices(w, weights=(0.5, 0.0, 2.0))
    np.testing.assert_allclose(idx["I1"], [-np.log(4.0), 0.0])
    assert idx["I2"][1] == np.inf and idx["I3"][0] == pytest.approx(-np.log(6.0))
    np.testing.assert_allclose(idx["Ic"], [0.5 * -np.log(4.0) + 2.0 * -np.log(6.0), 0.0])  # l2 = 0 drops I2
    m = gramian_measures(w)
    lam = np.linalg.eigvalsh(w[0])
    assert m["min_eig"][0] == pytest.approx(lam[0]) and m["cond"][0] == pytest.approx(lam[1] / lam[0])
    assert m["trace_inv"][0] == pytest.approx(np.trace(np.linalg.inv(w[0])))
    assert m["cond"][1] == np.inf and m["trace_inv"][1] == np.inf and m["min_eig"][1] == 0.0
    # four sensors give three independent differences: four coefficients are never all observable
    rng = np.random.default_rng(3)
    g = rng.normal(size=(1, 12, 4))
    sens = SurfaceSensitivity(np.arange(0.0, 360.0, 30.0), np.zeros((1, 4)), np.ones(4), g, -g, 1.0)
    costs = measure_costs(output_gramians(sens, feasible_combinations(sens.theta_deg, 4, 10.0)))
    assert all(np.all(np.isposinf(v)) for v in costs.values())


def test_one_degree_sweep_covers_the_feasible_grid(pod, c0, eps):
    # (its speed is measured by benchmarks/bench_core.py, not asserted here)
    gamma = np.arange(90.0, 180.1, 1.0)
    lib_angles = np.unique(np.mod(np.concatenate([gamma, 360 - gamma]), 360))
    sens = surface_sensitivity(pod, lib_angles, c0, eps, SIGMA, RHO)
    sweep = sweep_symmetric(sens, gamma, 3.0)
    i1 = sweep.maps["I1"]
    assert i1.shape == (91, 91) and sweep.seconds > 0
    g1, g2 = np.meshgrid(gamma, gamma, indexing="ij")
    # feasible: the four sensors g1, g2, 360 - g1, 360 - g2 pairwise at least 3 deg apart (README: 7 482 pairs)
    feasible = (np.abs(g1 - g2) >= 3) & (np.minimum(360 - 2 * g1, 2 * g1) >= 3) & (np.minimum(360 - 2 * g2, 2 * g2) >= 3)
    feasible &= (np.abs(g1 - (360 - g2)) >= 3)
    assert feasible.sum() == 7482
    assert np.array_equal(~np.isnan(i1), feasible)


# --------------------------------------------------------------- scenario
@pytest.mark.parametrize(
    "override, pattern",
    [
        ("placement.min_separation_degs=3", "unknown scenario key placement.min_separation_degs"),
        ("placement.weights=[1, 2]", "three non-negative numbers"),
        ("placement.criterion=det", "criterion must be"),
        ("placement.gamma_min_deg=190", "gamma_min_deg < gamma_max_deg"),
        ("placement.epsilon_fraction=0", "epsilon_fraction"),
        ("placement.n_sensors=1", "at least 2"),
        ("placement.mc_seeds=-1", "non-negative"),
    ],
)
def test_placement_section_is_validated(override, pattern):
    with pytest.raises(ConfigError, match=pattern):
        load_scenario("joukowski", [override])


# ------------------------------------------------------------ Monte Carlo
def test_rank_correlation_signs():
    cands = [Candidate(str(k), np.array([float(k)]), {"good": float(k), "bad": -float(k), "flat": 1.0}) for k in range(5)]
    err = np.arange(5.0)[:, None] + np.array([[0.0, 0.2]])
    corr = rank_correlations(cands, MonteCarloTable([c.label for c in cands], np.arange(2), err, err))
    assert corr["good"]["ebar_rho"] == pytest.approx(1.0) and corr["bad"]["alpha_rho"] == pytest.approx(-1.0)
    assert np.isnan(corr["flat"]["ebar_rho"]) and corr["good"]["n"] == 5


def test_monte_carlo_run_equals_run_estimation_study():
    from lateralline.offline import build_model
    from lateralline.studies import run_estimation_study

    small = ["field.nx=31", "field.ny=15", "motion.duration_s=1.2", "filter.grid_points=31", "mapping.kind=interpolation"]
    sc = load_scenario("joukowski", small)
    angles = [150.0, 165.0, 195.0, 210.0]
    table = run_monte_carlo(build_model(sc), [Candidate("x", np.array(angles), {})], [3])
    ref = run_estimation_study(load_scenario("joukowski", small + [f"sensors.angles_deg={angles}", "run.seed=3"])).run
    assert table.ebar[0, 0] == pytest.approx(ref.median_ebar(1.0), rel=1e-9)
    assert table.alpha_rmse_deg[0, 0] == pytest.approx(np.degrees(ref.alpha_rmse(1.0)), rel=1e-9)


# ---------------------------------------------------------------------- CLI
def test_place_sensors_cli(tmp_path):
    args = ["place-sensors", "joukowski", "--json", "--out", str(tmp_path)]
    for s in ("field.nx=31", "field.ny=15", "motion.duration_s=1.2", "filter.grid_points=31", "placement.angle_step_deg=6",
              "placement.gamma_min_deg=120", "placement.arc_min_deg=120", "placement.arc_max_deg=240",
              "placement.mc_seeds=2", "placement.mc_random=1", "placement.envelope_stride=11", "placement.min_separation_deg=6",
              "mapping.kind=interpolation"):
        args += ["--set", s]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    # not a terminal: a line per stage on stderr, the Monte Carlo runs counted
    stages = [ln for ln in res.stderr.splitlines() if ln.startswith("place-sensors: ")]
    words = [ln.split(":")[1].split()[0] for ln in stages]
    assert words[:4] == ["offline", "pressure", "symmetric", "optimiser"] and words[4].isdigit() and words[5] == "Monte", res.stderr
    n_runs = int(words[4]) * 2  # candidates x seeds
    assert f"monte carlo runs: {n_runs} of {n_runs} runs" in res.stderr
    best = s["best"]["nominal"]["I1"]["gamma_deg"]
    assert best[0] > best[1] and separation_ok([best[0], best[1], 360 - best[1], 360 - best[0]], 6.0)
    assert s["best"]["nominal"]["I2"] is None  # alpha = 0, symmetric layouts: W_22 = 0
    assert s["thesis_best_gamma_deg"]["I1"] == [160.21, 159.39]
    rows = s["monte_carlo"]["rows"]
    assert s["monte_carlo"]["seeds"] == [0, 1] and rows[0]["label"].startswith("scenario layout")
    assert all(r["ebar_mean_percent"] > 0 and r["alpha_rmse_mean_deg"] > 0 for r in rows)
    for opt in s["optimiser"].values():
        assert separation_ok(opt["angles_deg"], 6.0) and len(opt["angles_deg"]) == 4
    for name in ("scenario.toml", "summary.json", "placement.nc", "placement_thesis_nominal.png",
                 "placement_thesis_envelope.png", "placement_output.png", "placement_monte_carlo.png", "placement_layout.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert not list(tmp_path.glob("*.part"))
    for setting in ("placement.weights=[1]", "motion.duration_s=0.5"):
        bad = CliRunner().invoke(app, ["place-sensors", "joukowski", "--set", setting, "--out", str(tmp_path / "bad")])
        assert bad.exit_code == 3 and len(bad.output.strip().splitlines()) == 1, bad.output
        assert not (tmp_path / "bad").exists() or not any((tmp_path / "bad").iterdir())
