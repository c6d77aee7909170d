"""Write generated Markdown into the documentation pages, between marker comments.

A page holds hand-written prose around blocks such as::

    <!-- generated: table-3-1 (python scripts/readme_tables.py) -->
    ...tables written by the script...
    <!-- end generated: table-3-1 -->

Inside ``with page("results/thesis.md"):`` what a script prints goes to stdout
as before (so ``python scripts/readme_tables.py > tables.md`` still works), and
what it prints after ``start("table-3-1")`` replaces that block of the page; the
prose around the blocks is left alone. A block that is not in the page is an error (the
page names what it shows). Running a script twice leaves the pages unchanged
except for the timings it prints.
"""

from __future__ import annotations

import contextlib
import io
import json
import re
import sys
from pathlib import Path

from lateralline.io.files import write_text
from lateralline.studies.thesis import FIG_3_4_OPTIMA_DEG, TABLE_3_1

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
SUMMARY = DOCS / "results" / "summary.json"


def _pattern(name):
    return re.compile(rf"(<!-- generated: {re.escape(name)} [^>]*-->\n)(.*?)(<!-- end generated: {re.escape(name)} -->)", re.S)


def replace_block(path, name, text):
    """Replace the generated block ``name`` of the Markdown file ``path`` with ``text``."""
    path = Path(path)
    old = path.read_text(encoding="utf-8")
    pattern = _pattern(name)
    if not pattern.search(old):
        raise SystemExit(f"{path}: no block '<!-- generated: {name} ... -->' ... '<!-- end generated: {name} -->'")
    new = pattern.sub(lambda m: m[1] + "\n" + text.strip("\n") + "\n\n" + m[3], old, count=1)
    if new != old:
        write_text(path, new)


class _Tee(io.TextIOBase):
    def __init__(self, stream):
        self.stream, self.parts = stream, []

    def write(self, s):
        self.parts.append(s)
        return self.stream.write(s)

    def flush(self):
        self.stream.flush()


_ACTIVE = []


@contextlib.contextmanager
def page(name):
    """Print as usual; what is printed after each :func:`start` goes into that block of ``docs/<name>``.

    The page is rewritten when the ``with`` block ends without an error (nothing is written otherwise).
    """
    tee = _Tee(sys.stdout)
    state = {"page": DOCS / name, "blocks": [], "tee": tee}
    _ACTIVE.append(state)
    try:
        with contextlib.redirect_stdout(tee):
            yield
    finally:
        _ACTIVE.pop()
    starts = state["blocks"] + [(None, len(tee.parts))]
    for (block, i), (_, j) in zip(starts[:-1], starts[1:]):
        replace_block(state["page"], block, "".join(tee.parts[i:j]))


def start(block):
    """Begin block ``block`` of the innermost :func:`page` (output before the first call goes nowhere)."""
    if _ACTIVE:
        state = _ACTIVE[-1]
        state["blocks"].append((block, len(state["tee"].parts)))


def record(**values):
    """Store headline numbers for the README's summary table (docs/results/summary.json) and rewrite it."""
    data = json.loads(SUMMARY.read_text(encoding="utf-8")) if SUMMARY.is_file() else {}
    data.update(values)
    write_text(SUMMARY, json.dumps(dict(sorted(data.items())), indent=1, ensure_ascii=False) + "\n")
    readme = ROOT / "README.md"
    replace_block(readme, "summary", summary_table(data, base=f"{repository_url()}/blob/main/docs/results/"))
    replace_block(DOCS / "results" / "index.md", "summary", summary_table(data, base=""))


def repository_url():
    """The repository's address, ``[project.urls] Repository`` of pyproject.toml (the README's links are absolute)."""
    import tomllib

    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]["urls"]["Repository"]


class _Missing(dict):
    def __missing__(self, key):
        return "(run the script)"


#: the summary table: result, thesis value, what lateralline gets (from summary.json), the page with the details
_I1 = FIG_3_4_OPTIMA_DEG["I1"]
SUMMARY_ROWS = [
    ("POD error Ē, 2 modes (Table 3.1)", f"{TABLE_3_1[2]:g} %", "`speed`: {pod_speed_2}; `components`: {pod_components_2} (exact)", "thesis"),
    ("estimation Ē, circle (Table 4.1)", "≈ 1 %", "{est_circle_seed0} (seed 0), median {est_circle_seeds} over seeds 0–9", "thesis"),
    ("estimation Ē, Joukowski foil (Table 4.2)", "≈ 1 %", "{est_joukowski_seed0} (seed 0), median {est_joukowski_seeds} over seeds 0–9", "thesis"),
    ("coefficients → α, 10 tanh units (§3.2)", "not given", "off-library RMS α error {mapping_mlp10_alpha}", "control"),
    ("α tracking, foil (Fig. 5.4)", "figure only", "RMS α error {tracking_alpha_rmse} (seed 0); the 95 % interval holds the truth in {tracking_coverage} of samples", "control"),
    ("closed loop from 5° (Fig. 5.5)", "near 0° within 7 s", "max \\|α\\| after 7 s: {closed_loop_components} (`components`); {closed_loop_speed4} with the thesis' 4 `speed` modes", "control"),
    ("best symmetric sensors, I₁ (Fig. 3.4)", f"{_I1[0]:g}° / {_I1[1]:g}°", "{placement_nominal_I1} at α = 0; {placement_envelope_W_I1} over the envelope", "placement"),
    ("other bodies: NACA 0012 / fish (panel method)", "–", "Ē {panel_naca0012} / {panel_fish} (seed 0); lift within {panel_xfoil_cl} of XFOIL", "panel"),
    ("beyond the thesis: foil in viscous (RANS) flow", "–", "α RMSE {viscous_alpha_potential} potential-trained, {viscous_alpha_cfd} CFD-trained (cases held out); "
     "Ē {viscous_ebar_potential} / {viscous_ebar_cfd}; median over seeds 0–9", "viscous"),
]


def summary_table(data, base="docs/results/"):
    """The one table of headline results against the thesis (README and docs/results/index.md)."""
    out = ["| result | thesis | lateralline | details |", "|---|---|---|---|"]
    values = _Missing(data)
    out += [f"| {a} | {b} | {c.format_map(values)} | [{page}]({base}{page}.md) |" for a, b, c, page in SUMMARY_ROWS]
    return "\n".join(out)
