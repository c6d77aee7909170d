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

from lateralline.control import PIDController, RotationDynamics, check_stability, closed_loop_poles, foil_inertia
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
    state, pid_state = np.array([np.radians(5.0), 0.0]), None
    x = np.array([np.radians(5.0), 0.0, 0.0, -np.radians(5.0)])  # e_{-1} = e_0: no derivative kick
    pid.reset()
    for _ in range(60):
        torque = pid.step(-state[0])
        state = dyn.advance(state, torque, q, dt)
        x = m @ x
        assert state[0] == pytest.approx(x[0], abs=1e-9)
    del pid_state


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
