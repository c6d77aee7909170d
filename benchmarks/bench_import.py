"""Import throughput and peak memory: a PIV-like data set larger than a few hundred MB, written here, imported file by file.

Standalone script (not part of the test run):

    python benchmarks/bench_import.py [--points 200000] [--files 40] [--keep]

Writes ``files`` CSV tables of ``points`` vectors (x, y, u, v, p) to a
temporary directory (about 100 bytes per row), imports them with
``lateralline.io.import_snapshots`` into one netCDF file, and reports
snapshots and values per second and the peak resident memory of the import
(``resource.getrusage``; the streaming import holds one file at a time).
The reference in the same run is the plain read of the same files with
``numpy.loadtxt`` (no checks, no output), so the ratio holds on a noisy machine.
"""

import argparse
import resource
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np


def write_dataset(folder, points, files, rng):
    x, y = rng.uniform(0, 1, points), rng.uniform(0, 0.5, points)
    header = "x [m],y [m],u [m/s],v [m/s],p [Pa]"
    for k in range(files):
        data = np.column_stack([x, y, rng.normal(size=points), rng.normal(size=points), rng.normal(size=points)])
        np.savetxt(folder / f"snap_{k:04d}.csv", data, delimiter=",", header=header, comments="", fmt="%.9e")


def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=200_000)
    ap.add_argument("--files", type=int, default=40)
    ap.add_argument("--keep", action="store_true")
    args = ap.parse_args()
    from lateralline.io import import_snapshots

    tmp = Path(tempfile.mkdtemp(prefix="bench_import_"))
    try:
        src = tmp / "piv"
        src.mkdir()
        t0 = time.perf_counter()
        write_dataset(src, args.points, args.files, np.random.default_rng(0))
        size = sum(f.stat().st_size for f in src.iterdir())
        print(f"data set: {args.files} files x {args.points} vectors, {size / 1e6:.0f} MB of CSV (written in {time.perf_counter() - t0:.0f} s)")
        before = peak_mb()
        t0 = time.perf_counter()
        for f in sorted(src.iterdir())[: max(1, args.files // 4)]:
            np.loadtxt(f, delimiter=",", skiprows=1)
        plain = (time.perf_counter() - t0) / max(1, args.files // 4) * args.files
        t0 = time.perf_counter()
        n = import_snapshots(src, tmp / "out.nc", pattern=r"snap_(?P<time>\d+)")
        wall = time.perf_counter() - t0
        values = n * args.points * 3
        print(f"import: {n} snapshots in {wall:.1f} s = {n / wall:.2f} snapshots/s, {values / wall / 1e6:.2f} M values/s "
              f"(u, v, p); output {(tmp / 'out.nc').stat().st_size / 1e6:.0f} MB")
        print(f"plain numpy.loadtxt of the same files (estimated from a quarter): {plain:.1f} s; import / plain = {wall / plain:.2f}")
        print(f"peak resident memory: {peak_mb():.0f} MB (before the import {before:.0f} MB; one file is "
              f"{args.points * 5 * 8 / 1e6:.0f} MB as float64, the whole set {args.files * args.points * 5 * 8 / 1e6:.0f} MB)")
    finally:
        if not args.keep:
            shutil.rmtree(tmp)


if __name__ == "__main__":
    main()
