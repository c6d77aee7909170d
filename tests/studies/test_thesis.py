"""Comparisons with the thesis' published numbers (Dang 2018)."""

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.bodies import circle, joukowski_foil
from lateralline.studies import run_pod_study


def test_table_3_1_speed_formulation_on_a_wide_grid():
    """Table 3.1: 2.57 % with one speed mode, falling over four modes to 0.07 %.

    On a +-5 chord grid our one-mode error is 2.34 %, within 10 % of the
    thesis; the fall over four modes is steeper than the thesis' (README).
    """
    L = 0.192
    sc = load_scenario("joukowski", [f"field.x_min_m={-5 * L}", f"field.x_max_m={5 * L}", f"field.y_min_m={-5 * L}",
                                     f"field.y_max_m={5 * L}", "field.nx=101", "field.ny=101", "library.probe_step_deg=30"])
    st = run_pod_study(sc, "speed")
    e = st.ebar_mean[:4]
    assert e[0] == pytest.approx(2.57, rel=0.10)
    assert np.all(np.diff(e) < 0)
    assert e[0] / e[3] > 2.57 / 0.07  # at least the thesis' factor of 37
    comp = run_pod_study(sc, "components")
    assert comp.ebar_mean[1] < 1e-10  # two (u, v) modes are exact


def test_sensor_coordinates_from_polar_angles():
    """Sensors at 160/170/190/200 deg; the thesis' printed y-coordinates of the circle (0.99, 0.4991 cm) agree.

    (Its x-coordinates are offset by 0.5 cm from the surface, see shared/notes/physics.md.)
    """
    z = circle(0.058).surface_point(np.radians([160, 170, 190, 200]))
    np.testing.assert_allclose(np.abs(z), 0.029, rtol=1e-12)
    np.testing.assert_allclose(z.imag * 100, [0.99, 0.4991, -0.4991, -0.99], atol=0.006)
    zf = joukowski_foil().surface_point(np.radians([160, 170, 190, 200]))
    # upper pair above the chord line, mirror-symmetric lower pair, all on the front tenth of the chord
    np.testing.assert_allclose(zf[:2], np.conj(zf[::-1][:2]), atol=1e-15)
    assert np.all(zf.real < -0.098 + 0.1 * 0.192)
