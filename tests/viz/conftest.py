"""Fixtures of the live-view tests: one small robot, its model file and a recorded 6 s stream (121 samples at 20 Hz)."""

import pytest

from lateralline import load_scenario
from lateralline.io import save_model
from lateralline.studies import run_estimation_study

SETTINGS = ["field.nx=41", "field.ny=21", "mapping.restarts=2", "motion.duration_s=6"]


@pytest.fixture(scope="session")
def live_study():
    """The chapter-4 estimation study of the Joukowski robot on a 41 x 21 field grid: its model (with the POD) and stream."""
    return run_estimation_study(load_scenario("joukowski", SETTINGS))


@pytest.fixture(scope="session")
def live_model_file(live_study, tmp_path_factory):
    """The study's model saved as `lateralline build` saves it."""
    path = tmp_path_factory.mktemp("live") / "model.nc"
    save_model(live_study.model, path)
    return path
