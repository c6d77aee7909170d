"""Every POD method against a matrix whose SVD is known by construction, and against numpy's SVD.

The reference matrices are ``X = U diag(s) V^T`` with random orthonormal U, V
(numpy's QR of Gaussian matrices) and chosen singular values: a decaying
"low-rank" part plus a flat noise floor, so the exact singular values and
vectors are known before any decomposition runs.  Subspaces are compared by
their largest principal angle (scipy.linalg.subspace_angles), which does not
depend on signs or on rotations inside degenerate subspaces.
"""

import h5py
import numpy as np
import pytest
from scipy.linalg import subspace_angles

from lateralline.bodies import joukowski_foil
from lateralline.errors import ConfigError
from lateralline.flow import FieldGrid, generate_library, parameter_grid
from lateralline.offline import build_grid, load_scenario
from lateralline.pod import POD, decompose
from lateralline.pod.decompose import EXACT_LIMIT, choose_method
from lateralline.pod.incremental import IncrementalSVD, incremental_svd
from lateralline.scenario import BUILTIN

K = 10  # leading modes checked


def known_matrix(d, m, seed, floor=1e-3):
    """``U diag(s) V^T`` with s = 10 * 0.6^k for the first K, then a flat ``floor`` (the noise)."""
    rng = np.random.default_rng(seed)
    u, _ = np.linalg.qr(rng.standard_normal((d, m)))
    v, _ = np.linalg.qr(rng.standard_normal((m, m)))
    s = np.full(m, floor)
    s[:K] = 10.0 * 0.6 ** np.arange(K)
    return (u * s) @ v.T, u, s, v


@pytest.fixture(scope="module")
def tall():
    return known_matrix(3000, 120, 1)


def max_angle(a, b):
    return float(np.max(subspace_angles(a, b)))


def check(dec, u, s, v, s_rtol, angle):
    np.testing.assert_allclose(dec.singular_values[:K], s[:K], rtol=s_rtol)
    assert max_angle(dec.modes[:, :K], u[:, :K]) < angle
    assert max_angle(dec.right[:, :K], v[:, :K]) < angle
    np.testing.assert_allclose(dec.modes.T @ dec.modes, np.eye(dec.modes.shape[1]), atol=1e-10)
    np.testing.assert_allclose(dec.total_energy, np.sum(s**2), rtol=1e-12 if dec.method != "snapshots" else 1e-6)


def test_exact_svd_and_snapshots(tall):
    x, u, s, v = tall
    check(decompose(x, "svd"), u, s, v, 1e-12, 1e-10)
    # the Gram matrix squares the condition number: the floor (1e-4 of s_1) is resolved, to ~eps s_1^2 / s_k^2
    check(decompose(x, "snapshots"), u, s, v, 1e-10, 1e-7)
    np.testing.assert_allclose(decompose(x, "snapshots").singular_values, s, rtol=1e-6)


@pytest.mark.parametrize("shape", [(3000, 120), (120, 3000)])
def test_randomized_against_known_svd(shape):
    d, m = shape
    x, u, s, v = known_matrix(max(d, m), min(d, m), 2)
    if d < m:  # the wide case is the transpose: left and right swap
        x, u, v = x.T, v, u
    # Halko et al. (2011) thm 9.2: with q power iterations the range error is about
    # (s_{l+1} / s_k)^(2q+1) s_k; here s_{l+1} = 1e-3 and s_10 = 0.1: one iteration leaves ~1e-6 s_10
    dec = decompose(x, "randomized", rank=K, oversample=10, power_iterations=1, seed=0)
    assert dec.method == "randomized" and dec.singular_values.size == K
    check(dec, u, s, v, 1e-9, 1e-5)
    # without power iterations the error is ~ s_{l+1} / s_k = 1e-2 on the trailing mode, still small on the leading one
    raw = decompose(x, "randomized", rank=K, oversample=10, power_iterations=0, seed=0)
    assert abs(raw.singular_values[0] / s[0] - 1) < 1e-6
    assert max_angle(raw.modes[:, :K], u[:, :K]) < 0.1
    assert max_angle(raw.modes[:, :K], u[:, :K]) > max_angle(dec.modes[:, :K], u[:, :K])  # the iteration helps


def test_randomized_is_seeded_and_needs_a_rank(tall):
    x = tall[0]
    a = decompose(x, "randomized", rank=4, seed=3)
    b = decompose(x, "randomized", rank=4, seed=3)
    np.testing.assert_array_equal(a.modes, b.modes)
    with pytest.raises(ConfigError, match="rank"):
        decompose(x, "randomized")
    for bad in (0, -2, 2.5, True):
        with pytest.raises(ConfigError):
            decompose(x, "randomized", rank=bad)
    with pytest.raises(ConfigError, match="unknown POD method"):
        decompose(x, "qr")


def test_incremental_exact_when_every_direction_is_kept(tall):
    x, u, s, v = tall
    dec = incremental_svd(x, rank=None, chunk=17)  # 120 snapshots in chunks of 17: 8 updates, the last partial
    # nothing is truncated, so the result is the exact thin SVD (to rounding accumulated over the updates)
    check(dec, u, s, v, 1e-11, 1e-9)
    np.testing.assert_allclose(dec.singular_values, s, rtol=1e-8)


def test_incremental_truncated_is_accurate_to_the_discarded_values(tall):
    x, u, s, v = tall
    dec = incremental_svd(x, rank=K, chunk=20, buffer=10)
    assert dec.singular_values.size == K
    # each update discards directions of singular value ~1e-3 (the floor); Brand's truncation error on
    # s_k is of order floor^2 / s_k (second order), on the subspace of order floor / s_k
    check(dec, u, s, v, 1e-4, 2e-2)


def test_incremental_streams_chunks_from_a_file(tmp_path, tall):
    x, u, s, v = tall
    path = tmp_path / "snapshots.h5"
    with h5py.File(path, "w") as f:
        f.create_dataset("x", data=x, chunks=(x.shape[0], 10))  # stored by chunks of 10 snapshots
    with h5py.File(path, "r") as f:
        dec = decompose(f["x"], "incremental", chunk=30)  # reads 30 snapshots at a time, never the whole matrix
    check(dec, u, s, v, 1e-11, 1e-9)
    # the same data arriving one snapshot block at a time (partial_fit), as from a running simulation
    inc = IncrementalSVD()
    for j in range(0, x.shape[1], 25):
        inc.partial_fit(x[:, j:j + 25])
    np.testing.assert_allclose(inc.result().singular_values, dec.singular_values, rtol=1e-10)
    with pytest.raises(ConfigError):
        inc.partial_fit(np.ones((5, 2)))
    with pytest.raises(ConfigError):
        IncrementalSVD().result()
    with pytest.raises(ConfigError):
        incremental_svd(x, chunk=0)


def test_exact_rank_data_gives_exact_rank():
    rng = np.random.default_rng(4)
    x = rng.standard_normal((500, 3)) @ rng.standard_normal((3, 60))  # rank 3 exactly
    ref = np.linalg.svd(x, compute_uv=False)[:3]
    for method, kw in (("svd", {}), ("randomized", {"rank": 8}), ("incremental", {"chunk": 7})):
        dec = decompose(x, method, **kw)
        assert dec.singular_values.size == 3, method
        np.testing.assert_allclose(dec.singular_values, ref, rtol=1e-10)


# --------------------------------------------------------------- "auto" and the POD class
def test_auto_picks_the_exact_svd_for_every_builtin_scenario():
    for name in BUILTIN:
        sc = load_scenario(name)
        g = build_grid(sc)
        lib = sc.library
        m = len(np.arange(lib.speed_min_m_s, lib.speed_max_m_s + 1e-9, lib.speed_step_m_s)) * len(
            np.arange(lib.alpha_min_deg, lib.alpha_max_deg + 1e-9, lib.alpha_step_deg))
        d = 2 * g.nx * g.ny  # components: at most two entries per grid point
        assert sc.pod.method == "auto"
        assert d * m <= EXACT_LIMIT and choose_method((d, m), max(sc.pod.n_modes, sc.pod.max_modes_report)) == "svd", name


def test_auto_rule():
    assert choose_method((10**6, 231), rank=10) == "randomized"
    assert choose_method((10**6, 231)) == "snapshots"
    assert choose_method((231, 10**6)) == "snapshots"
    assert choose_method((10**4, 10**4), rank=None) == "svd"
    assert choose_method((10**6, 231), rank=120) == "snapshots"  # not "a few" modes of 231
    assert choose_method((100, 100), lazy=True) == "dask"


@pytest.fixture(scope="module")
def lib():
    grid = FieldGrid(-0.192, 0.192, -0.096, 0.096, 31, 17)
    speed, alpha = parameter_grid()
    return generate_library(joukowski_foil(), grid, speed, alpha, np.radians(np.arange(0.0, 360.0, 5.0)))


@pytest.mark.parametrize("formulation", ["components", "speed"])
def test_auto_pod_is_bitwise_todays_svd(lib, formulation):
    auto, svd = POD(formulation).fit(lib), POD(formulation, method="svd").fit(lib)
    assert auto.method == "auto" and auto.method_ == "svd"
    for name in ("modes_", "singular_values_", "coefficients_", "energy_fraction_", "probe_modes_"):
        np.testing.assert_array_equal(getattr(auto, name), getattr(svd, name))
    # numpy's SVD of the matrix assembled here
    x = np.hstack([lib.u, lib.v]) if formulation == "components" else np.hypot(lib.u, lib.v)
    s = np.linalg.svd(x, compute_uv=False)
    np.testing.assert_allclose(svd.singular_values_, s[: svd.n_available], rtol=1e-12, atol=1e-14 * s[0])


def test_randomized_pod_energy_counts_the_modes_left_out(lib):
    ref = POD("speed", method="svd").fit(lib)
    pod = POD("speed", method="randomized", rank=4).fit(lib)
    assert pod.n_available == 4
    np.testing.assert_allclose(pod.singular_values_, ref.singular_values_[:4], rtol=1e-8)
    # energy fractions against the whole library's energy, not the four modes' own
    np.testing.assert_allclose(pod.energy_fraction_, ref.energy_fraction_[:4], rtol=1e-8)
    assert np.sum(pod.energy_fraction_) < 1.0
    np.testing.assert_allclose(np.abs(np.sum(pod.modes_ * ref.modes_[:, :4], axis=0)), 1.0, atol=1e-8)
    with pytest.raises(ConfigError):
        POD("speed", method="eig")
