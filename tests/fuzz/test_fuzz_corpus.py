"""The fuzz corpus replayed by every test run: each kept input is handled (a result or a domain error, nothing else).

The coverage-guided search itself (atheris) runs, bounded in time, after the
tests in ``.ci/run`` (``python tests/fuzz/run.py``); crashes it finds are
saved under ``tests/fuzz/crashes/`` and belong in the corpus once fixed.
"""

import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import targets  # noqa: E402

CASES = [(name, path) for name in targets.TARGETS for path in sorted((HERE / "corpus" / name).iterdir())]


@pytest.mark.parametrize("name, path", CASES, ids=[f"{n}/{p.name}" for n, p in CASES])
def test_corpus_input_is_handled(name, path):
    targets.TARGETS[name](path.read_bytes())


def test_every_target_has_a_corpus():
    assert {n for n, _ in CASES} == set(targets.TARGETS)
