"""The API reference documents every public name of every stage (its ``__all__``), without a warning.

Builds the reference pages that docs/_ext/apigen.py generates with Sphinx (autodoc + numpydoc, the
site's settings, the "dummy" builder: nothing is written) and looks every name up in what Sphinx
registered, so a name missing from the pages, one autodoc cannot import, or a docstring Sphinx cannot
read fails here as it would fail ``sphinx-build -W``.
"""

import importlib
import io
import pkgutil
import sys
from pathlib import Path

import pytest

import lateralline

DOCS = Path(__file__).resolve().parents[1] / "docs"
pytestmark = pytest.mark.requires("sphinx")
STAGES = sorted(m.name for m in pkgutil.iter_modules(lateralline.__path__) if not m.name.startswith("_"))

CONF = f"""
import sys
sys.path.insert(0, {str(DOCS / "_ext")!r})
extensions = ["sphinx.ext.autodoc", "sphinx.ext.autosummary", "numpydoc", "apigen"]
root_doc = "index"
autodoc_default_options = {{"member-order": "bysource"}}
autodoc_typehints = "none"
autodoc_class_signature = "mixed"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False
"""


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    import sphinx.application as sphinx_application
    src = tmp_path_factory.mktemp("apidocs")
    (src / "conf.py").write_text(CONF)
    (src / "index.rst").write_text("API\n===\n\n.. toctree::\n\n   api/index\n")
    warnings = io.StringIO()
    app = sphinx_application.Sphinx(str(src), str(src), str(src / "_build"), str(src / "_doctrees"), "dummy",
                                    status=None, warning=warnings, freshenv=True)
    app.build()
    sys.modules.pop("apigen", None)
    return app.env.get_domain("py").objects, warnings.getvalue()


def test_every_stage_has_a_page(reference):
    objects, _ = reference
    assert {"bodies", "estimation", "io", "studies", "viz", "cli"} <= set(STAGES)
    for stage in STAGES:
        assert f"lateralline.{stage}" in objects, f"no API page for lateralline.{stage}"


@pytest.mark.parametrize("stage", STAGES)
def test_every_public_name_is_documented(reference, stage):
    objects, _ = reference
    mod = importlib.import_module(f"lateralline.{stage}")
    missing = []
    for name in getattr(mod, "__all__", []):
        if f"lateralline.{stage}.{name}" in objects:
            continue
        # a name another stage defines and re-exports: documented there, as the same object
        obj = getattr(mod, name)
        elsewhere = [key for key in objects if key.startswith("lateralline.") and key.rsplit(".", 1)[-1] == name
                     and key.count(".") == 2 and getattr(importlib.import_module(key.rsplit(".", 1)[0]), name, None) is obj]
        if not elsewhere:
            missing.append(name)
    assert not missing, f"lateralline.{stage}: {missing} are public (__all__) but not in the API reference"


def test_top_level_workflow_names_are_documented(reference):
    objects, _ = reference
    for name in lateralline.__all__:
        obj = getattr(lateralline, name)
        assert any(key.rsplit(".", 1)[-1] == name and key.count(".") == 2 for key in objects), name
        assert obj is not None


def test_reference_builds_without_warnings(reference):
    _, warnings = reference
    assert warnings.strip() == "", warnings
