"""Every example of the documentation runs as written and prints what the page shows.

- the Python examples of the user guide (docs/guide/*.md) run;
- every ``python`` block of the README runs and prints exactly the ``text`` block that follows it;
- the docstring examples of the package (``help(lateralline)``) and of every name of the public API
  (``lateralline.__all__``) pass as doctests, and every such name has an Examples section.
"""

import contextlib
import doctest
import io
import re
from pathlib import Path

import numpy as np
import pytest

import lateralline

ROOT = Path(__file__).resolve().parents[1]
GUIDE = ROOT / "docs" / "guide"
BLOCKS = [(page.name, k, code) for page in sorted(GUIDE.glob("*.md"))
          for k, code in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S))]


def test_the_guide_has_examples():
    assert {"index.md", "bodies.md", "snapshots.md", "pod.md", "model-files.md"} <= {name for name, _, _ in BLOCKS}


@pytest.mark.parametrize("page, k, code", BLOCKS, ids=[f"{name}:{k}" for name, k, _ in BLOCKS])
def test_guide_example_runs(page, k, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"docs/guide/{page}", "exec"), {"__name__": "__guide__"})


def readme_examples(text):
    """``(code, shown output)`` of every ``python`` block of a Markdown text: the output is the next fenced block,
    which must be a ``text`` block with at most a paragraph of prose between them."""
    out = []
    for m in re.finditer(r"```python\n(.*?)```", text, re.S):
        after = re.match(r"\n(?:[^`\n][^\n]*\n|\n){0,4}?```text\n(.*?)```", text[m.end():], re.S)
        out.append((m.group(1), after.group(1) if after else None))
    return out


def test_the_readme_pairing_rule():
    text = "```python\nprint(1)\n```\n\nprints\n\n```text\n1\n```\n```python\nx = 1\n```\n\n```bash\nls\n```\n"
    assert readme_examples(text) == [("print(1)\n", "1\n"), ("x = 1\n", None)]


README_EXAMPLES = readme_examples((ROOT / "README.md").read_text(encoding="utf-8"))


def test_the_readme_has_examples_with_their_output():
    assert len(README_EXAMPLES) >= 2
    assert all(shown is not None for _, shown in README_EXAMPLES), "a README example without the output it prints"


@pytest.mark.parametrize("k", range(len(README_EXAMPLES)))
def test_readme_example_prints_what_the_readme_shows(k, tmp_path, monkeypatch):
    code, shown = README_EXAMPLES[k]
    monkeypatch.chdir(tmp_path)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        exec(compile(code, f"README.md python block {k + 1}", "exec"), {"__name__": "__readme__"})
    assert buf.getvalue().strip() == shown.strip()


def test_the_readme_example_shows_the_method_working():
    """The README's pressures are the default foil's at Q = 0.3 m/s, alpha = 3 deg (exact potential flow), and the
    estimate it shows holds both inside its intervals (so the example is not an edge-of-envelope case)."""
    from lateralline.flow.truth import TrueFlow

    code = next(c for c, _ in README_EXAMPLES if "est.update" in c)
    pressures = [float(x) for x in re.search(r"est\.update\(0\.0, \[([^\]]*)\]\)", code).group(1).split(",")]
    model = lateralline.build_model(lateralline.load_scenario("joukowski", ["mapping.kind='interpolation'", "field.nx=41"]))
    truth = TrueFlow(model.body, np.zeros(0, complex), model.layout.theta, model.circulation)
    exact = truth.sensor_pressure(0.3, np.radians(3.0), model.scenario.fluid.density_kg_m3)
    assert np.max(np.abs(exact - pressures)) <= 0.05 + 1e-9  # rounded to 0.1 Pa
    shown = dict(zip(("a", "a0", "a1", "q", "q0", "q1"), map(float, re.search(
        r"alpha=(\S+) deg \[(\S+), (\S+)\], speed=(\S+) m/s \[(\S+), (\S+)\]", README_EXAMPLES[1][1]).groups())))
    assert shown["a0"] < 3.0 < shown["a1"] and shown["q0"] < 0.3 < shown["q1"]
    assert abs(shown["a"] - 3.0) < 0.5 and abs(shown["q"] - 0.3) < 0.01


#: the package docstring and every public name (the exceptions share one example on LateralLineError)
DOCTEST_NAMES = ["lateralline", *lateralline._API]


def _doctests(name):
    obj = lateralline if name == "lateralline" else getattr(lateralline, name)
    finder = doctest.DocTestFinder(recurse=False)
    return finder.find(obj, name, globs={})


def test_every_public_name_has_an_examples_section():
    missing = [n for n in [*lateralline._API, "LateralLineError"] if "Examples\n" not in (getattr(lateralline, n).__doc__ or "")]
    assert not missing, f"no Examples section: {missing}"


@pytest.mark.parametrize("name", [*DOCTEST_NAMES, "LateralLineError"])
def test_docstring_examples(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tests = [t for t in (_doctests(name) if name != "LateralLineError" else doctest.DocTestFinder(recurse=False).find(
        lateralline.LateralLineError, name, globs={})) if t.examples]
    assert tests, f"{name}: no doctest examples"
    runner = doctest.DocTestRunner(optionflags=doctest.NORMALIZE_WHITESPACE)
    out = io.StringIO()
    for t in tests:
        runner.run(t, out=out.write)
    assert runner.failures == 0, out.getvalue()
