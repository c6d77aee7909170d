"""`lateralline reproduce`: the report holds every study, figure and table, and the results agree with it."""

import base64
import json
import re

import pytest
from typer.testing import CliRunner

from lateralline.cli import app
from lateralline.viz.report import Figure, Report, Section, Table

PNG = b"\x89PNG\r\n\x1a\n"


def test_report_escapes_text_and_embeds_png():
    fig = Figure(PNG + b"rest", "a < b & c")
    rep = Report("t <1>", [Section("s & t", (Table(("x", "y<"), (("1", "<2>"),), "cap"), fig, "p > q"), 1.5)],
                 settings={"sc": "a = '<x>'"}, versions={"numpy": "2"})
    text = rep.html()
    assert "<title>t &lt;1&gt;</title>" in text and "<td>&lt;2&gt;</td>" in text and "<p>p &gt; q</p>" in text
    data = re.search(r'src="data:image/png;base64,([^"]+)"', text).group(1)
    assert base64.b64decode(data) == PNG + b"rest"
    assert "http://" not in text and "https://" not in text  # self-contained: nothing fetched
    assert "1.5" in text and "a = &#x27;&lt;x&gt;&#x27;" in text


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep")
    res = CliRunner().invoke(app, ["reproduce", "--quick", "--out", str(out)])
    assert res.exit_code == 0, res.output
    return out, res


def test_quick_reproduction_report(quick):
    out, res = quick
    html = (out / "report.html").read_text()
    for study in ("Table 3.1", "Table 4.1", "Table 4.2", "Fig. 3.1", "Fig. 3.4", "Fig. 4.2", "Fig. 4.3", "Fig. 5.2",
                  "Fig. 5.4", "Fig. 5.5", "section 3.2", "Closed-loop convergence", "Beyond the thesis: viscous flow"):
        assert study in html, study
    imgs = re.findall(r'src="data:image/png;base64,([^"]+)"', html)
    assert len(imgs) >= 11
    assert all(base64.b64decode(i)[:8] == PNG for i in imgs)
    # the thesis' values beside ours
    assert "<td>2.57</td>" in html and "<td>26.9</td>" in html and "160.21 / 159.39" in html
    assert "lateralline" in html and "numpy" in html and "wall time" in html
    assert "[1/7]" in res.output and "[7/7]" in res.output  # progress per study


def test_quick_reproduction_results(quick):
    out, _ = quick
    r = json.loads((out / "results.json").read_text())
    assert r["quick"] is True
    assert r["table_3_1"]["thesis_percent"] == [2.57, 0.18, 0.16, 0.07]
    assert r["table_3_1"]["components_percent"][1] < 1e-9  # two (u, v) modes are exact
    assert r["fig_5_4"]["alpha_rmse_deg"] < 1.0
    assert r["control_components"]["max_abs_alpha_after_deg"] < 0.5
    # beyond the thesis, from the shipped library: the three rows of the gap table, the model gap visible in Ē
    rows = {row["row"]: row for row in r["viscous"]["joukowski"]["table"]}
    assert len(rows) == 3
    assert rows["potential-trained, viscous truth"]["median_ebar"][0] > 3 * rows["potential-trained, potential truth"]["median_ebar"][0]
    for name in ("estimate_circle.nc", "estimate_joukowski.nc", "control_components.nc"):
        assert (out / name).stat().st_size > 0
    assert not list(out.glob("*.part"))
