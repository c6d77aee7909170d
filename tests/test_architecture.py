"""The package's layout is its architecture: the import-linter contracts of pyproject.toml (stages import only earlier
stages, numerics no file formats, no cycles), small modules, and a light top level."""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import lateralline

SRC = Path(lateralline.__file__).parent
ROOT = Path(__file__).resolve().parents[1]
NUMERICS = (
    "errors.py",
    "version.py",
    "_docstrings.py",
    "constants.py",
    "checks.py",
    "scenario",
    "bodies",
    "flow",
    "pod",
    "sensors",
    "estimation",
    "placement",
    "control",
)


def _lint_imports(package_parent, cwd):
    """Run ``lint-imports`` (import-linter) on the lateralline found in ``package_parent``, with ROOT's contracts."""
    exe = Path(sys.executable).with_name("lint-imports")
    cmd = [
        str(exe) if exe.exists() else shutil.which("lint-imports"),
        "--no-cache",
        "--no-logo",
        str(ROOT / "pyproject.toml"),
    ]
    env = {"PATH": str(Path(sys.executable).parent), "PYTHONPATH": str(package_parent), "PYTHONIOENCODING": "utf-8"}
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, env=env)


def test_import_contracts_are_kept():
    """The stage layers, the numerics' forbidden libraries and the acyclic packages hold for the source tree."""
    out = _lint_imports(SRC.parent, ROOT)
    assert out.returncode == 0, out.stdout + out.stderr
    assert "3 kept, 0 broken" in out.stdout, out.stdout


PLANTS = {
    "upward import": (
        "flow/potential.py",
        "from lateralline.viz import common as _planted\n",
        "lateralline.flow.potential -> lateralline.viz.common",
    ),
    "front-end library in numerics": (
        "pod/decompose.py",
        "import matplotlib as _planted\n",
        "lateralline.pod.decompose -> matplotlib",
    ),
    "cycle": (
        "estimation/base.py",
        "from . import kalman as _planted\n",
        "No cycles are allowed in lateralline.estimation.",
    ),
}


@pytest.mark.parametrize("plant", sorted(PLANTS))
def test_a_planted_violation_breaks_a_contract(plant, tmp_path):
    """A temporary copy of the package with one planted import: lint-imports fails and names the import."""
    rel, line, shown = PLANTS[plant]
    shutil.copytree(SRC, tmp_path / "lateralline", ignore=shutil.ignore_patterns("__pycache__", "data"))
    target = tmp_path / "lateralline" / rel
    target.write_text(target.read_text() + "\n" + line)
    out = _lint_imports(tmp_path, tmp_path)
    assert out.returncode == 1, out.stdout + out.stderr
    assert "BROKEN" in out.stdout and shown in out.stdout, out.stdout


def test_numerics_never_import_scipy_io():
    """import-linter sees external packages at the top level only (``scipy``): scipy.io is checked in the text."""
    files = [p for n in NUMERICS for p in ([SRC / n] if n.endswith(".py") else sorted((SRC / n).rglob("*.py")))]
    pattern = re.compile(r"^\s*(import scipy\.io|from scipy\.io\b|from scipy import .*\bio\b)", re.M)
    assert len(files) > 30
    found = [str(p.relative_to(SRC)) for p in files if pattern.search(p.read_text())]
    assert found == [], found


@pytest.mark.parametrize("path", sorted(SRC.rglob("*.py")), ids=lambda p: str(p.relative_to(SRC)))
def test_modules_stay_small(path):
    lines = path.read_text().count("\n")
    assert lines <= 500, f"{path.relative_to(SRC)} has {lines} lines: split it"


def test_import_lateralline_is_light():
    code = "import lateralline, sys; print(sorted(m for m in ('xarray', 'matplotlib', 'typer', 'h5py', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", out


def test_the_workflow_api_resolves():
    for name in lateralline.__all__:
        assert getattr(lateralline, name) is not None, name
    with pytest.raises(AttributeError):
        _ = lateralline.no_such_name
