"""``lateralline wake``: runs study C end to end and rejects bad input in one line, before anything runs."""

import json

import pytest
from typer.testing import CliRunner

from lateralline.cli import app

runner = CliRunner()


def test_wake_writes_figures_and_a_summary_whose_strouhal_is_the_cfds(tmp_path):
    out = tmp_path / "wake"
    res = runner.invoke(app, ["wake", "--sensors", "2", "--noise", "0.05", "--seeds", "1", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    summary = json.loads(res.stdout.strip().splitlines()[-1])
    assert abs(summary["strouhal"]["wall_pressure"] - 0.1621) < 0.003
    assert {r["layout"] for r in summary["rows"]} == {"observability", "leading pair", "even"}
    assert (out / "wake_taps.png").stat().st_size > 1000 and (out / "summary.json").is_file()


@pytest.mark.parametrize("args, word", [(["--case", "lbm"], "--case"), (["--sensors", "1"], "--sensors"), (["--sensors", "two"], "--sensors"),
                                        (["--noise", "0"], "--noise"), (["--seeds", "0"], "--seeds"), (["--data", "/nonexistent.npz"], "--data")])
def test_bad_input_is_one_line_and_nothing_is_written(tmp_path, args, word):
    out = tmp_path / "never"
    res = runner.invoke(app, ["wake", *args, "--out", str(out)])
    assert res.exit_code == 3
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert len(lines) == 1 and word in lines[0]
    assert not out.exists()
