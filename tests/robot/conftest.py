"""What the robot-stream tests share (issue 22): a small model file, a recorded stream and its CSV estimates.

The model is the default Joukowski robot on a coarse 41 x 41 filter grid (a
few milliseconds per sample, so a 2 000-sample stream takes seconds); every
input kind is compared with the CSV path on the same model.
"""

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from robot_helpers import SETTINGS, csv_text, track  # noqa: E402

from lateralline import load_scenario  # noqa: E402
from lateralline.io import save_model  # noqa: E402
from lateralline.offline import build_model  # noqa: E402
from lateralline.studies import run_estimation_study  # noqa: E402


@pytest.fixture(scope="session")
def robot_scenario():
    return load_scenario("joukowski", SETTINGS)


@pytest.fixture(scope="session")
def robot_model(robot_scenario, tmp_path_factory):
    path = tmp_path_factory.mktemp("robot") / "model.nc"
    save_model(build_model(robot_scenario), path)
    return path


@pytest.fixture(scope="session")
def recorded(robot_scenario):
    """The chapter-4 stream (61 samples at 20 Hz): times [s] and the four readings [Pa]."""
    run = run_estimation_study(robot_scenario).run
    return run.times, run.pressures


@pytest.fixture(scope="session")
def reference(robot_model, recorded):
    """The CSV path's estimates of the recorded stream (what every input kind must reproduce)."""
    res, rows = track([robot_model], csv_text(*recorded))
    assert res.exit_code == 0 and len(rows) == 61, res.output
    return rows


