"""The method registry (#23): python-control's ``kwargs_test`` rule — for every method, the
options the registry declares are exactly the keywords its design function takes, each is
passed through, and any other keyword is an error naming the method and its options."""

import dataclasses
import inspect
import pickle

import numpy as np
import pytest

import ridebands as rb
from ridebands.errors import LimitViolation, ParameterTypeError
from ridebands.synthesis import REGISTRY, DesignContext, design
from ridebands.synthesis.methods import Method
from ridebands.synthesis.verify import Verification

#: every keyword some method takes: each is refused by the methods that do not take it
ALL_OPTIONS = sorted({o for m in REGISTRY.values() for o in m.options})


def mismatch(entry: Method) -> set:
    """The keywords on which the registry and the function disagree: the function's keywords
    (its vehicle and constraints apart) against the options, the band keyword, the fixed
    keywords and those declared not taken."""
    sig = inspect.signature(entry.function)
    kws = {n for n, p in list(sig.parameters.items())[2:]
           if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}
    declared = set(entry.options) | set(entry.fixed) | set(entry.not_taken) \
        | ({entry.band} if entry.band else set())
    return kws ^ declared


@pytest.mark.parametrize("name", list(REGISTRY))
def test_options_are_the_functions_keywords(name):
    entry = REGISTRY[name]
    assert not mismatch(entry), mismatch(entry)
    # the declared sets do not overlap (an option is not also fixed or not taken)
    assert not set(entry.options) & (set(entry.fixed) | set(entry.not_taken))
    assert entry.band not in entry.options


def test_the_meta_test_fails_on_an_ignored_or_missing_option():
    """The checker is not vacuous: an option the function does not have, and a keyword of
    the function the registry forgets, are both seen."""
    lqr = REGISTRY["lqr"]
    assert mismatch(dataclasses.replace(lqr, options=(*lqr.options, "road"))) == {"road"}
    assert mismatch(dataclasses.replace(lqr, options=("check",),
                                        context={"check": "check"})) == {"lqr_weights"}


@pytest.mark.parametrize("name", list(REGISTRY))
def test_any_other_keyword_is_an_error(name):
    """Refused before any design work: the message names the method and its options."""
    entry = REGISTRY[name]
    ctx = DesignContext(rb.QuarterCar())
    for bad in ["not_an_option"] + [o for o in ALL_OPTIONS if o not in entry.options]:
        with pytest.raises(ParameterTypeError, match=rf"^{bad}: .*'{name}'") as e:
            design(name, ctx, **{bad: 1.0})
        assert ", ".join(entry.options) in str(e.value)


@pytest.mark.parametrize("name", list(REGISTRY))
def test_every_option_and_context_field_reaches_the_function(name, monkeypatch):
    """Each option given is passed as given; without it, the context's field is; the band
    goes to the declared keyword."""
    seen = []
    entry = REGISTRY[name]
    monkeypatch.setitem(REGISTRY, name, dataclasses.replace(
        entry, function=lambda car, c, **kw: seen.append((car, c, kw)) or "made"))
    ctx = DesignContext(rb.QuarterCar(m_s=300.0), rb.synthesis.Constraints(stroke=0.05),
                        band_hz=(1.0, 2.5), speed=13.0, road="D", speed_range=(2.0, 9.0),
                        motion=rb.ConstantSpeed(9.0), delay="pade",
                        actuator=rb.synthesis.Actuator(33.0),
                        sensors=rb.synthesis.Sensors(body_accel=0.03),
                        payload=rb.synthesis.Payload(0.1), lqr_weights={"force": 0.2},
                        comfort_weights=rb.synthesis.ComfortWeights(pitch=3.0))
    assert design(name, ctx) == "made"
    car, c, kw = seen.pop()
    assert car is ctx.vehicle and c is ctx.constraints
    for k, src in entry.context.items():
        want = src(ctx) if callable(src) else getattr(ctx, src)
        assert kw[k] == want, k
    if entry.band:
        assert kw[entry.band] == (1.0, 2.5)
    assert set(kw) == set(entry.context) | set(entry.fixed) | ({entry.band} - {None})
    sentinels = {o: object() for o in entry.options}
    design(name, ctx, **sentinels)
    _, _, kw = seen.pop()
    assert all(kw[o] is s for o, s in sentinels.items())


def test_the_preview_bank_speeds_come_from_the_context():
    ctx = DesignContext(rb.HalfCar(), speed_range=(5.0, 20.0))
    bank = design("preview", ctx, dx=0.1, speeds=[10.0, 20.0])
    assert [b.speed for b in bank] == [10.0, 20.0]
    assert ctx.preview_speeds(4) == [5.0, 10.0, 15.0, 20.0]
    with pytest.raises(rb.ParameterError, match="speeds"):
        design("preview", DesignContext(rb.HalfCar()), dx=0.1)  # no speed range, no speeds


def test_ignored_options_of_earlier_versions_now_raise():
    """The issue's case: these options did nothing to an LQR design."""
    car = rb.QuarterCar()
    with pytest.raises(ParameterTypeError, match="actuator.*'lqr'"):
        design("lqr", car, actuator=rb.synthesis.Actuator(1.0))
    with pytest.raises(ParameterTypeError, match="payload"):
        design("lqr", car, payload=rb.synthesis.Payload(0.3))
    with pytest.raises(ParameterTypeError, match="road"):
        design("lqr", car, road="H")
    with pytest.raises(ParameterTypeError, match="band_hz.*'scheduled'"):
        design("scheduled", car, band_hz=(1.0, 3.0))
    with pytest.raises(ParameterTypeError, match="constraints"):
        design("lqr", DesignContext(car), rb.synthesis.Constraints())


def test_the_old_call_builds_the_default_context():
    car = rb.QuarterCar()
    old = design("lqr", car, rb.synthesis.Constraints(force=2000.0), band_hz=(1.0, 3.0))
    new = design("lqr", DesignContext(car, rb.synthesis.Constraints(force=2000.0),
                                      band_hz=(1.0, 3.0)))
    direct = rb.synthesis.design_lqr(car, rb.synthesis.Constraints(force=2000.0),
                                     report_band_hz=(1.0, 3.0))
    np.testing.assert_allclose(old.K, new.K, rtol=1e-12)
    np.testing.assert_allclose(old.K, direct.K, rtol=1e-12)
    assert old.band_hz == (1.0, 3.0) and old.verification == direct.verification


def test_ideal_and_buildable():
    assert REGISTRY["preview"].ideal and REGISTRY["lqr"].ideal
    assert REGISTRY["h2-of"].buildable and REGISTRY["robust"].buildable
    assert rb.synthesis.IDEAL_METHODS == ("lqr", "hinf", "ffhinf", "scheduled", "h2")
    assert "preview" in REGISTRY and "preview" not in rb.synthesis.METHODS


def test_verification_is_typed_and_the_old_mapping_is_read_only():
    sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0)
    d = design("lqr", sc.design_context(band_hz=(1.0, 3.0)))
    v = d.verification
    assert isinstance(v, Verification) and v.within_limits is True
    assert v.band_peak <= v.hinf * (1 + 1e-9) and v.max_real_eig < 0
    assert d.verified["band_peak"] == v.band_peak and set(d.verified) == set(v.to_dict())
    assert set(v.to_dict()) == {"max_real_eig", "band_peak", "band_peak_hz",
                                "passive_band_peak", "hinf", "gramian_bound_ratio",
                                "time_domain", "stroke_peak_m", "tire_load_ratio_peak",
                                "force_peak_n"}
    with pytest.raises(TypeError):
        d.verified["band_peak"] = 0.0
    assert Verification.from_dict(v.to_dict()) == v
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.hinf = 1.0


def test_a_broken_limit_carries_its_design_through_pickling():
    """A design that breaks its limits on the scenario (a 5 mm stroke limit on a class E road:
    the energy bound tightened twice, then the last design raised with the error)."""
    sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0, road_class="E",
                     constraints=rb.synthesis.Constraints(stroke=0.005))
    with pytest.raises(LimitViolation) as e:
        design("lqr", sc.design_context(band_hz=(1.0, 3.0)))
    err = e.value
    assert err.design is not None and err.design.method == "lqr"
    v = err.design.verification
    assert v.within_limits is False and "stroke" in v.broken
    assert v.stroke_peak_m == pytest.approx(err.broken["stroke"][0])
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is LimitViolation and str(back) == str(err)
    assert back.broken == err.broken and back.peaks == err.peaks
    np.testing.assert_array_equal(back.design.K, err.design.K)
    assert back.design.verification == v
    # a LimitViolation made without a design pickles with None
    assert pickle.loads(pickle.dumps(LimitViolation("x", {"force": (3.0, 2.0)}))).design is None


def test_a_registered_method_is_dispatched_and_a_duplicate_refused(monkeypatch):
    from ridebands.synthesis import methods

    monkeypatch.setattr(methods, "REGISTRY", dict(REGISTRY))

    def design_zero(car, constraints, *, report_band=(4.0, 7.0), check=None):
        return ("zero", car.kind, report_band, check)

    methods.register_method(Method("zero", design_zero, ("check",), {"check": "check"},
                                   band="report_band"))
    assert design("zero", rb.QuarterCar(), band_hz=(1.0, 2.0)) == \
        ("zero", "quarter", (1.0, 2.0), None)
    assert not mismatch(methods.REGISTRY["zero"])
    with pytest.raises(rb.ParameterError, match="zero"):
        methods.register_method(Method("zero", design_zero, ()))
    with pytest.raises(rb.ParameterError, match="context"):
        Method("bad", design_zero, (), {"check": "check"})


@pytest.mark.parametrize("name", list(REGISTRY))
def test_each_method_returns_what_it_declares_with_its_typed_details(name):
    """#23: a method's result is the type the registry declares and its per-method results
    the declared frozen dataclass (``Design.details``), filled (``to_dict()`` not empty and
    part of the design's JSON); the preview bank declares none."""
    from ridebands.synthesis.details import DesignDetails

    entry = REGISTRY[name]
    sc = rb.Scenario(vehicle=rb.QuarterCar() if name != "preview" else rb.HalfCar(),
                     duration=2.0)
    opts = {"speeds": [10.0, 20.0]} if name in ("scheduled", "preview") else {}
    if name == "passive-opt":
        opts["max_evaluations"] = 8
    d = design(name, sc.design_context(band_hz=(1.0, 3.0), check=None), **opts)
    assert isinstance(d, entry.returns)
    if entry.details is None:
        assert name == "preview" and not hasattr(d, "details")
        return
    assert issubclass(entry.details, DesignDetails) and type(d.details) is entry.details
    filled = d.details.to_dict()
    j = d.to_dict()
    assert filled and all(j[k] == v for k, v in filled.items()), name  # the JSON has each
