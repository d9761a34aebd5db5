"""One vocabulary (#23): no retired name in a public signature, the old names still working
for one release (with a DeprecationWarning), and the glossary of docs/architecture.md naming
every word the API uses for them."""

import dataclasses
import importlib
import inspect
import pkgutil
from pathlib import Path

import numpy as np
import pytest

import ridebands as rb
from ridebands.checks import RETIRED_NAMES, renamed

#: where a retired word means something else (not a vehicle, realisations or design weights)
ALLOWED = {("ridebands.stochastic.EvolutionarySpectrum", "weights"):
           "quadrature weights of the spectrum's frequency grid"}


def _public():
    """(qualified name, callable or dataclass) of every public object of the package."""
    seen = set()
    for m in pkgutil.walk_packages(rb.__path__, "ridebands."):
        if m.name.endswith("__main__"):
            continue
        mod = importlib.import_module(m.name)
        for name in getattr(mod, "__all__", ()):
            obj = getattr(mod, name, None)
            if obj is None or id(obj) in seen:
                continue
            seen.add(id(obj))
            qual = f"{getattr(obj, '__module__', m.name)}.{name}"
            yield qual, obj
            if inspect.isclass(obj):
                for k, v in inspect.getmembers(obj):
                    if not k.startswith("_") and (inspect.isfunction(v) or inspect.ismethod(v)):
                        yield f"{qual}.{k}", v


def _retired_in(qual, obj):
    names = set()
    try:
        names |= set(inspect.signature(obj).parameters)
    except (TypeError, ValueError):
        pass
    if inspect.isclass(obj) and dataclasses.is_dataclass(obj):
        names |= {f.name for f in dataclasses.fields(obj)}
    owner = qual.rsplit(".", 1)[0]
    return sorted(n for n in names & set(RETIRED_NAMES)
                  if (qual, n) not in ALLOWED and (owner, n) not in ALLOWED)


def test_no_retired_name_in_a_public_signature():
    bad = {q: r for q, o in _public() if (r := _retired_in(q, o))}
    assert not bad, bad
    assert len(list(_public())) > 150  # the walk sees the package


def test_the_vocabulary_test_sees_a_retired_name():
    def design_x(car, *, weights=None, n_runs=1):
        return car

    @dataclasses.dataclass
    class Result:
        runs: int

    assert _retired_in("m.design_x", design_x) == ["car", "weights"]
    assert _retired_in("m.Result", Result) == ["runs"]
    assert _retired_in("ridebands.stochastic.EvolutionarySpectrum",
                       rb.stochastic.EvolutionarySpectrum) == []


@pytest.mark.parametrize("call_old, call_new", [
    (lambda: rb.vehicle_model(car=rb.QuarterCar()).A, lambda: rb.vehicle_model(rb.QuarterCar()).A),
    (lambda: rb.ISORoad("C").profile(50.0, n_realisations=2).n_runs,
     lambda: rb.ISORoad("C").profile(50.0, n_runs=2).n_runs),
    (lambda: rb.synthesis.design_lqr(car=rb.QuarterCar(), report_band=(2.0, 5.0)).K,
     lambda: rb.synthesis.design_lqr(vehicle=rb.QuarterCar(), report_band_hz=(2.0, 5.0)).K),
    (lambda: rb.synthesis.design("lqr", rb.QuarterCar(), weights={"force": 0.3}).K,
     lambda: rb.synthesis.design("lqr", rb.QuarterCar(), lqr_weights={"force": 0.3}).K),
])
def test_old_names_work_for_one_release_with_a_warning(call_old, call_new):
    with pytest.warns(DeprecationWarning, match="is now called"):
        old = call_old()
    new = call_new()
    np.testing.assert_array_equal(np.asarray(old), np.asarray(new))


def test_an_old_and_a_new_name_together_are_refused():
    @renamed(car="vehicle")
    def f(vehicle=None):
        return vehicle

    with pytest.raises(rb.errors.ParameterTypeError, match="only one of 'vehicle'"):
        f(vehicle=1, car=2)


def test_the_glossary_names_every_word():
    text = (Path(__file__).parent.parent / "docs" / "architecture.md").read_text()
    glossary = text[text.index("## Glossary"):]
    for old, new in RETIRED_NAMES.items():
        assert f"`{old}`" in glossary, old
        for word in new.split(" or "):
            assert f"`{word}`" in glossary, word
    for word in ("`sys`", "`P`", "`band_hz`"):
        assert word in glossary


def test_old_attribute_names_warn_and_give_the_new_value():
    road = rb.ISORoad("C").profile(40.0, n_runs=2)
    law = rb.semiactive.Skyhook(rb.QuarterCar())
    for obj, old, new in ((road, "n_realisations", "n_runs"), (law, "car", "vehicle")):
        with pytest.warns(DeprecationWarning, match="is now called"):
            value = getattr(obj, old)
        assert value == getattr(obj, new)


def test_a_retired_name_beside_its_new_name_is_refused_everywhere():
    with pytest.raises(rb.errors.ParameterTypeError, match="only one of"):
        rb.synthesis.design_lqr(rb.HalfCar(), car=rb.HalfCar())  # new by position
    with pytest.raises(rb.errors.ParameterTypeError, match="only one of"):
        rb.synthesis.design("lqr", rb.QuarterCar(), weights={"force": 0.3},
                            lqr_weights={"force": 0.2})
