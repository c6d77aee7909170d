"""Rotational dynamics, PID and the sampled closed loop.

Independent references: the closed-form response of the damped linear
oscillator the plant reduces to, the discrete PID's step and ramp responses
worked out by hand, scipy.signal's zero-order-hold discretisation, the
stability boundary of a sampled first-order loop, and the textbook inertia of
an ellipse.
"""

import numpy as np
import pytest
from scipy.signal import cont2discrete

from lateralline.bodies import prism_inertia as foil_inertia
from lateralline.control import PIDController, RotationDynamics, check_stability, closed_loop_poles
from lateralline.errors import ConfigError


def oscillator(t, j, k, c, torque, alpha0, omega0):
    """alpha(t) of J a'' + K a' + c a = T, a(0) = alpha0, a'(0) = -omega0, underdamped (closed form)."""
    wn = np.sqrt(c / j)
    zeta = k / (2.0 * np.sqrt(c * j))
    wd = wn * np.sqrt(1.0 - zeta**2)
    ss = torque / c
    a0 = alpha0 - ss
    b0 = (-omega0 + zeta * wn * a0) / wd
    return ss + np.exp(-zeta * wn * t) * (a0 * np.cos(wd * t) + b0 * np.sin(wd * t))


def test_open_loop_matches_damped_oscillator():
    # J alpha'' + K_p alpha' + C_p Q^2 alpha = T_c; underdamped so the test sees oscillation, decay and offset
    j, cp, kp, q, torque = 0.05, 2.0, 0.02, 0.4, 0.01
    dyn = RotationDynamics(j, cp, kp)
    state = np.array([np.radians(5.0), 0.3])
    t, dt = 0.0, 0.05
    for _ in range(120):
        state = dyn.advance(state, torque, q, dt)
        t += dt
        expect = oscillator(t, j, kp, cp * q**2, torque, np.radians(5.0), 0.3)
        assert state[0] == pytest.approx(expect, abs=1e-8)
    # the omega convention: Omega = -alpha'
    h = 1e-6
    da = (oscillator(t + h, j, kp, cp * q**2, torque, np.radians(5.0), 0.3) - oscillator(t - h, j, kp, cp * q**2, torque, np.radians(5.0), 0.3)) / (2 * h)
    assert state[1] == pytest.approx(-da, abs=1e-6)


def test_thesis_plant_is_stiff_and_overdamped_and_still_accurate():
    # C_p = K_p = 1, J ~ 4e-3 kg m^2: poles near -0.09 and -240 1/s
    j = 4.17e-3
    dyn = RotationDynamics(j)
    a, _ = dyn.matrices(0.3)
    poles = np.sort(np.linalg.eigvals(a).real)
    root = np.sqrt(1.0 - 4.0 * j * 0.09)
    np.testing.assert_allclose(poles, np.sort([(-1 - root) / (2 * j), (-1 + root) / (2 * j)]), rtol=1e-10)
    state = np.array([0.1, 0.0])
    for _ in range(40):
        state = dyn.advance(state, 0.0, 0.3, 0.05)
    # two-exponential closed form at t = 2 s
    s1, s2 = poles
    c2 = 0.1 * s1 / (s1 - s2)
    c1 = 0.1 - c2
    assert state[0] == pytest.approx(c1 * np.exp(s1 * 2.0) + c2 * np.exp(s2 * 2.0), rel=1e-7)


def test_pid_step_and_ramp_responses():
    pid = PIDController(2.0, 0.5, 0.1, dt=0.1)
    # unit step: u_k = kp + ki * dt * (k + 1); no derivative kick on the first sample, none after
    u = [pid.step(1.0) for _ in range(5)]
    np.testing.assert_allclose(u, [2.0 + 0.5 * 0.1 * (k + 1) for k in range(5)], rtol=1e-12)
    pid.reset()
    # ramp e_k = k dt: integral dt^2 (0 + 1 + ... + k), derivative 1 from the second sample on
    u = [pid.step(k * 0.1) for k in range(5)]
    expect = [2.0 * k * 0.1 + 0.5 * 0.01 * k * (k + 1) / 2 + (0.1 if k > 0 else 0.0) for k in range(5)]
    np.testing.assert_allclose(u, expect, rtol=1e-12, atol=1e-15)


def test_pid_saturation_and_antiwindup():
    pid = PIDController(1.0, 10.0, dt=0.1, torque_limit=0.5)
    u = [pid.step(1.0) for _ in range(10)]
    assert u == [0.5] * 10
    assert pid.integral == 0.0  # never accumulated while saturated
    assert pid.step(-0.2) == pytest.approx(-0.2 + 10.0 * (-0.02))


def discrete_loop(j, cp, kp_plant, q, gains, dt):
    """Closed-loop one-step map assembled from scipy.signal's ZOH discretisation."""
    a = np.array([[0.0, -1.0], [cp * q**2 / j, -kp_plant / j]])
    b = np.array([[0.0], [-1.0 / j]])
    ad, bd, *_ = cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    k1, k2, k3 = gains
    # state (alpha, Omega, I_{k-1}, e_{k-1}); e_k = -alpha_k
    u = np.array([-k1 - k2 * dt - k3 / dt, 0.0, k2, -k3 / dt])
    m = np.zeros((4, 4))
    m[:2, :2] = ad
    m[:2] += bd @ u[None, :]
    m[2] = [-dt, 0, 1, 0]
    m[3] = [-1, 0, 0, 0]
    return m


def test_sampled_loop_matches_zoh_discretisation():
    j, q, dt, gains = 0.02, 0.3, 0.05, (0.8, 0.3, 0.01)
    dyn = RotationDynamics(j)
    pid = PIDController(*gains, dt=dt)
    m = discrete_loop(j, 1.0, 1.0, q, gains, dt)
    np.testing.assert_allclose(np.sort_complex(closed_loop_poles(dyn, pid, q)), np.sort_complex(np.linalg.eigvals(m)), atol=1e-10)
    # simulate with the ODE solver and perfect feedback; compare with iterating the map
    state = np.array([np.radians(5.0), 0.0])
    x = np.array([np.radians(5.0), 0.0, 0.0, -np.radians(5.0)])  # e_{-1} = e_0: no derivative kick
    pid.reset()
    for _ in range(60):
        torque = pid.step(-state[0])
        state = dyn.advance(state, torque, q, dt)
        x = m @ x
        assert state[0] == pytest.approx(x[0], abs=1e-9)


def test_stability_boundary_of_sampled_proportional_loop():
    # nearly massless plant: K a' = -c a + T with ZOH gives the pole phi - (1 - phi) kp / c,
    # phi = exp(-c dt / K), so the loop goes unstable at kp = c (1 + phi) / (1 - phi)
    c, dt = 0.09, 0.05
    phi = np.exp(-c * dt)
    kp_crit = c * (1 + phi) / (1 - phi)
    dyn = RotationDynamics(1e-7)
    check_stability(dyn, PIDController(0.98 * kp_crit, dt=dt), 0.3)
    with pytest.raises(ConfigError, match="unstable closed loop"):
        check_stability(dyn, PIDController(1.02 * kp_crit, dt=dt), 0.3)


def test_integral_only_gain_zero_is_not_marginal():
    rho = check_stability(RotationDynamics(4e-3), PIDController(1.0, 0.0, 0.0, dt=0.05), 0.3)
    assert rho < 1


def test_ellipse_inertia():
    a, b, span = 0.096, 0.019, 0.1
    t = np.linspace(0, 2 * np.pi, 20001)[:-1]
    body, added = foil_inertia(a * np.cos(t) + 1j * b * np.sin(t), span)
    assert body == pytest.approx(1000.0 * np.pi * a * b * (a**2 + b**2) / 4 * span, rel=1e-6)
    assert added == pytest.approx(np.pi * 1000.0 * (a**2 - b**2) ** 2 / 8 * span, rel=1e-6)
    _, added_circle = foil_inertia(0.03 * np.exp(1j * t), span)
    assert added_circle == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("bad", [0.0, -1.0, np.nan])
def test_non_positive_inertia_rejected(bad):
    with pytest.raises(ConfigError, match="inertia"):
        RotationDynamics(bad)


def test_bad_controller_settings():
    with pytest.raises(ConfigError, match="time step"):
        PIDController(1.0, dt=0.0)
    with pytest.raises(ConfigError, match="torque limit"):
        PIDController(1.0, dt=0.1, torque_limit=-1.0)
    with pytest.raises(TypeError):
        PIDController(1.0, dt=0.1, gain=3)  # unknown keyword


# ---------------------------------------------------- added by the mutation review
def test_pid_saturates_negative_torque_symmetrically():
    # the limit is on |T_c|: a large negative error gives -limit, and the integral stays unwound
    pid = PIDController(1.0, 10.0, dt=0.1, torque_limit=0.5)
    assert [pid.step(-1.0) for _ in range(3)] == [-0.5] * 3
    assert pid.integral == 0.0
    assert pid.step(0.2) == pytest.approx(0.2 + 10.0 * 0.2 * 0.1)  # kp e + ki e dt: nothing wound up


@pytest.mark.parametrize("ki, kd", [(0.0, 0.01), (0.0, 0.05), (0.3, 0.0)])
def test_pd_and_pi_loop_poles_of_nearly_massless_plant(ki, kd):
    # J -> 0: K a' = -c a + T, exact ZOH a_{k+1} = phi a_k + g T_k, phi = exp(-c dt / K), g = (1 - phi) / c (K = 1).
    # PD, T_k = -kp a_k - kd (a_k - a_{k-1}) / dt:      z^2 - (phi - g (kp + kd / dt)) z - g kd / dt = 0
    # PI, T_k = -kp a_k + ki I_k, I_k = I_{k-1} - a_k dt: z^2 - (1 + phi - g kp - g ki dt) z + (phi - g kp) = 0
    # and the fast pole exp(-K dt / J) = 0 of the vanishing inertia: three poles either way
    c, dt, kp = 0.09, 0.05, 0.5
    phi = np.exp(-c * dt)
    g = (1.0 - phi) / c
    if kd:
        quadratic = [1.0, -(phi - g * (kp + kd / dt)), -g * kd / dt]
    else:
        quadratic = [1.0, -(1.0 + phi - g * kp - g * ki * dt), phi - g * kp]
    expect = np.sort_complex(np.concatenate([np.roots(quadratic), [0.0]]))
    poles = closed_loop_poles(RotationDynamics(1e-7), PIDController(kp, ki, kd, dt=dt), 0.3)
    assert poles.shape == (3,)
    np.testing.assert_allclose(np.sort_complex(poles), expect, atol=1e-5)  # J / K = 1e-7 s lag: ~2e-6


def test_stability_margin_is_the_pole_of_the_sampled_first_order_loop():
    # as in test_stability_boundary_of_sampled_proportional_loop: p = phi - (1 - phi) kp / c, so at
    # kp = (1 - d) kp_crit the largest magnitude is 1 - d (1 + phi), and just past kp_crit the loop is unstable
    c, dt = 0.09, 0.05
    phi = np.exp(-c * dt)
    kp_crit = c * (1 + phi) / (1 - phi)
    dyn = RotationDynamics(1e-7)
    for d in (0.25, 1e-3):
        assert check_stability(dyn, PIDController((1 - d) * kp_crit, dt=dt), 0.3) == pytest.approx(1 - d * (1 + phi), abs=2e-5)
    with pytest.raises(ConfigError, match="unstable closed loop"):
        check_stability(dyn, PIDController((1 + 1e-4) * kp_crit, dt=dt), 0.3)  # largest magnitude 1.0002


def test_derived_inertia_of_a_thin_foil_is_the_flat_plate_value():
    # a 1 mm thick foil of chord 0.192 m: rigid part negligible, added inertia of a flat plate of
    # half-chord a about its centre, pi rho a^4 / 8 per unit span (Newman, Marine Hydrodynamics, 4.13)
    from lateralline import load_scenario

    sc = load_scenario("joukowski", ["body.thickness_m=0.001"])
    assert sc.control.inertia_kg_m2 == pytest.approx(np.pi * 1000.0 * 0.096**4 / 8 * 0.10, rel=0.02)


# --------------------------------------------------------- the closed loop with stand-ins
class _Identity:
    """alpha = c[1], Q = c[0]."""

    def predict(self, c):
        c = np.asarray(c)
        return c[..., 1], c[..., 0]


class _NoNoise:
    def sample(self, pressures, rng):
        return np.asarray(pressures, dtype=float)


class _ScriptedFilter:
    """Stands in for GridBayesFilter: scripted MAP estimates, with a posterior mean deliberately 0.05 rad off."""

    def __init__(self, alphas):
        self.alphas = np.asarray(alphas, dtype=float)
        self.posterior_ = np.full(4, 0.25)
        self.reset()

    def reset(self):
        self.k, self.dts, self.z = 0, [], []

    def predict(self, dt, control=None):
        self.dts.append(dt)

    def posterior_points(self):
        from lateralline.estimation import PosteriorPoints

        return PosteriorPoints(self.nodes, self.posterior_)

    def update(self, z):
        self.z.append(np.array(z, dtype=float))
        a = self.alphas[self.k]
        self.k += 1
        from lateralline.estimation import FilterEstimate

        m = np.array([0.3, a])
        return FilterEstimate(map=m, map_node=m, mean=m + [0.0, 0.05], cov=np.eye(2), misfit=1.0, dof=3)


def test_closed_loop_feeds_the_mapped_map_estimate_to_the_pid():
    from types import SimpleNamespace

    from lateralline.bodies import circle
    from lateralline.estimation.parameters import ParameterPosterior
    from lateralline.scenario.sections import HealthSection
    from lateralline.sensors import SensorLayout
    from lateralline.studies.closed_loop import simulate_closed_loop

    body = circle(0.058)
    layout = SensorLayout.from_angles(body, [160.0, 170.0, 190.0, 200.0])
    j, q, dt, n = 0.02, 0.3, 0.05, 21
    kp, ki, kd, alpha_des = 0.8, 0.3, 0.01, 0.01
    script = 0.03 * np.cos(np.arange(n))  # the "estimates" [rad], unrelated to the true angle
    filt = _ScriptedFilter(script)
    filt.nodes = np.array([[0.3, -0.1], [0.3, 0.0], [0.3, 0.1], [0.3, 0.2]])
    edges = np.linspace(-0.3, 0.3, 13)
    params = ParameterPosterior(_Identity(), edges, np.linspace(0.2, 0.4, 5))
    # an offline model made of stand-ins: the loop may use only what the Estimator and the truth need
    model = SimpleNamespace(
        body=body, layout=layout, noise=_NoNoise(), mapping=_Identity(), circulation=0.0, n_modes=2, alpha_edges=edges,
        measurement=SimpleNamespace(observe=lambda p: np.array([p[i] - p[m] for i in range(4) for m in range(i + 1, 4)])),
        scenario=SimpleNamespace(name="stand-in", fluid=SimpleNamespace(density_kg_m3=1000.0), health=HealthSection(detect=False)),
        make_filter=lambda: filt, make_parameters=lambda f: params,
    )
    run = simulate_closed_loop(
        model, RotationDynamics(j), PIDController(kp, ki, kd, dt=dt),
        speed=q, alpha0=np.radians(5.0), alpha_desired=alpha_des, duration=1.0, rng=np.random.default_rng(0),
    )
    assert run.times.size == n and np.allclose(filt.dts, [dt] * (n - 1), rtol=1e-12)  # the filter predicts between samples only
    np.testing.assert_array_equal(run.alpha_est, script)  # the MAP, not the posterior mean
    # eq. 5.4 by hand on e_k = alpha_des - alpha_est_k, no derivative on the first sample
    e = alpha_des - script
    u = kp * e + ki * dt * np.cumsum(e) + kd * np.concatenate([[0.0], np.diff(e)]) / dt
    np.testing.assert_allclose(run.torque, u, rtol=1e-12, atol=1e-15)
    # the plant under zero-order hold (scipy): torque k held from t_k to t_k+1; alpha_true_k read before the step
    a = np.array([[0.0, -1.0], [q**2 / j, -1.0 / j]])
    b = np.array([[0.0], [-1.0 / j]])
    ad, bd, *_ = cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), dt, method="zoh")
    x = np.array([np.radians(5.0), 0.0])
    for k in range(n):
        assert run.alpha_true[k] == pytest.approx(x[0], abs=1e-9)
        assert run.omega[k] == pytest.approx(x[1], abs=1e-8)
        x = ad @ x + bd[:, 0] * run.torque[k]
    # the readings are those at the true angle: circle p = rho Q^2 (1 - 4 sin^2(theta - alpha)) / 2, pairs p_i - p_j, i < j
    for k in range(n):
        p = 500.0 * q**2 * (1.0 - 4.0 * np.sin(layout.theta - run.alpha_true[k]) ** 2)
        diffs = [p[i] - p[m] for i in range(4) for m in range(i + 1, 4)]
        np.testing.assert_allclose(filt.z[k], diffs, rtol=1e-9, atol=1e-9)


def test_settling_time_and_error_after_by_hand():
    from lateralline.studies.closed_loop import ClosedLoopRun

    t = np.arange(9) * 0.25  # exact binary fractions
    err_deg = np.array([5.0, -3.0, 2.0, -0.6, 0.4, 0.45, -0.2, 0.1, 0.05])
    z = np.zeros(9)
    run = ClosedLoopRun(
        times=t, alpha_true=0.1 + np.radians(err_deg), omega=z, alpha_est=z, speed_est=z, alpha_interval=np.zeros((9, 2)),
        alpha_edges=np.array([0.0, 1.0]), alpha_density=np.zeros((9, 1)), torque=z, coeff_map=np.zeros((9, 2)),
        update_seconds=z, alpha_desired=0.1, speed=0.3,
    )
    band = np.radians(0.5)
    assert run.settling_time(band) == 1.0  # last excursion -0.6 deg at t = 0.75 s
    assert run.settling_time(np.radians(10.0)) == 0.0
    assert run.settling_time(np.radians(0.01)) is None  # still outside at the last sample
    assert run.max_abs_error_after(1.25) == pytest.approx(np.radians(0.45), abs=1e-15)  # the sample at t_min counts
    assert run.max_abs_error_after(2.0) == pytest.approx(np.radians(0.05), abs=1e-15)
    assert run.max_abs_error_after(2.1) is None
