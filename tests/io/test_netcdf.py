"""netCDF files of snapshot sets: written, read back exactly; a damaged file is one clear error."""

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.errors import ModelFileError
from lateralline.io import load_snapshots, save_snapshots


def test_snapshot_file_round_trip(tmp_path):
    from lateralline.bodies import make_body
    from lateralline.offline import build_layout, build_library

    sc = load_scenario("circle", ["field.nx=21", "field.ny=11", "library.probe_step_deg=30"])
    body = make_body(sc.body)
    snaps = build_library(sc, body, build_layout(sc, body))
    path = tmp_path / "s.nc"
    save_snapshots(snaps, path)
    back = load_snapshots(path)
    for name in ("speed", "alpha", "x", "y", "mask", "u", "v", "probe_theta", "probe_u", "probe_v"):
        np.testing.assert_array_equal(getattr(back, name), getattr(snaps, name))
    bad = tmp_path / "bad.nc"
    bad.write_bytes(path.read_bytes()[:1000])
    with pytest.raises(ModelFileError, match="cannot read"):
        load_snapshots(bad)
