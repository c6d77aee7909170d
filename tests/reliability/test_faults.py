"""Fault injection: each fault type is flagged (and, with enough sensors, isolated and excluded); clean data is not."""

import numpy as np
import pytest

from lateralline import load_scenario
from lateralline.errors import StreamError
from lateralline.estimation import Estimator
from lateralline.offline import build_model
from lateralline.studies.reliability import clean_readings, inject_fault, run_fault_trial

SMALL = ["field.nx=41", "field.ny=21", "mapping.kind=interpolation", "motion.duration_s=4", "filter.grid_points=101"]
SIX = ["sensors.angles_deg=[150.0, 160.0, 170.0, 190.0, 200.0, 210.0]"]


@pytest.fixture(scope="module")
def four():
    return build_model(load_scenario("joukowski", SMALL))


@pytest.fixture(scope="module")
def six():
    return build_model(load_scenario("joukowski", SMALL + SIX))


def _data(model, seed=1):
    return clean_readings(model, np.random.default_rng(seed))


def test_clean_data_raises_no_alarm(four, six):
    for model in (four, six):
        t, a, p = _data(model)
        trial = run_fault_trial(model, t, a, p)
        assert set(trial.health) == {"ok"}
        assert trial.alpha_rmse_deg < 0.4 and trial.coverage > 0.85


def test_stuck_sensor_is_named_excluded_and_the_error_restored(four):
    t, a, p = _data(four)
    bad = inject_fault(t, p, "stuck", 1, 0.0, 0.0, np.random.default_rng(0))
    on, off, clean = (run_fault_trial(four, t, a, bad, 1), run_fault_trial(four, t, a, bad, 1, exclude=False),
                      run_fault_trial(four, t, a, p))
    k = four.scenario.health.stuck_samples
    assert on.named[k - 1:].all() and on.first_detection_s == pytest.approx(t[k - 1])  # from the 8th identical reading
    assert off.alpha_rmse_deg > 3 * clean.alpha_rmse_deg          # left in, the frozen sensor drags alpha away
    # left out, three sensors remain (no redundancy): somewhat less precise than four, and honest about it
    assert on.alpha_rmse_deg < 2 * clean.alpha_rmse_deg < off.alpha_rmse_deg / 1.5 and on.coverage > 0.85


def test_offset_is_isolated_with_six_sensors_and_detected_with_four(four, six):
    t, a, p = _data(six)
    bad = inject_fault(t, p, "offset", 2, 30.0, 0.0, np.random.default_rng(0))
    on, clean = run_fault_trial(six, t, a, bad, 2), run_fault_trial(six, t, a, p)
    off = run_fault_trial(six, t, a, bad, 2, exclude=False, on_mismatch="flag")
    assert on.named[t >= 1.0].mean() > 0.9
    assert off.alpha_rmse_deg > 3 * clean.alpha_rmse_deg and off.coverage < 0.5
    # left in the update, the fault inflates the parity residuals: model-mismatch widens the intervals (issue 25)
    assert run_fault_trial(six, t, a, bad, 2, exclude=False).coverage > off.coverage + 0.1
    assert on.alpha_rmse_deg < 1.5 * clean.alpha_rmse_deg and on.coverage > 0.85
    # four sensors and two modes leave one redundant difference: the fault is seen, not pinned on a sensor
    t, a, p = _data(four)
    trial = run_fault_trial(four, t, a, inject_fault(t, p, "offset", 2, 30.0, 0.0, np.random.default_rng(0)), 2)
    assert trial.flagged[t >= 1.0].mean() > 0.95 and "ok" not in trial.health[20:]


def test_drift_and_spikes(six, four):
    t, a, p = _data(six)
    drift = inject_fault(t, p, "drift", 2, 10.0, 1.0, np.random.default_rng(0))
    trial = run_fault_trial(six, t, a, drift, 2, onset_s=1.0)
    assert trial.first_detection_s < 2.0 and trial.named[t >= 3.0].all()
    t, a, p = _data(four)
    spiky = inject_fault(t, p, "spikes", 3, 100.0, 0.0, np.random.default_rng(3))
    on, off = run_fault_trial(four, t, a, spiky, 3), run_fault_trial(four, t, a, spiky, 3, exclude=False)
    hits = np.flatnonzero(np.abs(spiky[:, 3] - p[:, 3]) > 0)
    assert on.named[hits].mean() > 0.8
    assert on.alpha_rmse_deg < 0.5 * off.alpha_rmse_deg


def test_student_t_widens_nothing_on_clean_data_and_resists_spikes(four):
    t, a, p = _data(four)
    gauss, student = run_fault_trial(four, t, a, p), run_fault_trial(four, t, a, p, residuals="student-t")
    assert abs(student.alpha_rmse_deg - gauss.alpha_rmse_deg) < 0.05
    spiky = inject_fault(t, p, "spikes", 3, 100.0, 0.0, np.random.default_rng(3))
    g, s = run_fault_trial(four, t, a, spiky, 3, exclude=False), run_fault_trial(four, t, a, spiky, 3, exclude=False, residuals="student-t")
    assert s.coverage >= g.coverage


def test_dropout_is_named(four):
    t, a, p = _data(four)
    bad = inject_fault(t, p, "dropout", 0, 0.5, 0.0, np.random.default_rng(0))
    trial = run_fault_trial(four, t, a, bad, 0)
    gone = np.isnan(bad[:, 0])
    assert trial.named[gone].all() and gone.sum() > 25


def test_time_gaps_reset_and_absurd_times_are_refused(four):
    est = Estimator(four)
    t, a, p = _data(four)
    for k in range(10):
        est.update(t[k], p[k])
    gap = est.update(t[9] + 1e11 - 1.0, p[10])  # a gap of 1e11 s: one update, at once
    assert gap.health == "reset:gap" and gap.reset and gap.latency_s < 1.0
    assert est.update(t[9] + 1e11 - 0.95, p[11]).health == "ok"
    for bad in (float("nan"), float("inf"), 1.7e18):
        with pytest.raises(StreamError, match="sample time"):
            Estimator(four).update(bad, p[0])
