"""A recorded (time-resolved) truth in the estimation study, and the unsteady gap on the shipped URANS run.

The recorded truth is checked against the quasi-steady closed-form truth it was recorded from: sampled by time,
it must give the estimator the very same readings, hence the very same estimates.
"""

from __future__ import annotations

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.errors import ConfigError
from lateralline.flow import TrueFlow
from lateralline.flow.recorded import RecordedTruth, harmonic_fit
from lateralline.offline import build_model
from lateralline.studies.estimation import rotation_of, simulate_estimation
from lateralline.studies.truth import make_truth


@pytest.fixture(scope="module")
def model():
    return build_model(load_scenario("joukowski", ["motion.duration_s=2.0"]))


def test_recorded_truth_reproduces_the_truth_it_was_recorded_from(model):
    sc = model.scenario
    m = sc.motion
    rot = rotation_of(sc)
    times = np.arange(0.0, 2.0 + 1e-9, 1.0 / m.sample_rate_hz)
    ring = np.radians(np.arange(0.0, 360.0, 1.0))  # includes the sensors' circle-plane angles 160, 170, 190, 200 deg
    wall = TrueFlow(model.body, model.snapshots.points()[:1], ring)
    steady = make_truth(model)
    rho = sc.fluid.density_kg_m3
    t0 = 5.0  # the recording's time of the study's t = 0
    wall_p = np.array([wall.sensor_pressure(m.speed_m_s, a, rho) for a in rot.alpha(times)])
    u, v = zip(*(steady.field(m.speed_m_s, a) for a in rot.alpha(times)))
    p = np.zeros_like(np.asarray(u))
    rec = RecordedTruth(times + t0, model.body.surface_point(ring), wall_p, model.layout.z, times + t0, np.asarray(u),
                        np.asarray(v), p, t0=t0, max_distance=1e-9)
    assert np.max(rec.sensor_distance) < 1e-12
    a = simulate_estimation(model, rot, speed=m.speed_m_s, duration=2.0, sample_rate=m.sample_rate_hz,
                            rng=np.random.default_rng(3), field_times=())
    b = simulate_estimation(model, rot, speed=m.speed_m_s, duration=2.0, sample_rate=m.sample_rate_hz,
                            rng=np.random.default_rng(3), field_times=(), truth=rec)
    np.testing.assert_allclose(b.pressures, a.pressures, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(b.alpha_est, a.alpha_est, atol=1e-9)
    np.testing.assert_allclose(b.ebar, a.ebar, atol=1e-6)
    with pytest.raises(ConfigError, match="outside the recorded run"):
        rec.at(2.5)
    mid = rec.at(0.025)  # half-way between two samples: linear in time
    np.testing.assert_allclose(mid.sensor_pressure(), 0.5 * (rec.at(0.0).sensor_pressure() + rec.at(0.05).sensor_pressure()))


def test_sensor_off_the_recorded_wall_is_refused(model):
    ring = np.radians(np.arange(0.0, 360.0, 1.0))
    z = model.body.surface_point(ring)
    one = np.zeros((1, ring.size))
    with pytest.raises(ConfigError, match="off the recorded wall"):
        RecordedTruth([0.0], z, one, [z[0] * 1.1], [0.0], one, one, one, max_distance=1e-4)


def test_harmonic_fit_short_signal_is_refused():
    from lateralline.errors import ModelFileError

    with pytest.raises(ModelFileError, match="less than one period"):
        harmonic_fit(np.linspace(0.0, 2.0, 50), np.zeros(50), 0.2)


def test_truth_file_urans_errors_are_one_line():
    from lateralline.studies.estimation import run_estimation_study
    from lateralline.studies.truth import truth_library

    sc = load_scenario("joukowski", ["truth.file='urans:no_such_run'", "motion.duration_s=1"])
    with pytest.raises(ConfigError) as e:
        run_estimation_study(sc)
    assert "no shipped URANS run 'no_such_run'" in str(e.value) and "\n" not in str(e.value)
    with pytest.raises(ConfigError, match="recorded run of a prescribed motion"):
        truth_library(sc)
