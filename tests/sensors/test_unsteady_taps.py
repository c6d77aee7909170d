"""The unsteady measurement model (lateralline.sensors.unsteady) against independent references.

References: Wagner's indicial function computed here from Theodorsen's C(k) (Hankel functions) by its cosine
transform (not the two-state fit under test); the unsteady panel method on a held-out motion (neither its
frequency nor its amplitude in the training set); the quasi-steady measurement model itself for a robot that
does not turn.
"""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import hankel2

from lateralline.bodies import from_conformal, panel_body
from lateralline.errors import ConfigError
from lateralline.flow import Harmonic, RigidMotion, simulate_unsteady
from lateralline.flow.potential import gauge_pressure
from lateralline.sensors import NoiseModel, PressureDifferences, SensorLayout
from lateralline.sensors.unsteady import (
    UnsteadyPressureDifferences,
    UnsteadyTapModel,
    identify_tap_model,
    lag_step,
    wagner_jones,
)

RHO, Q, FS = 1000.0, 0.3, 20.0


def wagner_exact(s):
    """Phi(s) = 1 + (2/pi) int_0^inf G(k)/k cos(ks) dk, G = Im C(k) (Bisplinghoff, Ashley & Halfman 5-329)."""
    def c(k):
        h1, h0 = hankel2(1, k), hankel2(0, k)
        return h1 / (h1 + 1j * h0)
    f = lambda k: c(k).imag / k if k > 0 else 0.0  # noqa: E731
    head = quad(f, 0.0, 50.0, weight="cos", wvar=s, limit=400)[0]
    tail = quad(f, 50.0, np.inf, weight="cos", wvar=s, limit=400)[0]
    return 1.0 + 2.0 / np.pi * (head + tail)


@pytest.mark.parametrize("s", [1.0, 2.0, 5.0, 10.0, 20.0])
def test_lag_states_reproduce_wagner(s):
    """A step in the 3/4-chord angle: 1 - x_1 - x_2 is Wagner's function within the 2-state fit's ~1-2 %."""
    chord = 0.2
    dt_step = 1e-7  # the step itself
    x = lag_step(np.zeros(2), dt_step, 1.0, Q, chord)
    t = s * chord / (2 * Q)
    x = lag_step(x, t, 0.0, Q, chord)
    assert 1.0 - x.sum() == pytest.approx(wagner_jones(s), abs=1e-5)
    assert 1.0 - x.sum() == pytest.approx(wagner_exact(s), rel=0.02)
    assert 1.0 - lag_step(np.zeros(2), dt_step, 1.0, Q, chord).sum() == pytest.approx(0.5, abs=1e-4)  # Phi(0+) = 1/2


@pytest.fixture(scope="module")
def base(foil, foil_pod):
    layout = SensorLayout.from_angles(foil, (160.0, 170.0, 190.0, 200.0))
    return PressureDifferences(foil_pod, layout, 2, NoiseModel(np.full(4, 4.5)))


def test_zero_rate_is_the_quasi_steady_model_exactly(base):
    rng = np.random.default_rng(1)
    taps = UnsteadyTapModel(rng.normal(size=3), rng.normal(size=(4, 2)), 0.192, 0.048, Q, RHO)
    m = UnsteadyPressureDifferences(base, taps)
    p = rng.normal(scale=30.0, size=4)
    c = rng.normal(size=(5, 2))
    for _ in range(20):
        m.advance(0.05, 0.0)
        assert np.array_equal(m.observe(p), base.observe(p))
        assert m.alpha_shift_ == 0.0
    assert np.array_equal(m.predict(c), base.predict(c))
    assert np.array_equal(m.whitener(), base.whitener())
    m.advance(0.05, 0.3)  # a turning robot moves the readings
    assert not np.allclose(m.observe(p), base.observe(p))
    assert m.alpha_shift_ != 0.0


def test_bad_rate_is_one_line(base):
    m = UnsteadyPressureDifferences(base, UnsteadyTapModel(np.zeros(3), np.zeros((4, 2)), 0.192, 0.048, Q, RHO))
    for bad in (np.nan, "fast"):
        with pytest.raises(ConfigError, match="body rate") as err:
            m.advance(0.05, bad)
        assert "\n" not in str(err.value)


@pytest.fixture(scope="module")
def robot(foil):
    panels = panel_body(from_conformal(foil), n_panels=100)
    x = panels.nodes.real
    pivot = complex(x.min() + 0.5 * np.ptp(x), panels.nodes[int(np.argmin(x))].imag)
    theta = panels.angles_from_coordinates(SensorLayout.from_angles(foil, (160.0, 170.0, 190.0, 200.0)).z)
    return panels, pivot, theta


def test_predicted_pressure_against_the_panel_method_on_a_held_out_motion(robot):
    """Identified on +-3 deg at 0.5 Hz and +-7 deg at 0.15 Hz; tested on +-5 deg at 0.3 Hz (k = 0.6), 3 s."""
    panels, pivot, theta = robot
    taps = identify_tap_model(panels, theta, [(3.0, 0.5), (7.0, 0.15)], speed=Q, pivot=pivot, density=RHO, sample_rate=FS,
                              duration=3.0, steps_per_sample=2)
    amp, f, n = np.radians(5.0), 0.3, 60
    motion = RigidMotion(alpha=Harmonic(amplitude=amp, frequency=f), speed=Harmonic(mean=Q), pivot=pivot)
    keep = 2 * np.arange(1, n + 1)
    run = simulate_unsteady(panels, motion, 1 / (2 * FS), int(keep[-1]), start="steady", density=RHO, keep=keep)
    p = run.pressure_at(theta)[keep - 1]
    t = np.arange(n + 1) / FS
    alpha = amp * np.sin(2 * np.pi * f * t)
    omega, omega_dot, lag = taps.lag_history(np.concatenate([[0.0], np.diff(alpha) / (1 / FS)]), 1 / FS)
    basis = panels.surface_basis(theta)

    def qs(a):
        return gauge_pressure(np.abs(Q * (np.cos(a)[:, None] * basis[0] + np.sin(a)[:, None] * basis[1])), Q, RHO)

    model = qs(alpha + taps.angle_features(omega, lag) @ taps.shift) + taps.motion_features(omega, omega_dot) @ taps.gains.T
    err_model = np.sqrt(np.mean((model[1:] - p) ** 2))
    err_qs = np.sqrt(np.mean((qs(alpha)[1:] - p) ** 2))
    scale = 0.5 * RHO * Q * Q  # 45 Pa
    # measured: 4.2 Pa against the quasi-steady model's 17.1 Pa (two short training runs, 100 panels)
    assert err_model < 0.1 * scale  # below the thesis' 10 % sensor noise (4.5 Pa)
    assert err_model < 0.3 * err_qs  # the quasi-steady pressure misses about four times more
