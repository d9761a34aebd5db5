"""The house: a layer imports only the layers at or below it (docs/architecture.md), and
``import ridebands as rb`` gives what the README uses."""

import ast
import pathlib

import numpy as np
import pytest

import ridebands as rb

SRC = pathlib.Path(rb.__file__).parent

#: the layers of docs/architecture.md (module → layer); a layer imports only layers <= its own
LAYERS = {
    "errors": 1, "checks": 1, "config": 1, "files": 1, "parallel": 1, "processes": 1,
    "vehicles": 2, "road": 2, "motion": 2, "comfort": 2,
    "excitation": 3, "nonlinear": 3,
    "ptim": 4, "simulation": 4, "response": 4, "nonlinear_sim": 4,
    "nonlinear_car": 4, "nonlinear_step": 4, "nonlinear_events": 4, "semiactive": 4,
    "stochastic": 5, "nonlinear_stats": 5, "timefreq": 5, "beam": 5, "plotting": 5,
    "synthesis": 6,
    "scenario": 7, "study": 7, "sweep": 7, "paper": 7, "analyses": 7, "cache": 7,
    "budget": 7,
    "report": 8, "cli": 8, "__main__": 8,
}


def _module_of(path: pathlib.Path) -> str:
    rel = path.relative_to(SRC).with_suffix("")
    return rel.parts[0]


def _imports(path: pathlib.Path, text: str | None = None):
    """Every ridebands module a file imports (at module level or inside functions)."""
    tree = ast.parse(path.read_text() if text is None else text)
    pkg = list(path.relative_to(SRC).parent.parts)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)] if node.level > 1 else pkg
                target = base + (node.module.split(".") if node.module else [])
                if not target:  # from . import x
                    for alias in node.names:
                        yield alias.name, node.lineno
                else:
                    yield target[0], node.lineno
            elif node.module and node.module.split(".")[0] == "ridebands":
                parts = node.module.split(".")
                yield (parts[1] if len(parts) > 1 else None), node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                parts = alias.name.split(".")
                if parts[0] == "ridebands" and len(parts) > 1:
                    yield parts[1], node.lineno


def test_every_module_has_a_layer():
    modules = {_module_of(p) for p in SRC.rglob("*.py") if p.name != "__init__.py"
               or p.parent != SRC}
    assert modules <= set(LAYERS), modules - set(LAYERS)


def test_no_upward_import():
    """docs/architecture.md: models → inputs → integration → analysis → synthesis → jobs →
    surfaces; nothing imports upwards (lazy imports inside functions included)."""
    bad = []
    for path in SRC.rglob("*.py"):
        if path == SRC / "__init__.py":
            continue
        src = _module_of(path)
        for target, line in _imports(path):
            if target is None or target not in LAYERS:
                continue
            if LAYERS[target] > LAYERS[src]:
                bad.append(f"{path.relative_to(SRC)}:{line} ({src}, layer {LAYERS[src]}) "
                           f"imports {target} (layer {LAYERS[target]})")
    assert not bad, "\n".join(bad)


def test_the_upward_check_can_fail():
    """The checker sees an upward import when there is one (it is not vacuous)."""
    f = SRC / "road.py"
    text = f.read_text() + "\n\ndef _bad():\n    from .study import run_study  # noqa\n"
    found = [t for t, _ in _imports(f, text)]
    assert "study" in found and LAYERS["study"] > LAYERS["road"]
    g = SRC / "synthesis" / "engine" / "classic.py"
    found = [t for t, _ in _imports(g, g.read_text() + "\nfrom ...report import x  # noqa\n")]
    assert "report" in found


def test_rb_gives_what_the_readme_uses():
    for name in ("stochastic", "synthesis", "comfort", "timefreq", "Scenario", "simulate",
                 "simulate_ensemble", "half_car_model", "HalfCar", "QuarterCar", "FullCar",
                 "ConstantAcceleration", "RoadProfile", "ISORoad", "wheel_inputs",
                 "road_system", "simulation", "vehicles"):
        assert getattr(rb, name) is not None, name
    assert rb.simulation.min_sampling_rate(rb.half_car_model()) > 80  # the module, not shadowed
    assert callable(rb.simulate)
    for name in rb.__all__:
        assert hasattr(rb, name), name
    for hidden in ("Scaled", "scale_plant", "solve"):
        assert hidden not in rb.__all__ and hidden not in rb.synthesis.__all__
    assert "weighted_rms" in rb.stochastic.__all__ and "weighted_system" in rb.stochastic.__all__


def test_architecture_page_lists_every_module():
    """docs/architecture.md's table has a row naming every module (by its path, or by its file
    name in a row of its folder; the vehicle models by their room ``vehicles/``)."""
    import re

    page = (pathlib.Path(__file__).parent.parent / "docs" / "architecture.md").read_text()
    rows = [r for r in page.splitlines() if r.startswith("| `")]
    names = [set(re.findall(r"`([^`]+)`", r.split("|")[1])) for r in rows]
    missing = []
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC).as_posix()
        if path.name == "__init__.py" and rel != "synthesis/engine/__init__.py":
            continue
        folder = rel.rsplit("/", 1)[0] + "/" if "/" in rel else ""
        ok = any(rel in cell or (path.name in cell and any(c.startswith(folder) for c in cell))
                 for cell in names)
        if not ok and folder == "vehicles/" and path.name in ("quarter.py", "half.py",
                                                              "full.py", "_base.py"):
            ok = any("vehicles/" in cell for cell in names)
        if not ok:
            missing.append(rel)
    assert not missing, missing


def test_every_command_is_parse_one_call_write_in_15_lines():
    """#23: a command of the command line parses, makes one library call and writes or
    prints; its work lives in the library (at most 15 lines of body, the lazy imports and
    the docstring apart)."""
    import ast

    tree = ast.parse((SRC / "cli.py").read_text())
    long = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef) and node.name.lstrip("_").startswith("cmd_"):
            body = [b for b in node.body[1 if ast.get_docstring(node) else 0:]
                    if not isinstance(b, ast.Import | ast.ImportFrom)]
            n = node.end_lineno - body[0].lineno + 1
            if n > 15:
                long[node.name] = n
    assert not long, long
    assert sum(1 for n in tree.body if isinstance(n, ast.FunctionDef)
               and n.name.startswith("cmd_")) >= 9


def test_one_plotting_rule():
    """#23, python-control's rule: every public ``plot_*`` of plotting.py takes ``ax`` as a
    keyword-only argument (and draws on the caller's axes); no other module makes a figure
    (``plt.figure``, ``plt.subplots``, ``Figure(…)``, ``fig.subplots``, ``add_subplot``,
    ``add_axes``, ``twinx``) — the result methods, the sweep and the report delegate."""
    import inspect

    import matplotlib.pyplot as plt

    from ridebands import plotting

    public = [n for n in dir(plotting) if n.startswith("plot_")]
    assert len(public) >= 17, public
    for name in public:
        p = inspect.signature(getattr(plotting, name)).parameters.get("ax")
        assert p is not None and p.kind is p.KEYWORD_ONLY and p.default is None, name
        assert name in plotting.__all__, name
    # each draws on the caller's axes: no new figure (plot_poles and plot_band, one panel)
    fig, ax = plt.subplots()
    n = len(plt.get_fignums())
    out = plotting.plot_poles({"passive": np.array([-1 + 6j, -1 - 6j])}, ax=ax)
    assert out == (fig, ax) and len(plt.get_fignums()) == n and ax.get_xlabel()
    t = np.linspace(0.0, 1.0, 1001)
    r = rb.simulate(rb.half_car_model(), t, np.zeros((2, t.size)))
    with pytest.raises(rb.errors.ParameterError, match="ax"):  # 2 panels, 1 axes
        plotting.plot_body_response(r, outputs=("z_c_ddot", "phi_c_ddot"), ax=ax)
    plt.close("all")

    bad = [f"{path.relative_to(SRC)}:{line} {name}" for path in sorted(SRC.rglob("*.py"))
           if path != SRC / "plotting.py" for line, name in _figure_makers(path.read_text())]
    assert not bad, bad


_MAKERS = {"figure", "subplots", "Figure", "subplot_mosaic", "add_subplot", "add_axes",
           "twinx", "twiny", "add_gridspec"}


def _figure_makers(text: str):
    """(line, name) of every call in ``text`` that makes a figure or axes."""
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", None)
            if name in _MAKERS:
                yield node.lineno, name


def test_the_plotting_rule_check_can_fail():
    """The figure scan sees a figure made outside plotting.py (it is not vacuous), and sees
    the ones plotting.py makes."""
    found = list(_figure_makers((SRC / "sweep.py").read_text()
                                + "\ndef _bad():\n    import matplotlib.pyplot as plt\n"
                                  "    return plt.subplots()\n"))
    assert [n for _, n in found] == ["subplots"]
    assert {n for _, n in _figure_makers((SRC / "plotting.py").read_text())} >= {
        "figure", "subplots", "add_subplot", "twinx"}
