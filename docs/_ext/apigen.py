"""Generate the API reference: one page per stage of lateralline, walked from the package itself.

Every top-level module and subpackage of ``lateralline`` gets ``api/<name>.rst``:
its docstring, a summary table of its ``__all__`` and the documentation of each
name (names another stage defines and re-exports are linked to where they are
documented). A new module or subpackage appears without editing anything here;
only its place in the stage layers of pyproject.toml (the import-linter contract ``stages``)
may need adding, otherwise it is listed after the known stages.
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
from pathlib import Path


def _layers():
    """The stages in the order the data flows: the import-linter ``stages`` contract of pyproject.toml, reversed."""
    import tomllib

    config = tomllib.loads((Path(__file__).resolve().parents[2] / "pyproject.toml").read_text())
    (stages,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["id"] == "stages"]
    return [name.strip() for layer in reversed(stages["layers"]) for name in layer.split(":")]


#: the stages in the order the data flows
ORDER = _layers()


def stages():
    """Names of the top-level modules and subpackages of lateralline, in data-flow order."""
    import lateralline

    found = [m.name for m in pkgutil.iter_modules(lateralline.__path__) if not m.name.startswith("_")]
    return sorted(found, key=lambda n: (ORDER.index(n) if n in ORDER else len(ORDER), n))


def owner(obj, default):
    """The stage module (``lateralline.<stage>``) that defines ``obj``; ``default`` for plain data."""
    mod = getattr(obj, "__module__", None) if (inspect.isclass(obj) or inspect.isroutine(obj)) else None
    if not mod or not mod.startswith("lateralline."):
        return default
    return ".".join(mod.split(".")[:2])


def documented_as(modname, name):
    """Where the API reference documents ``modname.name``: its own page or the stage that defines it."""
    mod = importlib.import_module(modname)
    home = owner(getattr(mod, name), modname)
    if home != modname and name in getattr(importlib.import_module(home), "__all__", []):
        return f"{home}.{name}"
    return f"{modname}.{name}"


def _plain_instance(obj):
    """An instance of a non-builtin class without a docstring of its own (autodoc would show its class's)."""
    kind = type(obj)
    return kind.__module__ != "builtins" and getattr(obj, "__doc__", None) == getattr(kind, "__doc__", None)


def _directive(obj):
    if inspect.isclass(obj) and issubclass(obj, BaseException):
        return "autoexception", []
    if inspect.isclass(obj):
        return "autoclass", [":members:", ":show-inheritance:"]
    if inspect.isroutine(obj):
        return "autofunction", []
    return "autodata", [":no-value:"] if len(repr(obj)) > 60 else []


def _title(text):
    return [text, "=" * len(text), ""]


def _submodules(mod):
    if not hasattr(mod, "__path__"):
        return []
    out = []
    for info in pkgutil.iter_modules(mod.__path__):
        sub = importlib.import_module(f"{mod.__name__}.{info.name}")
        first = (inspect.getdoc(sub) or "").strip().split("\n\n")[0].replace("\n", " ")
        out.append(f"- ``{sub.__name__}``: {first}" if first else f"- ``{sub.__name__}``")
    return out


def stage_page(name):
    """reStructuredText of the page of ``lateralline.<name>``."""
    modname = f"lateralline.{name}"
    mod = importlib.import_module(modname)
    public = list(getattr(mod, "__all__", []))
    own = [n for n in public if documented_as(modname, n) == f"{modname}.{n}"]
    lines = _title(f"``{modname}``") + [f".. automodule:: {modname}", "   :no-members:", "", f".. currentmodule:: {modname}", ""]
    if own:
        lines += [".. autosummary::", "   :nosignatures:", ""] + [f"   {n}" for n in own] + [""]
    moved = [n for n in public if n not in own]
    if moved:
        lines += ["Also exported here: " + ", ".join(f":py:obj:`~{documented_as(modname, n)}`" for n in moved) + ".", ""]
    subs = _submodules(mod)
    if subs:
        lines += [".. rubric:: Modules", ""] + subs + [""]
    for n in own:
        obj = getattr(mod, n)
        if not (inspect.isclass(obj) or inspect.isroutine(obj)) and _plain_instance(obj):
            kind = type(obj)
            lines += [f".. py:data:: {n}", "", f"   An instance of ``{kind.__module__}.{kind.__qualname__}``.", ""]
            continue
        directive, options = _directive(obj)
        lines += [f".. {directive}:: {n}"] + [f"   {o}" for o in options] + [""]
    return "\n".join(lines)


def top_page():
    """The page of the workflow API (``lateralline`` itself): links to where each name is documented."""
    import lateralline

    lines = _title("``lateralline``") + [".. automodule:: lateralline", "   :no-members:", "", ".. list-table::", "   :header-rows: 1", "",
                                           "   * - name", "     - documented in"]
    api = getattr(lateralline, "_API", {})
    for n in lateralline.__all__:
        stage = api.get(n) or owner(getattr(lateralline, n), "lateralline.errors").split(".")[-1]
        if n == "__version__":
            stage = "version"
        target = documented_as(f"lateralline.{stage}", n)
        lines += [f"   * - ``lateralline.{n}``", f"     - :py:obj:`{target}`"]
    return "\n".join(lines) + "\n"


def index_page(names):
    lines = _title("API reference") + [
        "Generated from the code: one page per stage, in the order the data flows (each stage imports only",
        "earlier ones). Every name a stage exports (its ``__all__``) is documented on its page;",
        "``tests/test_api_reference.py`` checks that none is missing.", "",
        ".. toctree::", "   :maxdepth: 1", "", "   lateralline"] + [f"   {n}" for n in names]
    return "\n".join(lines) + "\n"


def _write(path, text):
    if not path.is_file() or path.read_text(encoding="utf-8") != text:
        path.write_text(text, encoding="utf-8")


def generate(outdir):
    """Write ``index.rst``, ``lateralline.rst`` and one page per stage into ``outdir``; remove stale pages."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    names = stages()
    pages = {"index.rst": index_page(names), "lateralline.rst": top_page()}
    pages.update({f"{n}.rst": stage_page(n) for n in names})
    for stale in {p.name for p in outdir.glob("*.rst")} - set(pages):
        (outdir / stale).unlink()
    for fname, text in pages.items():
        _write(outdir / fname, text)
    return sorted(pages)


def _on_builder_inited(app):
    generate(Path(app.srcdir) / "api")


def setup(app):
    app.connect("builder-inited", _on_builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
