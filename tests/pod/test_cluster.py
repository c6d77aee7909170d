"""The dask POD on a two-worker local cluster equals the in-memory one (modes up to sign, singular values).

References: numpy's SVD of the same matrix, and matrices whose SVD is known by
construction (tests/pod/test_decompose.py).  The stores are written by
xarray (zarr) and by :func:`lateralline.io.save_snapshot_bands` (netCDF),
and read lazily: the velocities reach the workers chunk by chunk.
"""

import numpy as np
import pytest

from lateralline.bodies import joukowski_foil
from lateralline.flow import FieldGrid, generate_library, parameter_grid
from lateralline.io import load_snapshots, open_snapshots_lazy, save_snapshot_bands, snapshots_dataset
from lateralline.pod import POD, decompose
from lateralline.pod.cluster import dask_svd

from .test_decompose import K, check, known_matrix

pytestmark = pytest.mark.requires("dask")


@pytest.fixture(scope="module")
def cluster():
    import distributed

    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as c:
        yield c


@pytest.fixture(scope="module")
def client(cluster):
    import distributed

    with distributed.Client(cluster) as cl:
        yield cl


GRID = FieldGrid(-0.192, 0.192, -0.096, 0.096, 41, 22)


@pytest.fixture(scope="module")
def lib():
    speed, alpha = parameter_grid()
    return generate_library(joukowski_foil(), GRID, speed, alpha, np.radians(np.arange(0.0, 360.0, 5.0)))


def test_dask_tsqr_against_known_svd(client):
    x, u, s, v = known_matrix(3000, 120, 5)
    dec = dask_svd(x, chunk=500, scheduler=client)  # 6 chunks of 500 points
    assert dec.method == "dask"
    check(dec, u, s, v, 1e-12, 1e-9)
    np.testing.assert_allclose(dec.singular_values, s, rtol=1e-9)  # every value, the floor included: TSQR, no Gram matrix


def test_dask_tsqr_forms_only_the_modes_asked_for(client):
    x, u, s, v = known_matrix(3000, 120, 7)
    dec = decompose(x, "dask", rank=K, chunk=700, scheduler=client)  # 4 full chunks and a short one
    assert dec.modes.shape == (3000, K)
    check(dec, u, s, v, 1e-12, 1e-9)


def test_dask_compressed_for_a_few_modes(client):
    x, u, s, v = known_matrix(3000, 120, 6)
    dec = dask_svd(x, rank=K, power_iterations=2, chunk=500, scheduler=client, algorithm="compressed")
    assert dec.singular_values.size == K
    # dask's svd_compressed is the range finder with 2 power iterations: (1e-3 / 0.1)^5 ~ 1e-10 of s_10
    check(dec, u, s, v, 1e-9, 1e-6)


@pytest.mark.parametrize("formulation", ["components", "speed"])
def test_dask_pod_of_a_zarr_store_equals_in_memory(tmp_path, cluster, lib, formulation):
    path = tmp_path / "lib.zarr"
    snapshots_dataset(lib).to_zarr(path, consolidated=False, zarr_format=2)
    lazy = open_snapshots_lazy(path, chunk_points=300)  # about 3 chunks of points
    assert type(lazy.u).__module__.startswith("dask")
    ref = POD(formulation, method="svd").fit(lib)
    pod = POD(formulation, scheduler=cluster.scheduler_address).fit(lazy)  # "auto" on a dask array: the cluster
    assert pod.method_ == "dask"
    k = min(6, ref.n_available)
    np.testing.assert_allclose(pod.singular_values_[:k], ref.singular_values_[:k], rtol=1e-11)
    # modes up to sign (the sign convention's largest coefficient can be a tie between the mirrored +-alpha snapshots)
    sign = np.sign(np.sum(pod.modes_[:, :k] * ref.modes_[:, :k], axis=0))
    np.testing.assert_allclose(pod.modes_[:, :k] * sign, ref.modes_[:, :k], atol=1e-9 * np.abs(ref.modes_[:, :k]).max())
    np.testing.assert_allclose(pod.energy_fraction_[:k], ref.energy_fraction_[:k], rtol=1e-10)
    np.testing.assert_allclose(pod.probe_modes_[:, :k] * sign, ref.probe_modes_[:, :k], atol=1e-8 * np.abs(ref.probe_modes_[:, :k]).max())


def test_bands_written_one_at_a_time_are_the_whole_set(tmp_path, cluster, lib):
    speed, alpha = parameter_grid()
    ys = GRID.y
    cuts = [0, 7, 15, 22]  # three bands of grid rows
    bands = (generate_library(joukowski_foil(), FieldGrid(GRID.x_min, GRID.x_max, ys[a], ys[b - 1], GRID.nx, b - a), speed, alpha,
                              lib.probe_theta) for a, b in zip(cuts[:-1], cuts[1:]))
    path = tmp_path / "bands.nc"
    assert save_snapshot_bands(bands, path, chunk_points=256) == lib.n_points
    whole = load_snapshots(path)  # the ordinary reader sees one snapshot set
    np.testing.assert_array_equal(whole.mask, lib.mask)
    np.testing.assert_allclose(whole.u, lib.u, rtol=1e-13, atol=1e-15)
    lazy = open_snapshots_lazy(path, chunk_points=256)
    pod = POD("speed", method="dask", scheduler=cluster.scheduler_address).fit(lazy)
    ref = POD("speed", method="svd").fit(lib)
    np.testing.assert_allclose(pod.singular_values_[:6], ref.singular_values_[:6], rtol=1e-10)
