"""The unsteady panel method against closed forms.

Independent references, written out here: Wagner's indicial lift function
computed from Theodorsen's C(k) (Hankel functions) by its cosine transform,
Theodorsen's lift for a foil pitching about a pivot (added-mass terms
included), the steady panel method (its own equations, factorised separately),
the complex potential of a translating circle, Kelvin's theorem as a line
integral of the velocity around everything.
"""

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.special import hankel2

from lateralline.bodies.panel import panel_body
from lateralline.errors import ConfigError, GeometryError
from lateralline.flow import Harmonic, RigidMotion, simulate_unsteady
from lateralline.flow.unsteady_kernels import blob_velocity, patch_velocity, sheet_velocity

AMP = np.radians(1.0)


def theodorsen(k):
    h1, h0 = hankel2(1, k), hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def wagner(s):
    """Phi(s) = 1 + (2/pi) int_0^inf G(k)/k cos(ks) dk, G = Im C(k) (Bisplinghoff, Ashley & Halfman 5-329)."""
    f = lambda k: theodorsen(k).imag / k if k > 0 else 0.0  # noqa: E731
    if s == 0.0:  # the Fourier-weighted rules need a non-zero frequency
        head, tail = quad(f, 0.0, 50.0, limit=400)[0], quad(f, 50.0, np.inf, limit=400)[0]
    else:
        head = quad(f, 0.0, 50.0, weight="cos", wvar=s, limit=400)[0]
        tail = quad(f, 50.0, np.inf, weight="cos", wvar=s, limit=400)[0]
    return 1.0 + 2.0 / np.pi * (head + tail)


def wagner_sine(s):
    """The same function from its sine transform, Phi(s) = (2/pi) int_0^inf F(k)/k sin(ks) dk."""
    f = lambda k: theodorsen(k).real / k if k > 0 else 0.0  # noqa: E731
    head = quad(f, 0.0, 50.0, weight="sin", wvar=s, limit=400)[0]
    tail = quad(f, 50.0, np.inf, weight="sin", wvar=s, limit=400)[0]
    return 2.0 / np.pi * (head + tail)


def theodorsen_pitch(k, a):
    """C_L / (2 pi alpha) for alpha = alpha0 exp(i omega t) about the pivot a semichords aft of mid-chord."""
    return (np.pi * (1j * k + a * k * k) + 2.0 * np.pi * theodorsen(k) * (1.0 + 1j * k * (0.5 - a))) / (2.0 * np.pi)


@pytest.fixture(scope="module")
def thin():
    return panel_body("naca0001", n_panels=160, chord=1.0)


@pytest.fixture(scope="module")
def wagner_run(thin):
    motion = RigidMotion(alpha=Harmonic(mean=AMP), speed=Harmonic(mean=1.0))
    run = simulate_unsteady(thin, motion, 0.025, 200, start="rest", density=1.0)
    return run, thin.solve(AMP).cl_pressure


def test_wagner_reference_is_consistent():
    assert wagner(0.0) == pytest.approx(0.5, abs=1e-8)
    for s in (1.0, 5.0):
        assert wagner(s) == pytest.approx(wagner_sine(s), abs=1e-7)
    # Jones' exponential fit is within about 1 % of the exact function
    assert wagner(2.0) == pytest.approx(1.0 - 0.165 * np.exp(-0.091) - 0.335 * np.exp(-0.6), rel=0.01)


@pytest.mark.parametrize("s", [1.0, 2.0, 5.0, 10.0])
def test_wagner_indicial_lift(wagner_run, s):
    run, cl_steady = wagner_run
    semichords = 2.0 * run.times  # U = 1 m/s, c = 1 m
    i = int(np.argmin(np.abs(semichords - s)))
    assert semichords[i] == pytest.approx(s)
    assert run.cl[i] / cl_steady == pytest.approx(wagner(s), rel=0.03)


def test_wagner_starts_at_one_half_and_rises(wagner_run):
    run, cl_steady = wagner_run
    ratio = run.cl / cl_steady
    s = 2.0 * run.times
    early = (s >= 0.2) & (s <= 0.6)  # after the impulsive added-mass steps
    start = np.polyval(np.polyfit(s[early], ratio[early], 1), 0.0)
    assert start == pytest.approx(0.5, abs=0.02)
    late = ratio[s >= 0.2]
    assert np.all(np.diff(late) > 0) and late[-1] < 1.0


def test_wagner_approaches_steady_lift(thin):
    motion = RigidMotion(alpha=Harmonic(mean=AMP), speed=Harmonic(mean=1.0))
    run = simulate_unsteady(thin, motion, 0.1, 300, start="rest", density=1.0, far_wake=10.0)
    ratio = run.cl[-1] / thin.solve(AMP).cl_pressure
    assert ratio == pytest.approx(wagner(60.0), rel=0.01)
    assert 0.97 < ratio < 1.0


def _pitch_response(body, k, pivot_a, steps_per_period=50, semichords=60.0):
    """Complex C_L / (lift slope alpha0) over the last period of a pitch about a semichords aft of mid-chord."""
    f = k / np.pi  # k = pi f c / U with c = 1 m, U = 1 m/s
    periods = int(np.ceil(semichords * k / (2.0 * np.pi))) + 1
    motion = RigidMotion(alpha=Harmonic(amplitude=AMP, frequency=f), speed=Harmonic(mean=1.0), pivot=0.5 * pivot_a + 0j)
    run = simulate_unsteady(body, motion, 1.0 / (f * steps_per_period), periods * steps_per_period,
                            start="steady", density=1.0, far_wake=8.0)
    t, cl = run.times[-steps_per_period:], run.cl[-steps_per_period:]
    om = 2.0 * np.pi * f
    _, c, s = np.linalg.lstsq(np.stack([np.ones_like(t), np.cos(om * t), np.sin(om * t)], 1), cl, rcond=None)[0]
    slope = body.solve(AMP).cl_pressure / AMP
    return (s + 1j * c) / (slope * AMP)


@pytest.fixture(scope="module")
def thin120():
    return panel_body("naca0001", n_panels=120, chord=1.0)


@pytest.mark.parametrize("k", [0.1, 0.2, 0.4, 0.8])
def test_theodorsen_pitch_about_mid_chord(thin120, k):
    h, ref = _pitch_response(thin120, k, 0.0), theodorsen_pitch(k, 0.0)
    assert abs(h) == pytest.approx(abs(ref), rel=0.03)
    assert np.degrees(np.angle(h / ref)) == pytest.approx(0.0, abs=2.0)


def test_theodorsen_pitch_about_quarter_chord(thin120):
    h, ref = _pitch_response(thin120, 0.4, -0.5), theodorsen_pitch(0.4, -0.5)
    assert abs(h) == pytest.approx(abs(ref), rel=0.03)
    assert np.degrees(np.angle(h / ref)) == pytest.approx(0.0, abs=2.0)


class Ramp:
    """A signal rising at a constant rate (any object with value and rate is a Signal)."""

    def __init__(self, slope):
        self.slope = slope

    def value(self, t):
        return self.slope * np.asarray(t, dtype=float)

    def rate(self, t):
        return self.slope + 0.0 * np.asarray(t, dtype=float)


@pytest.mark.parametrize("contour", ["naca0003", "joukowski"])
def test_steady_limit_equals_the_steady_panel_method(contour):
    body = panel_body(contour, n_panels=140, chord=0.2)
    alpha, speed = np.radians(4.0), 0.3
    motion = RigidMotion(alpha=Harmonic(mean=alpha), speed=Harmonic(mean=speed), pivot=0.03 + 0.01j)
    run = simulate_unsteady(body, motion, 0.02, 30, start="steady")
    assert np.max(np.abs(run.cp - body.solve(alpha).cp)) < 1e-6
    # climbing at a constant rate: the steady flow at the effective angle and speed
    climb = 0.05
    motion = RigidMotion(alpha=Harmonic(mean=alpha), speed=Harmonic(mean=speed), heave=Ramp(climb))
    run = simulate_unsteady(body, motion, 0.02, 30, start="steady")
    q2 = speed ** 2 + climb ** 2
    expected = 0.5 * run.density * q2 * body.solve(alpha - np.arctan2(climb, speed)).cp
    assert np.max(np.abs(run.pressure - expected)) / (0.5 * run.density * q2) < 1e-6


def test_kelvin_total_circulation_is_conserved():
    body = panel_body("naca0012", n_panels=120, chord=1.0)
    motion = RigidMotion(alpha=Harmonic(amplitude=np.radians(5.0), frequency=0.4), speed=Harmonic(mean=1.0, amplitude=0.2, frequency=0.3),
                         heave=Harmonic(amplitude=0.05, frequency=0.5), pivot=-0.25 + 0j)
    run = simulate_unsteady(body, motion, 0.025, 60, start="rest", density=1.0)
    assert np.max(np.abs(run.circulation + run.wake_circulation)) < 1e-10
    assert np.max(np.abs(run.circulation)) > 0.05  # not trivially zero
    # independently: the circulation of the velocity field on a circle around the body and the whole wake
    z = 0.75 + 3.0 * np.exp(2j * np.pi * np.arange(4096) / 4096)
    assert np.max(np.abs(run.wake - 0.75)) < 2.5
    omega = -motion.alpha.rate(run.times[-1])
    w = sheet_velocity(z, body.nodes, run.surface_speed[-1]) + 2.0 * omega * patch_velocity(z, body.nodes)
    w = w + blob_velocity(z, run.wake, -run.wake_gamma)
    dz = 2j * np.pi * (z - 0.75) / z.size
    assert abs(np.sum(w * dz).real) < 1e-10


def _circle_pressure(run, motion, radius):
    """p - p_inf of a translating circle, F = -U R^2 / (z - z_c), at the body's nodes at every time."""
    def second(h, t):
        om = 2.0 * np.pi * h.frequency
        return -h.amplitude * om * om * np.sin(om * t + h.phase)

    out = []
    for t in run.times:
        al, rate, acc = motion.alpha.value(t), motion.alpha.rate(t), second(motion.alpha, t)
        turn = np.exp(-1j * al)
        u = -motion.speed.value(t) + 1j * motion.heave.rate(t) + 1j * rate * motion.pivot * turn
        du = -motion.speed.rate(t) + 1j * second(motion.heave, t) + (1j * acc + rate * rate) * motion.pivot * turn
        zr = run.nodes * turn  # inertial offsets from the centre
        dphi = (-du * radius ** 2 / zr - u * u * radius ** 2 / zr ** 2).real
        out.append(-run.density * (dphi + 0.5 * np.abs(u * radius ** 2 / zr ** 2) ** 2))
    return np.array(out)


def test_circle_in_pitch_about_an_outside_pivot_surge_and_heave():
    body = panel_body("circle", n_panels=200, chord=1.0)
    motion = RigidMotion(alpha=Harmonic(mean=0.1, amplitude=0.3, frequency=0.5), speed=Harmonic(mean=1.0, amplitude=0.3, frequency=0.35, phase=0.4),
                         heave=Harmonic(amplitude=0.2, frequency=0.65, phase=1.0), pivot=0.8 + 0.3j)
    run = simulate_unsteady(body, motion, 0.005, 400, start="steady", density=1.0)
    p = _circle_pressure(run, motion, 0.5)
    assert np.max(np.abs(p)) > 2.0  # the unsteady terms matter here
    assert np.max(np.abs(run.pressure[5:] - p[5:])) < 5e-3
    assert np.max(np.abs(run.circulation)) < 1e-10  # a blunt body keeps its circulation
    assert np.max(np.abs(run.lift)) > 0.5


def test_result_api_and_bad_input(thin):
    run = simulate_unsteady(thin, RigidMotion(alpha=Harmonic(mean=AMP)), 0.05, 4)
    assert run.pressure_at(run.theta[[3, 40]]) == pytest.approx(run.pressure[:, [3, 40]])
    assert run.times.shape == (4,) and run.wake.shape == run.wake_gamma.shape == (4,)
    assert run.seconds_per_step > 0
    with pytest.raises(ConfigError, match="dt"):
        simulate_unsteady(thin, RigidMotion(), -1.0, 3)
    with pytest.raises(ConfigError, match="start"):
        simulate_unsteady(thin, RigidMotion(), 0.1, 3, start="moving")
    gap = panel_body("naca0012", n_panels=80)
    from lateralline.bodies.contour import naca4
    open_te = panel_body(naca4("0012", closed_te=False), n_panels=80)
    assert gap.kutta and open_te.nodes[0] != open_te.nodes[-1]
    with pytest.raises(GeometryError, match="gap"):
        simulate_unsteady(open_te, RigidMotion(), 0.1, 3)


def test_pressure_lift_equals_the_vortex_impulse_rate_on_a_thick_foil():
    """F = i rho d/dt (sum Gamma z) + rho A d2 z_centroid/dt2: the force from the vorticity's impulse (all of it, body
    sheet, filling vorticity, wake) and the fluid filling the body, against the integrated unsteady Bernoulli pressure."""
    body = panel_body("naca0012", n_panels=120, chord=1.0)
    k, spp = 0.4, 60
    f = k / np.pi
    dt, n = 1.0 / (f * spp), 3 * spp
    motion = RigidMotion(alpha=Harmonic(amplitude=np.radians(2.0), frequency=f), speed=Harmonic(mean=1.0, amplitude=0.1, frequency=0.5 * f),
                         heave=Harmonic(amplitude=0.02, frequency=f, phase=0.5), pivot=-0.2 + 0j)
    run = simulate_unsteady(body, motion, dt, n, start="rest", density=1.0, keep=range(1, n + 1))
    z = body.nodes
    lengths = np.abs(np.diff(z))
    area = 0.5 * np.sum((np.conj(z[:-1]) * z[1:]).imag)
    centroid = np.sum((z[:-1] + z[1:]) * (np.conj(z[:-1]) * z[1:]).imag) / (6.0 * area)
    first = []
    for s in run.states:
        gm = 0.5 * (s.g[:-1] + s.g[1:]) * lengths  # sheet: midpoint rule per panel, then the filling vorticity 2 omega
        gz = np.sum(gm * s.to_inertial(0.5 * (z[:-1] + z[1:]))) + 2.0 * s.omega * area * s.to_inertial(centroid)
        ell = abs(s.te_panel[1] - s.te_panel[0])
        gz += s.te_strength * ell * s.to_inertial(s.te_panel.mean()) + np.sum(s.wake_gamma * s.to_inertial(s.wake))
        first.append((gz, s.to_inertial(centroid)))
    gz, zc = np.array(first).T
    lift = (1j * np.gradient(gz, dt) + area * np.gradient(np.gradient(zc, dt), dt)).imag
    last = slice(2 * spp, 3 * spp)
    t, om = run.times[last], 2.0 * np.pi * f
    basis = np.stack([np.ones_like(t), np.cos(om * t), np.sin(om * t)], 1)
    fit = lambda y: np.linalg.lstsq(basis, y[last], rcond=None)[0]  # noqa: E731
    a, b = fit(run.lift), fit(lift)
    assert abs(complex(b[2], b[1])) == pytest.approx(abs(complex(a[2], a[1])), rel=0.01)
    assert np.degrees(np.angle(complex(b[2], b[1]) / complex(a[2], a[1]))) == pytest.approx(0.0, abs=1.0)
    assert np.sqrt(np.mean((run.lift[last] - lift[last]) ** 2)) < 0.03 * np.max(np.abs(run.lift[last]))


def test_progress_is_reported_every_step(thin):
    seen = []
    simulate_unsteady(thin, RigidMotion(), 0.05, 5, progress=lambda k, n: seen.append((k, n)))
    assert seen == [(k, 5) for k in range(1, 6)]
