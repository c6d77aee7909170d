"""truth.kind = "unsteady_panel": the unsteady panel method as the true flow of the estimation study.

References: the steady panel truth (TrueFlow) in the steady limit (no rotation), the boundary condition of
the unsteady flow (no flow through the moving wall), Theodorsen-like lag of the pressure at k = 0.4.
"""

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.bodies import panel_body
from lateralline.errors import ConfigError
from lateralline.flow import SinusoidalRotation, TrueFlow, UnsteadyTruth
from lateralline.offline import build_model
from lateralline.studies import make_truth
from lateralline.studies.closed_loop import run_control_study
from lateralline.studies.estimation import rotation_of, simulate_estimation

TIMES = np.arange(21) / 20.0


@pytest.fixture(scope="module")
def foil():
    return panel_body("naca0012", n_panels=120, chord=0.2)


def test_without_rotation_it_is_the_steady_truth(foil):
    theta = np.radians([170.0, 180.0, 190.0, 200.0])
    pts = np.array([-0.15 + 0.05j, 0.05 - 0.04j, 0.2 + 0.01j])
    still = SinusoidalRotation(0.0, 0.2, np.radians(3.0))
    truth = UnsteadyTruth(foil, still, 0.3, TIMES, theta, pts, steps_per_sample=2)
    steady = TrueFlow(foil, pts, theta)
    a = np.radians(3.0)
    for t in (0.0, 0.5, 1.0):
        p = truth.sensor_pressure(0.3, a, t=t)
        assert np.max(np.abs(p - steady.sensor_pressure(0.3, a))) < 1e-6 * 0.5 * 1000 * 0.09
        np.testing.assert_allclose(truth.field(0.3, a, t=t), steady.field(0.3, a), atol=1e-6 * 0.3)
    with pytest.raises(ConfigError, match="samples"):
        truth.sensor_pressure(0.3, a, t=0.525)
    with pytest.raises(ConfigError, match="alpha"):
        truth.sensor_pressure(0.3, a + 0.1, t=0.5)


def test_pitching_truth_lags_and_keeps_the_wall_impermeable(foil):
    rot = SinusoidalRotation(np.radians(5.0), 0.2 * 0.2 / 0.192, 0.0)  # k = pi f c / U = 0.4 with c = 0.2 m
    times = np.arange(97) / 10.0  # two periods
    mid = 0.5 * (foil.nodes[:-1] + foil.nodes[1:])
    normal = -1j * np.diff(foil.nodes) / np.abs(np.diff(foil.nodes))
    probe = (mid + 0.01 * np.abs(np.diff(foil.nodes)) * normal)[7:-7:7]  # just outside the wall, away from the trailing edge
    truth = UnsteadyTruth(foil, rot, 0.3, times, np.radians([150.0, 210.0]), probe, steps_per_sample=2)
    state = truth.run.states[-1]
    u, v = state.relative(probe, rotating=True)
    assert np.max(np.abs((np.conj(normal[7:-7:7]) * (u + 1j * v)).real)) < 2e-3 * 0.3  # the wall moves with the body
    steady = TrueFlow(foil, probe, np.radians([150.0, 210.0]))
    dp = np.array([truth.sensor_pressure(0.3, rot.alpha(t), t=t) @ [1, -1] for t in times])
    dq = np.array([steady.sensor_pressure(0.3, rot.alpha(t)) @ [1, -1] for t in times])
    last = times >= times[-1] - 1.0 / rot.frequency
    om = 2 * np.pi * rot.frequency
    basis = np.stack([np.ones(last.sum()), np.cos(om * times[last]), np.sin(om * times[last])], 1)
    fit = lambda y: complex(*np.linalg.lstsq(basis, y[last], rcond=None)[0][[2, 1]])  # noqa: E731
    ratio = fit(dp) / fit(dq)
    # at k = 0.4 the unsteady pressure difference is smaller than the quasi-steady one and out of phase with it
    assert 0.4 < abs(ratio) < 0.95 and abs(np.degrees(np.angle(ratio))) > 3.0


def test_scenario_settings_and_refusals():
    sc = load_scenario("naca0012", ["truth.kind=unsteady_panel", "motion.duration_s=0.3", "motion.amplitude_deg=0",
                                    "motion.offset_deg=2", "field.nx=41", "field.ny=21"])
    model = build_model(sc)
    m = sc.motion
    runs = [simulate_estimation(model, rotation_of(sc), speed=m.speed_m_s, duration=m.duration_s, sample_rate=m.sample_rate_hz,
                                rng=np.random.default_rng(3), truth=truth) for truth in (make_truth(model), None)]
    assert isinstance(make_truth(model), UnsteadyTruth)
    assert np.max(np.abs(runs[0].pressures - runs[1].pressures)) < 1e-6  # same noise draws, same (steady) truth
    with pytest.raises(ConfigError, match="truth.file"):
        load_scenario("naca0012", ["truth.kind=unsteady_panel", "truth.file=library:joukowski_viscous"])
    with pytest.raises(ConfigError, match="truth.kind"):
        load_scenario("naca0012", ["truth.kind=urans"])
    with pytest.raises(ConfigError, match="closed loop"):
        run_control_study(load_scenario("naca0012", ["truth.kind=unsteady_panel"]))


def test_a_blunt_body_keeps_its_circulation():
    disc = panel_body("circle", n_panels=120, chord=0.1)
    theta = np.radians([30.0, 100.0, 180.0, 260.0])
    pts = np.array([0.1 + 0.02j, -0.07 - 0.05j])
    still = SinusoidalRotation(0.0, 0.2, np.radians(10.0))
    truth = UnsteadyTruth(disc, still, 0.3, TIMES, theta, pts, steps_per_sample=2, circulation=0.02)
    steady = TrueFlow(disc, pts, theta, circulation=0.02)
    a = np.radians(10.0)
    for t in (0.0, 0.5):
        np.testing.assert_allclose(truth.sensor_pressure(0.3, a, t=t), steady.sensor_pressure(0.3, a), atol=1e-6 * 45.0)
        np.testing.assert_allclose(truth.field(0.3, a, t=t), steady.field(0.3, a), atol=1e-6 * 0.3)
    assert truth.run.circulation == pytest.approx(0.02, abs=1e-12)
