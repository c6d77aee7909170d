"""The Python examples of the user guide run as written (the README's: tests/cli/test_cli.py)."""

import re
from pathlib import Path

import pytest

GUIDE = Path(__file__).resolve().parents[1] / "docs" / "guide"
BLOCKS = [(page.name, k, code) for page in sorted(GUIDE.glob("*.md"))
          for k, code in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(encoding="utf-8"), re.S))]


def test_the_guide_has_examples():
    assert {"index.md", "bodies.md", "snapshots.md", "pod.md", "model-files.md"} <= {name for name, _, _ in BLOCKS}


@pytest.mark.parametrize("page, k, code", BLOCKS, ids=[f"{name}:{k}" for name, k, _ in BLOCKS])
def test_guide_example_runs(page, k, code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, f"docs/guide/{page}", "exec"), {"__name__": "__guide__"})
