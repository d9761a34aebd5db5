"""numpydoc docstrings on the public API (python-control's docstrings_test is the model):
every public function and class has a docstring with an Examples section, every parameter of
a public function or method is documented, and every Examples section runs (doctest)."""

import dataclasses
import doctest
import importlib
import inspect
import pkgutil
import re

import pytest

import ridebands

MODULES = sorted({"ridebands"} | {m.name for m in pkgutil.walk_packages(
    ridebands.__path__, "ridebands.") if m.name.split(".")[-1] not in ("__main__",)
    and not m.name.split(".")[-1].startswith("_")})


def _public(mod):
    for name in getattr(mod, "__all__", []):
        obj = getattr(mod, name, None)
        if (inspect.isfunction(obj) or inspect.isclass(obj)) and \
                getattr(obj, "__module__", "").startswith("ridebands") and \
                obj.__module__ == mod.__name__:
            yield name, obj


def _documented(doc: str) -> set[str]:
    """Parameter names listed in the Parameters section of a numpydoc docstring."""
    m = re.search(r"Parameters\n\s*-{4,}\n(.*?)(\n\s*(Returns|Yields|Raises|Examples|Notes|"
                  r"Attributes|See Also)\n\s*-{4,}|\Z)", doc, re.S)
    if not m:
        return set()
    names = set()
    for line in m.group(1).splitlines():
        mm = re.match(r"^\s{0,8}(\*{0,2}[A-Za-z_][\w, *]*?)\s*(:|$)", line)
        if mm and not line.startswith(" " * 9):
            for part in mm.group(1).split(","):
                names.add(part.strip().lstrip("*"))
    return names


def _params(fn):
    try:
        sig = inspect.signature(fn)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls")
            and p.kind not in (p.VAR_POSITIONAL,)]


CASES = [(m, n) for m in MODULES for n, _ in _public(importlib.import_module(m))]


def test_there_is_a_public_api():
    assert len(CASES) > 100


@pytest.mark.parametrize("module,name", CASES, ids=[f"{m}.{n}" for m, n in CASES])
def test_public_objects_have_numpydoc_with_examples(module, name):
    obj = getattr(importlib.import_module(module), name)
    doc = inspect.getdoc(obj) or ""
    assert doc, f"{module}.{name} has no docstring"
    assert re.search(r"\nExamples\n-{4,}\n", doc), f"{module}.{name}: no Examples section"
    targets = [obj] if inspect.isfunction(obj) else []
    if inspect.isclass(obj):
        # a class documents its constructor's parameters in the class docstring
        init_params = [p for p in _params(obj.__init__) if p != "kwargs"] \
            if "__init__" in obj.__dict__ else []
        dataclass_fields = [f.name for f in dataclasses.fields(obj)] \
            if dataclasses.is_dataclass(obj) else []  # ClassVars are no parameters
        want = set(init_params or dataclass_fields)
        have = _documented(doc) | {name.strip() for names in re.findall(
            r"^(\w[\w, ]*?) :", doc, re.M) for name in names.split(",")}
        missing = want - have
        assert not missing, f"{module}.{name}: undocumented parameters {sorted(missing)}"
        for mname, meth in obj.__dict__.items():
            if inspect.isfunction(meth) and not mname.startswith("_"):
                targets.append(meth)
    for fn in targets:
        params = [p for p in _params(fn) if p != "kwargs"]
        if not params:
            continue
        fdoc = inspect.getdoc(fn) or ""
        missing = set(params) - _documented(fdoc)
        assert not missing, f"{module}.{name}.{fn.__name__}: undocumented {sorted(missing)}"


@pytest.mark.parametrize("module", MODULES)
def test_doctests_run(module, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    mod = importlib.import_module(module)
    res = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE,
                          verbose=False)
    assert res.failed == 0, f"{module}: {res.failed} of {res.attempted} doctests failed"
