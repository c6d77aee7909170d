"""Benchmark: POD at scale, every method against numpy's thin SVD of the same matrix in the same run.

Run:  pytest benchmarks/bench_pod.py            (full: the 231 x 10^6 speed matrix, cost growth, out-of-core dask)
      pytest benchmarks/bench_pod.py --smoke    (231 x 10^4, seconds)
      python scripts/scale_tables.py            (runs this file and writes docs/scale.md and its figure)

The data is the thesis' library (Joukowski foil, 231 flow conditions) of the
local speed |u| on a field grid refined until it has D fluid points (built
band by band, cached under $TMPDIR/lateralline-bench).  Cases:

- ``test_leading_modes``: the 10 leading modes by each method; speed-up over
  numpy's thin SVD (timed once per session: a minute at D = 10^6), largest
  principal angle of the 10 modes and relative error of the 10 singular
  values against it, and one read of the data (``np.vdot``) for scale;
- ``test_peak_memory``: peak resident memory beyond the data of each method,
  in a fresh process (LAPACK's and BLAS's work space included);
- ``test_cost_growth``: time against D (M = 231) and against M (D = 2*10^4)
  for each method (scripts/scale_tables.py fits the exponents);
- ``test_dask_equals_in_memory``: the dask POD (TSQR) of the speed matrix on
  a two-worker local cluster against numpy's thin SVD of the same matrix in
  memory, timed side by side: largest principal angle of the 10 modes and
  relative error of every singular value;
- ``test_dask_larger_than_worker_memory`` (full only): POD of a netCDF store
  several times the memory limit of a two-worker local cluster.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from scipy.linalg import subspace_angles

from lateralline.bodies import make_body
from lateralline.flow import FieldGrid, generate_library
from lateralline.io.files import atomic_write
from lateralline.offline import build_grid, build_layout, build_library, load_scenario
from lateralline.pod import decompose

CACHE = Path(os.environ.get("TMPDIR", tempfile.gettempdir())) / "lateralline-bench"
K = 10
METHODS = {  # label -> decompose keywords (rank K for the truncated ones)
    "randomized l=20 q=0": {"method": "randomized", "rank": K, "power_iterations": 0},
    "randomized l=20 q=1 (default)": {"method": "randomized", "rank": K, "power_iterations": 1},
    # l = 22 > 21, the library's rank (21 angles of attack; the speed scales with Q): the sketch holds the whole range
    "randomized l=22": {"method": "randomized", "rank": K, "oversample": 12},
    "snapshots": {"method": "snapshots"},
    "incremental": {"method": "incremental", "rank": K, "chunk": 64},
    "svd": {"method": "svd"},
}


def library_bands(n_points, rows_per_band=40):
    """The Joukowski library on a grid of the default extent with at least ``n_points`` fluid points, band by band of grid rows."""
    sc = load_scenario("joukowski")
    g = build_grid(sc)
    body = make_body(sc.body)
    layout = build_layout(sc, body)
    lib = build_library(sc, body, layout)  # for its flow conditions and probes
    ratio = lib.n_points / (g.nx * g.ny)
    nx = int(np.ceil(np.sqrt(n_points / ratio * 2.0)))  # the grid keeps the 2:1 aspect of the default one
    ny = int(np.ceil(n_points / ratio / nx * 1.02)) + 2
    full = FieldGrid(g.x_min, g.x_max, g.y_min, g.y_max, nx, ny)
    ys = full.y
    for a in range(0, ny, rows_per_band):
        b = min(ny, a + rows_per_band)
        if b - a < 2:  # a FieldGrid needs two rows: this last row joins the band before (never happens for these sizes)
            break
        yield generate_library(body, FieldGrid(g.x_min, g.x_max, ys[a], ys[b - 1], nx, b - a), lib.speed, lib.alpha, lib.probe_theta)


def speed_matrix(n_points):
    """(231, n_points) local speeds [m/s], cached as .npy."""
    CACHE.mkdir(parents=True, exist_ok=True)
    path = CACHE / f"speed_{n_points}.npy"
    if not path.exists():
        x, filled = None, 0
        for band in library_bands(n_points):
            s = np.hypot(band.u, band.v)
            if x is None:
                x = np.empty((s.shape[0], n_points))
            take = min(s.shape[1], n_points - filled)
            x[:, filled:filled + take] = s[:, :take]
            filled += take
            if filled == n_points:
                break

        def write(p):
            with open(p, "wb") as f:
                np.save(f, x)

        atomic_write(path, write)
    return np.load(path)


@pytest.fixture(scope="session")
def big(smoke):
    d = 10_000 if smoke else 1_000_000
    xt = speed_matrix(d)  # (M, D): snapshots as rows, as a SnapshotSet holds them
    return xt.T  # (D, M), the layout POD.fit passes


@pytest.fixture(scope="session")
def svd_reference(big):
    tic, cpu = time.perf_counter(), time.process_time()
    ref = decompose(big, "svd")
    return ref, time.perf_counter() - tic, time.process_time() - cpu


def accuracy(dec, ref):
    k = min(K, dec.singular_values.size)
    angle = float(np.max(subspace_angles(dec.modes[:, :k], ref.modes[:, :k])))
    s_err = float(np.max(np.abs(dec.singular_values[:k] / ref.singular_values[:k] - 1.0)))
    return angle, s_err


def test_one_read(compare, big):
    flat = big.ravel(order="K")
    compare(lambda: np.vdot(flat, flat), rounds=5, label=f"one read of the {big.shape[0]} x {big.shape[1]} matrix (np.vdot)",
            gigabytes=big.nbytes / 1e9)


@pytest.mark.parametrize("label", [m for m in METHODS if m != "svd"])
def test_leading_modes(compare, big, svd_reference, label):
    ref, t_ref, cpu_ref = svd_reference
    kw = METHODS[label]
    out = compare(lambda: decompose(big, **kw), rounds=3, label=f"10 leading modes of {big.shape[0]} x {big.shape[1]}, {label}")
    out["reference_s"], out["speedup"] = t_ref, t_ref / out["optimised_s"]  # numpy's SVD, timed once this session
    out["info"].update(reference_cpu_s=cpu_ref, cpu_speedup=cpu_ref / out["cpu_min_s"])
    angle, s_err = accuracy(out["result"], ref)
    out["info"].update(reference="numpy thin SVD", max_angle_rad=angle, max_rel_sv_error=s_err)
    # a sanity bound, not a test: the 10 modes' subspace within 1e-2 rad, their energies within 1e-4 (q = 0: a sketch only)
    assert angle < (0.5 if "q=0" in label else 1e-2) and s_err < (1e-2 if "q=0" in label else 1e-4)


_PEAK = """
import json, sys, numpy as np
from lateralline.pod import decompose

def status(key):  # kB
    return int(next(line for line in open("/proc/self/status") if line.startswith(key)).split()[1])

x = np.load(sys.argv[1]).T
with open("/proc/self/clear_refs", "w") as f:  # reset the high-water mark (Linux >= 4.0) to the current resident size
    f.write("5")
base = status("VmRSS:")
decompose(x, **json.loads(sys.argv[2]))
print(json.dumps({"extra_mib": (status("VmHWM:") - base) / 1024, "data_mib": x.nbytes / 2**20}))
"""


@pytest.mark.parametrize("label", list(METHODS))
def test_peak_memory(compare, smoke, label):
    if smoke and label not in ("svd", "randomized l=22"):
        pytest.skip("smoke mode: two methods")
    d = 10_000 if smoke else 200_000
    speed_matrix(d)
    path = CACHE / f"speed_{d}.npy"

    def run():
        res = subprocess.run([sys.executable, "-c", _PEAK, str(path), json.dumps(METHODS[label])], capture_output=True, text=True,
                             check=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
        return json.loads(res.stdout)

    out = compare(run, rounds=1, label=f"peak memory beyond the data, 231 x {d}, {label}")
    out["info"].update(extra_mib=out["result"]["extra_mib"], data_mib=out["result"]["data_mib"])


GROWTH_D = (10_000, 20_000, 40_000, 80_000, 160_000)
GROWTH_M = (58, 115, 231, 462, 924)


def pytest_generate_tests(metafunc):
    if "growth_case" in metafunc.fixturenames:  # smoke mode: one size per axis
        smoke = metafunc.config.getoption("--smoke") or os.environ.get("LATERALLINE_BENCH_SMOKE", "") not in ("", "0")
        ds, ms = (GROWTH_D[:1], GROWTH_M[:1]) if smoke else (GROWTH_D, GROWTH_M)
        cases = [("points", d, 231) for d in ds] + [("snapshots", 20_000, m) for m in ms]
        metafunc.parametrize("growth_case", cases, ids=[f"{a}-{d}x{m}" for a, d, m in cases])


def growth_matrix(d, m):
    """``d x m`` speeds: the first m snapshots of the library (M = 231); beyond 231 repeated, each copy scaled by a seeded 1 +- 1 % factor."""
    base = speed_matrix(GROWTH_D[-1])[:, :d].T  # (d, 231)
    if m <= base.shape[1]:
        return np.ascontiguousarray(base[:, :m].T).T  # (d, m) with snapshots contiguous, as POD.fit makes them
    rng = np.random.default_rng(0)
    reps = [base] + [base * (1.0 + 0.01 * rng.standard_normal(base.shape[1])) for _ in range(int(np.ceil(m / base.shape[1])) - 1)]
    return np.ascontiguousarray(np.concatenate(reps, axis=1)[:, :m].T).T


@pytest.mark.parametrize("label", list(METHODS))
def test_cost_growth(compare, label, growth_case):
    axis, d, m = growth_case
    x = growth_matrix(d, m)
    out = compare(lambda: decompose(x, **METHODS[label]), rounds=5, label=f"growth {axis}: {d} x {m}, {label}")
    out["info"].update(method=label, axis=axis, points=d, snapshots=m)


def test_dask_equals_in_memory(compare, smoke):
    """Dask POD on a local cluster (two worker processes, one thread each) against the in-memory SVD of the same matrix."""
    distributed = pytest.importorskip("distributed")
    d = 10_000 if smoke else 200_000
    x = np.ascontiguousarray(speed_matrix(d).T)  # (D, M)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        out = compare(lambda: decompose(x, "dask", chunk=d // 8, scheduler=client), reference=lambda: decompose(x, "svd"),
                      rounds=3, label=f"dask POD (TSQR, 8 chunks) of {d} x {x.shape[1]} against the in-memory SVD")
    dec, ref = out["result"], out["reference_result"]
    angle, _ = accuracy(dec, ref)
    s_all = float(np.max(np.abs(dec.singular_values[:21] / ref.singular_values[:21] - 1.0)))  # the library's rank: 21
    out["info"].update(points=d, snapshots=int(x.shape[1]), max_angle_rad=angle, max_rel_sv_error=s_all, reference="numpy thin SVD")
    assert angle < 1e-8 and s_all < 1e-10


def test_dask_larger_than_worker_memory(compare, smoke, tmp_path_factory):
    """A snapshot store several times the memory limit of the workers, decomposed on a two-worker local cluster."""
    if smoke:
        pytest.skip("full mode only: writes a 4.3 GB store")
    distributed = pytest.importorskip("distributed")
    from lateralline.io import open_snapshots_lazy, save_snapshot_bands
    from lateralline.pod import POD

    n = 1_150_000  # fluid points at least: u and v of 231 snapshots, 4.3 GB in the file; the speed matrix 2.1 GB
    path = CACHE / f"store_{n}.nc"
    CACHE.mkdir(parents=True, exist_ok=True)
    tic = time.perf_counter()
    if not path.exists():
        save_snapshot_bands(library_bands(n), path, chunk_points=2**15)
    t_write = time.perf_counter() - tic
    limit = "600MiB"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, memory_limit=limit, dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        lazy = open_snapshots_lazy(path, chunk_points=2**14)  # 30 MB of u (and of v) per chunk
        client.run(lambda: open("/proc/self/clear_refs", "w").write("5"))  # reset the workers' high-water marks (Linux)

        def fit():
            return POD("speed", method="dask", rank=K, scheduler=client).fit(lazy)

        out = compare(fit, rounds=1, label="dask POD (TSQR), store larger than the workers' memory")
        peaks = client.run(lambda: int(next(ln for ln in open("/proc/self/status") if ln.startswith("VmHWM:")).split()[1]) / 1024)
    pod = out["result"]
    out["info"].update(
        points=int(lazy.n_points), snapshots=int(lazy.n_snapshots), store_gb=path.stat().st_size / 1e9,
        speed_matrix_gb=lazy.n_points * lazy.n_snapshots * 8 / 1e9, worker_limit=f"2 x {limit}",
        worker_peak_mib=max(peaks.values()), store_write_s=t_write, modes=int(pod.n_available),
        s1_over_s10=float(pod.singular_values_[0] / pod.singular_values_[9]),
    )
    assert pod.method_ == "dask" and max(peaks.values()) < 600
