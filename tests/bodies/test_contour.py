"""Contours: the coordinate-file formats, NACA 4-digit generation, checks and resampling.

References: the NACA 4-digit formulas (thickness 0.12 at x = 0.30 for 0012,
trailing-edge thickness 2 * 5 t * 0.0021 with the standard coefficient, camber
0.02 at x = 0.4 for 2412), a circle's radius, and each other (the same
airfoil written in the three formats reads back the same).
"""

import numpy as np
import pytest

from lateralline.bodies.contour import MAX_TE_GAP, load_contour, make_contour, naca4, read_contour
from lateralline.errors import GeometryError


def write_selig(path, contour, name="TEST FOIL"):
    lines = [name] + [f"  {p.real:.8f}  {p.imag:.8f}" for p in contour.points]
    path.write_text("\n".join(lines) + "\n")


def test_naca_thickness_and_trailing_edge():
    closed, opened = naca4("NACA0012"), naca4("naca 0012", closed_te=False)
    for c in (closed, opened):
        z = c.points
        upper = z[: z.size // 2 + 1]
        i = np.argmax(upper.imag)
        assert 2 * upper.imag[i] == pytest.approx(0.12, abs=2e-4) and upper.real[i] == pytest.approx(0.30, abs=0.01)
        assert c.trailing_edge and c.chord == pytest.approx(1.0) and c.area > 0
    assert closed.te_gap == 0.0
    assert opened.te_gap == pytest.approx(2 * 5 * 0.12 * 0.0021, rel=1e-6)  # 0.00252
    cambered = naca4("naca2412")
    # mean line = midpoint of upper and lower at the same chordwise station (x of the camber line)
    z = cambered.points
    up, lo = z[: z.size // 2 + 1][::-1], z[z.size // 2:]
    mid = 0.5 * (up + lo)
    k = np.argmax(mid.imag)
    assert mid.imag[k] == pytest.approx(0.02, abs=2e-4) and mid.real[k] == pytest.approx(0.4, abs=0.02)


@pytest.mark.parametrize("code, pattern", [("NACA00x2", "not a NACA 4-digit"), ("NACA0000", "zero thickness"), ("NACA2012", "no position")])
def test_naca_bad_codes(code, pattern):
    with pytest.raises(GeometryError, match=pattern):
        naca4(code)


def test_three_file_formats_agree(tmp_path):
    ref = naca4("NACA2412", closed_te=False, n_side=61)
    write_selig(tmp_path / "foil.dat", ref)
    z = ref.points
    half = z.size // 2
    upper, lower = z[: half + 1][::-1], z[half:]  # both from the leading edge to the trailing edge
    led = ["NACA 2412 Lednicer", f"{upper.size}. {lower.size}.", ""]
    led += [f"{p.real:.8f} {p.imag:.8f}" for p in upper] + [""] + [f"{p.real:.8f} {p.imag:.8f}" for p in lower]
    (tmp_path / "foil_led.dat").write_text("\n".join(led) + "\n")
    (tmp_path / "foil.csv").write_text("# comment line\nx,y\n" + "".join(f"{p.real:.8f},{p.imag:.8f}\n" for p in z))
    read = [read_contour(tmp_path / n) for n in ("foil.dat", "foil_led.dat", "foil.csv")]
    assert read[0].name == "TEST FOIL" and read[1].name == "NACA 2412 Lednicer" and read[2].name == "foil"
    for c in read:
        assert c.trailing_edge and c.te_gap == pytest.approx(ref.te_gap, rel=1e-6)
        np.testing.assert_allclose(c.points, ref.points, atol=1e-8)


def test_clockwise_is_reversed_and_start_moved_to_the_corner(tmp_path):
    ref = naca4("0012", n_side=41)
    z = ref.points[:-1][::-1]  # clockwise, no repeated point
    z = np.roll(z, 17)  # starting somewhere on the lower surface
    (tmp_path / "cw.csv").write_text("".join(f"{p.real},{p.imag}\n" for p in np.append(z, z[0])))
    c = read_contour(tmp_path / "cw.csv")
    assert "reversed a clockwise contour" in c.fixes
    assert c.trailing_edge and c.points[0] == pytest.approx(1.0 + 0j, abs=1e-12)
    np.testing.assert_allclose(c.points, ref.points, atol=1e-12)


def test_blunt_body_starts_at_its_tail():
    th = np.linspace(0, 2 * np.pi, 64, endpoint=False) + 1.0
    c = make_contour(2.0 * np.cos(th), np.sin(th))  # an ellipse, not closed explicitly
    assert not c.trailing_edge and c.te_gap == 0.0
    assert c.points[0].real == pytest.approx(c.points.real.max()) and c.points[0] == c.points[-1]
    assert "closed the contour from its last point back to its first" in c.fixes


@pytest.mark.parametrize(
    "x, y, pattern",
    [
        (np.cos(np.linspace(0, np.pi, 30)), np.sin(np.linspace(0, np.pi, 30)), "is open"),  # a half circle
        ([0, 2, 2, 0, 0], [0, 2, 0, 1, 0], "crosses itself"),  # a lopsided bow tie
        ([0, 1, 2, 0], [0, 0, 0, 0], "degenerate"),  # collinear
        ([0, 1, 0], [0, 0, 1], "at least 4 distinct points"),
        ([0, 1, np.nan, 0], [0, 0, 1, 0], "non-finite"),
    ],
)
def test_invalid_contours_are_rejected(x, y, pattern):
    with pytest.raises(GeometryError, match=pattern):
        make_contour(x, y, name="bad")


def test_file_errors(tmp_path):
    (tmp_path / "a.dat").write_text("name\n0 0\n1 0 3\n")
    with pytest.raises(GeometryError, match="line 3: expected two numbers"):
        read_contour(tmp_path / "a.dat")
    (tmp_path / "b.dat").write_text("name\n0 0\nhello world\n")
    with pytest.raises(GeometryError, match="line 3"):
        read_contour(tmp_path / "b.dat")
    with pytest.raises(GeometryError, match="neither a file"):
        load_contour(str(tmp_path / "missing.dat"))
    with pytest.raises(GeometryError, match="holds no coordinates"):
        (tmp_path / "c.dat").write_text("just a name\n")
        read_contour(tmp_path / "c.dat")


def test_gap_limit():
    # a wedge whose ends are MAX_TE_GAP * 1.5 apart is open, not a blunt trailing edge
    gap = 1.5 * MAX_TE_GAP
    x = np.array([1.0, 0.5, 0.0, 0.5, 1.0])
    y = np.array([gap / 2, 0.1, 0.0, -0.1, -gap / 2])
    with pytest.raises(GeometryError, match="trailing edge 7.5 % of its length thick"):
        make_contour(x, y)
    y_small = y * np.array([0.1, 1, 1, 1, 0.1])
    assert make_contour(x, y_small).trailing_edge


def test_resample_spacing_and_accuracy():
    circ = load_contour("circle")
    r = circ.resample(64)
    assert r.points.size == 65 and r.points[0] == r.points[-1]
    np.testing.assert_allclose(np.abs(r.points), 0.029, rtol=1e-9)
    steps = np.abs(np.diff(r.points))
    assert np.ptp(steps) < 1e-6 * steps.mean()  # uniform arc length on a blunt body
    foil = naca4("0012").resample(100)
    steps = np.abs(np.diff(foil.points))
    assert foil.points[0] == pytest.approx(1.0) and steps[0] < 0.05 * steps[25] and steps[49] < 0.05 * steps[25]  # cosine
    # nodes lie on the analytic NACA surface: |y| = yt(x)
    x = foil.points.real
    yt = 0.6 * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    np.testing.assert_allclose(np.abs(foil.points.imag), yt, atol=2e-6)
    with pytest.raises(GeometryError, match="at least 8 panels"):
        foil.resample(4)


def test_placed_and_normalized():
    c = load_contour("fish").placed(0.2)
    assert c.points.real.min() == pytest.approx(-0.1) and c.points.real.max() == pytest.approx(0.1)
    assert c.trailing_edge and c.points[0].real == pytest.approx(0.1)
    n = c.normalized()
    assert n.points.real.min() == pytest.approx(0.0) and n.chord == pytest.approx(1.0)
