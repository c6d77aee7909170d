"""Sphinx configuration of the lateralline documentation site.

Build (from the repository root, with ``pip install -e '.[docs]'``)::

    sphinx-build -W docs docs/_build/html                          # everything, gallery executed
    LATERALLINE_DOCS_QUICK=1 sphinx-build -W docs docs/_build/html # CI: slow gallery items not executed
"""

from __future__ import annotations

import os
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import lateralline  # noqa: E402

project = "lateralline"
author = "lateralline developers"
copyright = "2026, lateralline developers"  # noqa: A001
version = release = lateralline.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
    "sphinx_gallery.gen_gallery",
    "apigen",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip", "**/*.md5"]
templates_path = []

# MyST: the Markdown pages are also read on GitHub, so they stay plain CommonMark + tables
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
# ASCII as written: docutils' smart quotes would turn "--set" into an en dash and quotes into curly ones, so a
# command copied from a page would fail (tests/test_docs_ascii.py)
smartquotes = False

# autodoc + numpydoc: the docstrings are numpydoc (tests/test_docstrings.py checks them)
autodoc_default_options = {"member-order": "bysource"}
autodoc_typehints = "none"
autodoc_class_signature = "mixed"
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# the gallery: examples/*.py run at build time; LATERALLINE_DOCS_QUICK=1 leaves the slow ones unexecuted
SLOW_EXAMPLES = ["plot_place_sensors"]
QUICK = os.environ.get("LATERALLINE_DOCS_QUICK", "") not in ("", "0")
sphinx_gallery_conf = {
    "examples_dirs": ["../examples"],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": (r"/plot_(?!" + "|".join(re.escape(s[5:]) for s in SLOW_EXAMPLES) + r")") if QUICK else r"/plot_",
    "abort_on_example_error": True,
    "download_all_examples": False,
    "within_subsection_order": "FileNameSortKey",
    "remove_config_comments": True,
    "show_memory": False,
    "write_computation_times": False,
    "reset_modules": ("matplotlib",),
}

html_theme = "pydata_sphinx_theme"
html_title = f"lateralline {release}"
html_static_path = []
html_theme_options = {
    "navbar_align": "left",
    "header_links_before_dropdown": 7,
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
    "secondary_sidebar_items": ["page-toc"],
}
html_show_sourcelink = False
html_context = {"default_mode": "light"}
