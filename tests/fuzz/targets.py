"""Fuzz targets: the four parsers of untrusted input; any exception but lateralline's own domain errors is a crash.

Each target takes the fuzzer's bytes.  ``run.py`` drives them with atheris
(coverage-guided, bounded in time); ``test_fuzz_corpus.py`` replays the
corpus kept in ``tests/fuzz/corpus/<target>/`` in the ordinary test run.
"""

from __future__ import annotations

import os
import tempfile
import warnings

from lateralline.errors import LateralLineError

_TMP = tempfile.mkdtemp(prefix="lateralline-fuzz-")


def _file(data, name):
    path = os.path.join(_TMP, name)
    with open(path, "wb") as f:
        f.write(data)
    return path


def scenario(data: bytes):
    """The scenario parser: TOML text -> checked Scenario (and the resolved one, which builds the body)."""
    from lateralline.scenario import read_scenario

    path = _file(data, "s.toml")
    try:
        read_scenario(path)
    except LateralLineError:
        pass


def contour(data: bytes):
    """The contour reader: Selig, Lednicer or CSV coordinates -> a normalised contour and its panel body."""
    from lateralline.bodies import panel_body, read_contour

    path = _file(data, "c.dat")
    try:
        shape = read_contour(path).normalized()
        panel_body(shape, 16)
    except LateralLineError:
        pass


def model_file(data: bytes):
    """The model-file loader: bytes -> checked OfflineModel."""
    from lateralline.io import load_model

    path = _file(data, "m.nc")
    try:
        load_model(path)
    except LateralLineError:
        pass


_SENSORS = 4


def stream(data: bytes):
    """The stream parser: bytes -> samples (then each sample through the estimator's own checks of times)."""
    from lateralline.io.stream import read_samples

    try:
        for _ in read_samples(data.splitlines(keepends=True), _SENSORS):
            pass
    except LateralLineError:
        pass


TARGETS = {"scenario": scenario, "contour": contour, "model_file": model_file, "stream": stream}
warnings.simplefilter("ignore")
