"""The viscous truth: the shipped CFD library, its frame, interpolation between cases checked by leaving cases out."""

import numpy as np
import pytest

from lateralline.errors import ConfigError
from lateralline.flow import (
    FieldGrid,
    TrueFlow,
    ViscousTruth,
    generate_library,
    leave_out_errors,
    parameter_grid,
    subset,
    wall_projection,
)
from lateralline.io import library_path, read_truth_library, save_snapshots
from lateralline.pod import POD
from lateralline.sensors import NoiseModel, PressureDifferences, QuadraticTaps, SensorLayout


@pytest.fixture(scope="module")
def lib():
    return read_truth_library(library_path("library:joukowski_viscous"))


@pytest.fixture(scope="module")
def reference(lib, foil):
    return TrueFlow(foil, lib.points(), foil.angles_from_coordinates(lib.probe_z))


def _cases(lib, speed):
    return list(np.flatnonzero(np.abs(lib.speed - speed) < 1e-9))


def test_shipped_library_is_our_foil_in_our_frame(lib, foil):
    # 55 cases, of which the non-converged are left out by name (19 converged: docs/data/cfd_joukowski_library.json)
    assert lib.n_snapshots == 19 and len(lib.attrs["dropped_cases"]) == 36 and "Q0.200_a+20.0" in lib.attrs["dropped_cases"]
    # the field grid is our default Joukowski grid, [-c, c] x [-c/2, c/2], 141 x 71, and NaN exactly inside our body
    assert lib.x[0] == pytest.approx(-0.192) and lib.y[-1] == pytest.approx(0.096) and lib.mask.shape == (71, 141)
    xx, yy = np.meshgrid(lib.x, lib.y)
    assert np.array_equal(lib.mask, ~foil.contains(xx + 1j * yy))
    # the wall points are our surface at the same circle-plane angles (0 = trailing edge z = 2a, counter-clockwise)
    assert np.max(np.abs(foil.surface_point(lib.probe_theta) - lib.probe_z)) < 1e-6
    assert lib.probe_z[0].real == pytest.approx(2 * foil.a, rel=1e-6)


def test_viscous_cp_at_zero_incidence_is_potential_flow_away_from_the_trailing_edge(lib, reference):
    # symmetric foil at alpha = 0: the wall C_p of the RANS solution and of the closed form agree within 0.06 from
    # 45 deg to 315 deg (the stagnation point C_p = 1 within 0.005), and differ near the trailing edge (viscous decambering)
    i = _cases(lib, 0.3)[2]
    assert lib.alpha[i] == 0.0
    dyn = 0.5 * 1000.0 * 0.3**2
    cp_visc = lib.probe_p[i] / dyn
    cp_pot = reference.sensor_pressure(0.3, 0.0, 1000.0) / dyn
    deg = np.degrees(lib.probe_theta)
    front = (deg >= 45) & (deg <= 315)
    assert np.max(np.abs(cp_visc - cp_pot)[front]) < 0.06
    assert cp_visc[180] == pytest.approx(1.0, abs=0.005)
    assert np.max(np.abs(cp_visc - cp_pot)[~front]) > 0.1


def test_truth_is_symmetric_and_exact_at_its_cases(lib, reference):
    truth = ViscousTruth(lib, reference=reference)
    i = _cases(lib, 0.35)[3]  # Q = 0.35, alpha = 4 deg
    q, a = lib.speed[i], lib.alpha[i]
    assert np.allclose(truth.wall_pressure(q, a, lib.probe_theta), lib.probe_p[i], atol=1e-9)
    # the foil is symmetric: (Q, -alpha) between nodes is the mirror image of (Q, alpha)
    th = np.radians([150.0, 170.0, 200.0])
    p_plus = truth.wall_pressure(0.33, np.radians(5.3), th)
    p_minus = truth.wall_pressure(0.33, np.radians(-5.3), 2 * np.pi - th)
    assert np.allclose(p_plus, p_minus, rtol=2e-3)


def test_speed_interpolation_against_held_out_cases(lib):
    # hold out every Q = 0.35 m/s case: C_p interpolated between 0.3 and 0.4 m/s (Reynolds number 5.8e4 to 7.7e4)
    # matches the held-out RANS wall C_p within 0.03 and its speed field within 0.5 % (Ē)
    rows = leave_out_errors(lib, [_cases(lib, 0.35)])
    assert len(rows) == 5 and all(r["skipped"] is None for r in rows)
    assert max(r["wall_cp_max"] for r in rows) < 0.03
    assert max(r["ebar"] for r in rows) < 0.5


def test_angle_interpolation_against_held_out_cases(lib, reference):
    # hold out alpha = 0 at Q = 0.3 (rebuilt from +-4 deg, an 8 deg gap): wall C_p RMS error 0.072 plain, 0.038 with
    # the potential-flow reference carrying the leading-edge suction peak; the reference never makes it worse
    i = _cases(lib, 0.3)[2]
    plain = leave_out_errors(lib, [[i]])[0]
    ref = leave_out_errors(lib, [[i]], reference=reference)[0]
    assert plain["wall_cp_rms"] == pytest.approx(0.072, abs=0.005)
    assert ref["wall_cp_rms"] < 0.6 * plain["wall_cp_rms"]
    # a case and its mirror held out together (the mirror would give it back): alpha = +-4 deg from 0 and +-8
    pair = [j for j in _cases(lib, 0.3) if abs(abs(np.degrees(lib.alpha[j])) - 4.0) < 1e-6]
    rows = leave_out_errors(lib, [pair], reference=reference)
    assert all(r["wall_cp_rms"] < 0.08 and r["ebar"] < 1.5 for r in rows)


def test_truth_refuses_what_it_does_not_cover(lib):
    truth = ViscousTruth(lib)
    with pytest.raises(ConfigError, match=r"outside the truth library's converged cases \[-8, 8\] deg"):
        truth.weights(0.3, np.radians(10.0))
    with pytest.raises(ConfigError, match=r"motion.speed_m_s = 0.45 m/s is outside the truth library"):
        truth.check_covers(0.45, 0.0, 0.0, "the motion")
    # between 0.25 (converged only to +-4 deg) and 0.3 m/s the common range is +-4 deg
    assert truth.coverage_error(0.27, np.radians(-4), np.radians(4)) is None
    assert "[-4, 4] deg" in truth.coverage_error(0.27, 0.0, np.radians(6))


def test_wall_projection_of_points_on_and_off_a_circle():
    th = np.radians(np.arange(0.0, 360.0, 1.0))
    wall = 0.05 * np.exp(1j * th)
    theta, dist = wall_projection(wall, th, [0.05 * np.exp(1j * np.radians(30.5)), 0.06 * np.exp(1j * np.radians(359.5))])
    assert np.degrees(theta) == pytest.approx([30.5, 359.5], abs=1e-3)
    # chord sagitta of a 1-degree polygon on a 5 cm circle: R (1 - cos 0.5 deg) = 1.9 um
    assert dist[0] == pytest.approx(0.05 * (1 - np.cos(np.radians(0.5))), rel=1e-3)
    assert dist[1] == pytest.approx(0.01, rel=1e-3)


def test_netcdf_library_gives_the_same_truth(lib, tmp_path):
    path = tmp_path / "lib.nc"
    save_snapshots(subset(lib, _cases(lib, 0.3)), path)
    back = read_truth_library(path)
    a, b = ViscousTruth(back), ViscousTruth(subset(lib, _cases(lib, 0.3)))
    th = np.radians([160.0, 200.0])
    assert np.allclose(a.wall_pressure(0.3, np.radians(3.0), th), b.wall_pressure(0.3, np.radians(3.0), th), rtol=1e-6)


def test_quadratic_taps_fitted_to_potential_flow_are_bernoulli(foil):
    # potential-flow wall pressure is exactly a quadratic form of the two components coefficients: the least-squares
    # forms reproduce the closed-form Bernoulli differences of the thesis' model
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, 21, 11)
    speed, alpha = parameter_grid()
    theta = np.radians([160.0, 170.0, 190.0, 200.0])
    snaps = generate_library(foil, grid, speed, alpha, theta)
    pod = POD("components").fit(snaps)
    layout = SensorLayout.from_angles(foil, [160.0, 170.0, 190.0, 200.0])
    noise = NoiseModel.absolute(4.5, 4)
    bern = PressureDifferences(pod, layout, 2, noise)
    p = TrueFlow(foil, np.zeros(0, complex), theta).sensor_pressure
    readings = np.array([p(q, a) for q, a in zip(speed, alpha)])
    taps = QuadraticTaps.fit(pod.coefficients_[:, :2], readings, 4.5)
    c = np.array([[30.0, 3.0], [20.0, -5.0]])
    assert np.allclose(taps.predict(c), bern.predict(c), atol=1e-6 * np.abs(bern.predict(c)).max())
    assert np.allclose(taps.jacobian(c[0]), bern.jacobian(c[0]), atol=1e-6 * np.abs(bern.jacobian(c[0])).max())
    with pytest.raises(ConfigError, match="no affine form"):
        taps.affine()


def test_naca0012_library_is_our_panel_body_in_our_frame():
    # the second shipped library: its wall lies on our NACA 0012 panel body (mid-chord at the origin, head at -c/2)
    # and its wall C_p at alpha = 0 is the panel method's potential flow within 0.08 over the front half
    from lateralline import load_scenario
    from lateralline.bodies import make_body

    lib = read_truth_library(library_path("library:naca0012_viscous"))
    body = make_body(load_scenario("naca0012").body)
    theta = body.angles_from_coordinates(lib.probe_z)
    assert lib.n_snapshots == 23
    i = int(np.flatnonzero((np.abs(lib.speed - 0.3) < 1e-9) & (lib.alpha == 0.0))[0])
    cp_pot = TrueFlow(body, np.zeros(0, complex), theta).sensor_pressure(0.3, 0.0, 1000.0) / (0.5 * 1000.0 * 0.09)
    cp_visc = lib.probe_p[i] / (0.5 * 1000.0 * 0.09)
    front = lib.probe_z.real < 0.0
    assert np.max(np.abs(cp_visc - cp_pot)[front]) < 0.08
    assert np.max(cp_visc) == pytest.approx(1.04, abs=0.01)  # the RANS stagnation C_p is 1.04 (4 % high: mesh, reference level)
