"""The shipped viscous libraries (Joukowski robot, NACA 0012 of the same chord): one layout, and physics they must obey.

No OpenFOAM needed: the files were made by scripts/cfd_joukowski_library.py (--body joukowski / naca0012).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

DATA = Path(__file__).resolve().parents[2] / "src" / "lateralline" / "data"
FILES = {"joukowski": DATA / "joukowski_viscous_library.npz", "naca0012": DATA / "naca0012_viscous_library.npz"}
RHO, CHORD = 1000.0, 0.192


def _load(name):
    path = FILES[name]
    if not path.is_file():
        pytest.skip(f"{path.name} not shipped")
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}, path.stat().st_size


def test_both_libraries_share_one_layout():
    (a, size_a), (b, size_b) = _load("joukowski"), _load("naca0012")
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype.kind == b[k].dtype.kind and a[k].ndim == b[k].ndim, k
        assert a[k].dtype == b[k].dtype or k == "meta", k
    for k in ("speed", "alpha_deg", "x", "y"):
        np.testing.assert_array_equal(a[k], b[k])  # the same (Q, alpha) grid and field grid
    assert b["u"].shape == a["u"].shape and b["surface_p"].shape == a["surface_p"].shape
    assert max(size_a, size_b) < 4.0e6
    meta = json.loads(str(b["meta"]))
    assert "arc length" in meta["surface"] and meta["body"]["chord_m"] == CHORD


@pytest.mark.parametrize("name", sorted(FILES))
def test_symmetric_foil_at_zero_incidence(name):
    lib, _ = _load(name)
    zero = (lib["alpha_deg"] == 0) & ~lib["mirrored"] & lib["converged"]
    assert zero.sum() >= 3
    # no lift on a symmetric section at alpha = 0 (computed, not mirrored)
    assert np.all(np.abs(lib["cl"][zero]) < 0.01)
    # Bernoulli at the leading-edge stagnation point: Cp = 1 to the wall-cell discretisation
    q = 0.5 * RHO * lib["speed"][zero].astype(float) ** 2
    cp_max = np.nanmax(lib["surface_p"][zero], axis=1) / q
    assert np.all((cp_max > 0.95) & (cp_max < 1.1)), cp_max
    # the field far from the body (grid corners) is close to the free stream
    corner = np.hypot(lib["u"][zero][:, 0, 0], lib["v"][zero][:, 0, 0]) / lib["speed"][zero]
    assert np.all(np.abs(corner - 1.0) < 0.08), corner


@pytest.mark.parametrize("name", sorted(FILES))
def test_lift_below_the_inviscid_value(name):
    lib, _ = _load(name)
    four = (lib["alpha_deg"] == 4) & lib["converged"]
    assert four.any()
    # thin-aerofoil theory 2 pi alpha times the thickness correction (1 + 0.77 t/c) bounds the inviscid lift;
    # viscosity (boundary-layer displacement at Re ~ 5e4) takes 10-35 % of it
    tc = 0.198 if name == "joukowski" else 0.12
    inviscid = 2 * np.pi * np.radians(4.0) * (1 + 0.77 * tc)
    ratio = lib["cl"][four] / inviscid
    assert np.all((ratio > 0.6) & (ratio < 0.95)), ratio
    mir = (lib["alpha_deg"] == -4) & lib["converged"]
    np.testing.assert_allclose(np.sort(lib["cl"][mir]), np.sort(-lib["cl"][four]), atol=1e-6)


def test_naca_surface_points_on_the_naca_formula():
    lib, _ = _load("naca0012")
    x = lib["surface_x"].astype(float) / CHORD + 0.5  # mid-chord at the origin
    y = lib["surface_y"].astype(float) / CHORD
    yt = 5 * 0.12 * (0.2969 * np.sqrt(np.clip(x, 0, 1)) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    assert np.max(np.abs(np.abs(y) - yt)) < 2e-4  # the piecewise-linear outline between 801 formula points
    s = lib["surface_theta"].astype(float)
    assert s[0] == 0 and np.all(np.diff(s) > 0) and s[-1] < 2 * np.pi
    assert y[1] > 0 and x[0] == pytest.approx(1.0, abs=1e-6)  # from the trailing edge over the upper side first


@pytest.mark.parametrize("name", sorted(FILES))
def test_shipped_library_as_a_snapshot_file(name, tmp_path):
    from lateralline.cfd.library import shipped_library
    from lateralline.io.readers import read_snapshots
    from lateralline.io.snapshot_file import save_snapshots

    lib, _ = _load(name)
    s = shipped_library(name)
    assert s.u.shape[0] == int(lib["converged"].sum()) and s.is_structured
    save_snapshots(s, tmp_path / "lib.nc", dtype="float32")
    t = read_snapshots(tmp_path / "lib.nc")
    np.testing.assert_allclose(t.speed, lib["speed"][lib["converged"]], rtol=1e-6)
    np.testing.assert_allclose(t.probe_p, lib["surface_p"][lib["converged"]], rtol=1e-6)
    # the mask removes exactly the points inside the body (NaN there in every case)
    inside = np.all(np.isnan(lib["u"]), axis=0)
    assert np.array_equal(~t.mask, inside)
