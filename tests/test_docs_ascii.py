"""A command copied from the documentation runs: the site keeps "--set" and quotes as ASCII (no smart quotes)."""

import ast
import io
from pathlib import Path

import pytest

pytestmark = pytest.mark.requires("sphinx")
DOCS = Path(__file__).resolve().parents[1] / "docs"


def _site_setting(name):
    """The value docs/conf.py assigns to ``name`` (read, not executed)."""
    for node in ast.parse((DOCS / "conf.py").read_text()).body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", None) == name for t in node.targets):
            return ast.literal_eval(node.value)
    raise AssertionError(f"docs/conf.py sets no {name}")


def _build(page, smartquotes, tmp_path):
    import sphinx.application as application
    src = tmp_path / "src"
    src.mkdir()
    (src / "conf.py").write_text(f'extensions = ["myst_parser"]\nroot_doc = "index"\nsmartquotes = {smartquotes!r}\n')
    (src / "index.md").write_text((DOCS / page).read_text())
    app = application.Sphinx(
        str(src),
        str(src),
        str(tmp_path / "out"),
        str(tmp_path / "doctrees"),
        "html",
        status=io.StringIO(),
        warning=io.StringIO(),
        freshenv=True,
    )
    app.build()
    return (tmp_path / "out" / "index.html").read_text()  # HTML: Sphinx never applies smart quotes to text output


def test_the_cli_page_keeps_two_hyphens(tmp_path):
    text = _build("cli.md", _site_setting("smartquotes"), tmp_path)
    assert "e.g. --set sensors.noise_fraction=0.05" in text
    assert "\u2013" not in text and "\u201c" not in text


def test_with_smart_quotes_the_same_page_would_break(tmp_path):
    """The check can fail: docutils' default turns the option into an en dash."""
    assert "e.g. \u2013set sensors.noise_fraction" in _build("cli.md", True, tmp_path)
