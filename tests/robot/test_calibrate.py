"""`lateralline calibrate`: tare, noise and hydrostatic head from a recording at rest, applied by `track` (issue 22, item 4).

References: offsets, noise levels and depths planted in a synthetic rest
recording (Gaussian noise from a seeded generator); the hydrostatic head
rho g d with standard gravity.  The at-rest test must refuse a recording of
the robot in a changing flow and one with a drifting sensor.
"""

import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from robot_helpers import csv_text, one_line_error, runner, track  # noqa: E402

from lateralline.cli import app  # noqa: E402
from lateralline.errors import StreamError  # noqa: E402
from lateralline.estimation import Estimator, calibrate  # noqa: E402
from lateralline.io import load_model  # noqa: E402

OFFSETS = np.array([12.0, -7.5, 3.25, 101.0])  # each sensor's own zero error [Pa]
SIGMA = np.array([0.5, 1.0, 2.0, 4.0])  # [Pa]
DEPTHS = np.array([0.50, 0.52, 0.48, 0.51])  # below the free surface [m]
RHO_G = 1000.0 * 9.80665


def _rest(n=2000, seed=3):
    rng = np.random.default_rng(seed)
    return np.arange(n) * 0.05, OFFSETS + RHO_G * DEPTHS + rng.normal(size=(n, 4)) * SIGMA


def test_calibrate_recovers_planted_offsets_noise_and_hydrostatic_head(robot_model, tmp_path):
    t, p = _rest()
    rest = tmp_path / "rest.csv"
    rest.write_text(csv_text(t, p))
    out = tmp_path / "calibrated.nc"
    res = runner.invoke(app, ["calibrate", str(robot_model), "--input", str(rest), "--depths", ",".join(map(str, DEPTHS)),
                              "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    s = json.loads(res.stdout)
    assert np.all(np.abs(np.array(s["sensor_offset_pa"]) - OFFSETS) < 0.1 * SIGMA)  # within 0.1 sigma
    assert np.all(np.abs(np.array(s["sigma_pa"]) / SIGMA - 1) < 0.10)  # within 10 %
    np.testing.assert_allclose(s["hydrostatic_pa"], RHO_G * DEPTHS, rtol=1e-12)
    np.testing.assert_allclose(np.array(s["offset_pa"]) - s["hydrostatic_pa"], s["sensor_offset_pa"], rtol=0, atol=1e-9)
    # several seeds: the errors are what sampling theory says (sigma/sqrt(n) and sigma/sqrt(2n)), all far inside the bounds
    for seed in range(4, 9):
        cal = calibrate(_rest(seed=seed)[1], depths=DEPTHS)
        assert np.all(np.abs(cal.sensor_offset_pa - OFFSETS) < 0.1 * SIGMA) and np.all(np.abs(cal.sigma_pa / SIGMA - 1) < 0.10)
    # stored in the model file (checked on loading), the model's noise is the measured one, the input model untouched
    model, original = load_model(out), load_model(robot_model)
    assert original.calibration is None
    np.testing.assert_array_equal(model.calibration.offset_pa, s["offset_pa"])
    np.testing.assert_array_equal(model.noise.sigma, s["sigma_pa"])
    np.testing.assert_array_equal(model.measurement.noise.sigma, s["sigma_pa"])
    assert model.calibration.samples == 2000


def test_track_subtracts_the_tare(robot_model, recorded, tmp_path):
    times, pressures = recorded
    t, p = _rest()
    rest = tmp_path / "rest.csv"
    rest.write_text(csv_text(t, p))
    cal_path = tmp_path / "calibrated.nc"
    assert runner.invoke(app, ["calibrate", str(robot_model), "--input", str(rest), "--out", str(cal_path)]).exit_code == 0
    model = load_model(cal_path)
    tare = model.calibration.offset_pa
    # the robot's readings carry the tare; track on the calibrated model sees the clean readings
    res, rows = track([cal_path], csv_text(times, pressures + tare))
    assert res.exit_code == 0, res.output
    clean = Estimator(replace(model, calibration=None))  # the same model (measured noise), fed the clean readings
    ref = [clean.update(tk, pk) for tk, pk in zip(times, pressures)]
    np.testing.assert_allclose([r["coefficients"] for r in rows], [e.coefficients for e in ref], rtol=0, atol=1e-9)
    np.testing.assert_allclose([r["alpha_deg"] for r in rows], [np.degrees(e.alpha) for e in ref], rtol=0, atol=1e-6)
    # without the calibration the same readings are far off (the offsets differ by up to 400 Pa between sensors)
    _, raw = track([robot_model], csv_text(times, pressures + tare))
    assert max(abs(a["alpha_deg"] - b["alpha_deg"]) for a, b in zip(raw, rows)) > 1.0
    # calibrating in place replaces the model file atomically; a second calibration replaces the first
    in_place = tmp_path / "in_place.nc"
    in_place.write_bytes(robot_model.read_bytes())
    assert runner.invoke(app, ["calibrate", str(in_place), "--input", str(rest)]).exit_code == 0
    assert runner.invoke(app, ["calibrate", str(in_place), "--input", str(rest)]).exit_code == 0
    np.testing.assert_array_equal(load_model(in_place).calibration.offset_pa, tare)


def test_calibrate_refuses_a_recording_not_at_rest(robot_model, recorded, tmp_path):
    before = robot_model.read_bytes()
    t, p = _rest()
    drift = p.copy()
    drift[:, 2] += np.linspace(0.0, 3.0 * SIGMA[2], t.size)  # sensor 3 drifts by 3 sigma over the recording
    stuck = p.copy()
    stuck[:, 1] = 5.0
    cases = [
        (csv_text(*recorded), r"^error: the recording is not at rest: sensor \d's mean moves by [\d.]+ Pa over it \(10 blocks; "
                              r"noise alone moves it by about [\d.]+ Pa\); record in still water with the robot held still$"),
        (csv_text(t, drift), r"^error: the recording is not at rest: sensor 3's mean moves by"),
        (csv_text(t, stuck), r"^error: sensor 2 reads the same value throughout the recording"),
        (csv_text(t[:30], p[:30]), r"^error: sensor 1 has 30 readings in the recording; calibrate needs at least 50$"),
        (csv_text(t, p).replace("\n0.5,", "\n0.45,", 1), r"^error: line 12: sample time 0\.45 s is not after the previous"),
        (csv_text(t, p).replace("\n0.5,", "\n0.5;", 1), r"^error: line 12: 4 fields"),
    ]
    for text, pattern in cases:
        path = tmp_path / "rec.csv"
        path.write_text(text)
        res = runner.invoke(app, ["calibrate", str(robot_model), "--input", str(path)])
        one_line_error(res, pattern)
        assert robot_model.read_bytes() == before  # nothing written
    res = runner.invoke(app, ["calibrate", str(robot_model), "--input", str(tmp_path / "rec.csv"), "--depths", "0.5,0.5"])
    one_line_error(res, r"--depths must give 4 finite depths")
    res = runner.invoke(app, ["calibrate", str(robot_model), "--input", str(tmp_path / "rec.csv"), "--depths", "a,b"])
    one_line_error(res, r"--depths 'a,b': expected 4 numbers")
    # the at-rest test's false refusals: none in 200 recordings truly at rest (probability 1e-6 each)
    for seed in range(200):
        calibrate(np.random.default_rng(seed).normal(size=(200, 4)))
    with pytest.raises(StreamError, match="not at rest"):
        calibrate(np.random.default_rng(0).normal(size=(200, 4)) + np.linspace(0, 3, 200)[:, None])  # a 3-sigma drift
