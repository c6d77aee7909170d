"""docs/tutorial.md runs as written; docs/cli.md is the CLI's own reference."""

import json
import os
import re
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

from lateralline import load_scenario
from lateralline.cli.docs import cli_reference

DOCS = Path(__file__).resolve().parents[2] / "docs"
BLOCK = re.compile(r"(?:<!-- tutorial: (?P<marker>[^>]*?) -->\n)?```(?P<lang>\w+)\n(?P<code>.*?)```", re.S)
BIN = Path(sys.executable).parent


def _blocks():
    return [(m["marker"] or "", m["lang"], m["code"]) for m in BLOCK.finditer((DOCS / "tutorial.md").read_text())]


def _env():
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1", PYTHONHASHSEED="0")
    env["PATH"] = f"{BIN}{os.pathsep}{env.get('PATH', '')}"
    return env


def _edit(path: Path, edits: dict):
    """Set ``key = value`` under each ``[section]`` of a scenario file, as a user would in an editor."""
    text = path.read_text()
    for section, values in edits.items():
        start = text.index(f"\n[{section}]\n")
        end = text.find("\n[", start + 1)
        end = len(text) if end < 0 else end
        part = text[start:end]
        for key, value in values.items():
            part, n = re.subn(rf"(?m)^{re.escape(key)} = .*$", f"{key} = {json.dumps(value)}", part)
            assert n == 1, f"{section}.{key} is not in the file that lateralline init wrote"
        text = text[:start] + part + text[end:]
    path.write_text(text)


def _has_command(name):
    res = subprocess.run([str(BIN / "lateralline"), name, "--help"], capture_output=True, env=_env())
    return res.returncode == 0


def test_tutorial_runs_as_written(tmp_path, monkeypatch):
    blocks = _blocks()
    langs = [lang for _, lang, _ in blocks]
    assert langs.count("bash") >= 5 and langs.count("python") >= 3 and "toml" in langs
    placement = _has_command("place-sensors")
    if not placement:
        warnings.warn("`lateralline place-sensors` is not available (issue 4 not merged): the tutorial's placement step was skipped",
                      stacklevel=1)
    monkeypatch.chdir(tmp_path)
    ran = []
    for marker, lang, code in blocks:
        if marker == "needs place-sensors" and not placement:
            continue
        if lang == "bash":
            res = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=tmp_path, env=_env(), capture_output=True, text=True)
            assert res.returncode == 0, f"{code}\n{res.stdout}\n{res.stderr}"
        elif lang == "toml" and marker.startswith("edit "):
            edits = tomllib.loads(code)
            target = tmp_path / marker.split(" ", 1)[1]
            _edit(target, edits)
            sc = load_scenario(target)
            for section, values in edits.items():
                for key, value in values.items():
                    assert getattr(getattr(sc, section), key) == value
        elif lang == "python":
            exec(compile(code, "docs/tutorial.md", "exec"), {"__name__": "__tutorial__"})
        else:
            continue
        ran.append(code)
    assert (tmp_path / "robot" / "model.nc").is_file() and (tmp_path / "robot" / "estimates.jsonl").is_file()
    sc = load_scenario(tmp_path / "robot" / "scenario.toml")
    assert sc.body.chord_m == 0.25 and len(sc.sensors.angles_deg) == 6  # not a thesis default
    assert len(ran) == len(blocks) - sum(lang == "text" for _, lang, _ in blocks) - (0 if placement else 2)


def test_readme_cli_synopsis_is_up_to_date():
    from lateralline.cli.docs import cli_synopsis, update_readme

    readme = (DOCS.parent / "README.md").read_text()
    assert readme == update_readme(readme), "README command synopsis is out of date: run python -m lateralline.cli.docs docs/cli.md"
    assert "lateralline place-sensors SCENARIO" in cli_synopsis()


def test_cli_reference_is_up_to_date():
    committed = (DOCS / "cli.md").read_text()
    assert committed == cli_reference(), "docs/cli.md is out of date: run python -m lateralline.cli.docs docs/cli.md"
    for command in ("init", "build", "track", "estimate", "config show"):
        assert f"## `lateralline {command}`" in committed
