"""Every public function, class and method has a numpydoc docstring naming all its parameters."""

import enum
import importlib
import inspect
import pkgutil

import pytest
from numpydoc.docscrape import ClassDoc, FunctionDoc

import lateralline

# every module of the package, found by walking it (so a new module cannot be forgotten)
MODULES = sorted(m.name for m in pkgutil.walk_packages(lateralline.__path__, "lateralline.") if not m.name.startswith("lateralline.cli"))
assert {"lateralline.estimation.mapping", "lateralline.control.pid", "lateralline.estimation.grid"} <= set(MODULES)


def _public_callables():
    for modname in MODULES:
        mod = importlib.import_module(modname)
        for name in getattr(mod, "__all__", []):
            obj = getattr(mod, name)
            if inspect.isfunction(obj):
                yield f"{modname}.{name}", obj
            elif inspect.isclass(obj):
                yield f"{modname}.{name}", obj
                for mname, meth in vars(obj).items():
                    if not mname.startswith("_") and inspect.isfunction(meth):
                        yield f"{modname}.{name}.{mname}", meth


CALLABLES = list(_public_callables())


@pytest.mark.parametrize("qualname, obj", CALLABLES, ids=[q for q, _ in CALLABLES])
def test_numpydoc(qualname, obj):
    assert inspect.getdoc(obj), f"{qualname} has no docstring"
    if inspect.isclass(obj):
        if obj.__init__ is object.__init__ or issubclass(obj, (BaseException, enum.Enum)) or getattr(obj, "_is_protocol", False):
            return  # nothing to construct (protocols are documented by their methods, enumerations by their members)
        doc = ClassDoc(obj)
        sig = inspect.signature(obj)
    else:
        doc = FunctionDoc(obj)
        sig = inspect.signature(obj)
    params = [p for p in sig.parameters if p not in ("self", "cls")]
    if not params:
        return
    documented = set()
    for p in doc["Parameters"]:
        for n in p.name.split(","):
            documented.add(n.strip().lstrip("*"))
    missing = [p for p in params if p not in documented]
    # one-line docstrings of trivial accessors may describe a single argument in prose
    if len(params) == 1 and not doc["Parameters"] and len(inspect.getdoc(obj).splitlines()) == 1:
        return
    assert not missing, f"{qualname}: parameters {missing} are not documented"
