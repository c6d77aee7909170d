"""The package's layout is its architecture: stages import only earlier stages, numerics no file formats, the top level stays light."""

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import lateralline

SRC = Path(lateralline.__file__).parent

#: The stages in the order the data flows; a module may import its own stage and earlier ones only.
LAYERS = [
    ("errors", "version", "_docstrings"),
    ("constants", "checks"),
    ("scenario",),
    ("bodies",),
    ("flow",),
    ("pod",),
    ("sensors",),
    ("estimation",),
    ("placement", "control"),
    ("io",),
    ("cfd",),  # runs external programs (OpenFOAM, gmsh) and writes case files: after io (its readers, atomic writes), before offline
    ("offline",),
    ("studies",),
    ("viz",),
    ("cli",),
]
RANK = {stage: i for i, stages in enumerate(LAYERS) for stage in stages}
#: Libraries of files, pictures and the command line, which the numerical stages never import.
FRONT_END_LIBRARIES = ("xarray", "h5netcdf", "h5py", "netCDF4", "matplotlib", "typer", "tqdm", "meshio", "scipy.io")
NUMERICS = {s for s in RANK if RANK[s] <= RANK["control"]}


def _modules():
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        yield ".".join(["lateralline", *parts]), path


def _imports(name, path):
    """Absolute names of the lateralline modules (and other libraries) a module imports, anywhere in it."""
    package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module
            out.append(target)
            if node.module is None or node.level:  # "from . import x": x may be a module
                out += [f"{target}.{a.name}" for a in node.names]
    return out


def _stage(module):
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


MODULES = dict(_modules())
GRAPH = {name: [m for m in _imports(name, path) if m.startswith("lateralline")] for name, path in MODULES.items()}


@pytest.mark.parametrize("name", [n for n in MODULES if n != "lateralline"])
def test_stages_import_only_earlier_stages(name):
    own = _stage(name)
    assert own in RANK, f"{name} is in no stage: add its folder to LAYERS"
    for target in GRAPH[name]:
        stage = _stage(target)
        if stage is None:
            continue  # the top-level facade (the version)
        if target == "lateralline" or stage == own:
            continue
        assert RANK[stage] < RANK[own], f"{name} imports {target}: stage {stage!r} does not come before {own!r}"


@pytest.mark.parametrize("name", sorted(n for n in MODULES if _stage(n) in NUMERICS))
def test_numerics_import_no_files_pictures_or_cli(name):
    for target in _imports(name, MODULES[name]):
        assert not any(target == lib or target.startswith(lib + ".") for lib in FRONT_END_LIBRARIES), f"{name} imports {target}"


def test_no_import_cycles():
    """Depth-first search over the module-level and function-level imports of every module."""
    known = set(MODULES)

    def resolve(target):
        while target not in known and "." in target:
            target = target.rsplit(".", 1)[0]
        return target if target in known else None

    edges = {n: {resolve(t) for t in GRAPH[n]} - {None, n, "lateralline"} for n in MODULES}
    # a package's __init__ re-exports its own modules: that is not a cycle
    edges = {n: {t for t in ts if not t.startswith(n + ".")} for n, ts in edges.items()}
    state, stack = {}, []

    def visit(n):
        state[n] = "open"
        stack.append(n)
        for t in sorted(edges[n]):
            if state.get(t) == "open":
                raise AssertionError("import cycle: " + " -> ".join(stack[stack.index(t):] + [t]))
            elif t not in state:
                visit(t)
        stack.pop()
        state[n] = "done"

    for n in sorted(MODULES):
        if n not in state:
            visit(n)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_stay_small(name):
    lines = MODULES[name].read_text().count("\n")
    assert lines <= 500, f"{name} has {lines} lines: split it"


def test_import_lateralline_is_light():
    code = "import lateralline, sys; print(sorted(m for m in ('xarray', 'matplotlib', 'typer', 'h5py', 'scipy') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", out


def test_the_workflow_api_resolves():
    for name in lateralline.__all__:
        assert getattr(lateralline, name) is not None, name
    with pytest.raises(AttributeError):
        lateralline.no_such_name
