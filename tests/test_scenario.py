import pytest

import ridebands as rb
from ridebands.errors import ConfigError
from ridebands.motion import SpeedTable
from ridebands.scenario import Scenario


def test_defaults_are_the_paper_case():
    sc = Scenario()
    assert sc.road_class == "C" and sc.seed == 0 and sc.duration == 14.0 and sc.fs == 1000.0
    assert sc.motion.s(14.0) == pytest.approx(196.0)
    assert sc.time_grid().size == 14001
    assert Scenario.from_dict(sc.to_dict()).to_dict() == sc.to_dict()


def test_full_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text("""
[vehicle]
m_c = 700.0
[road]
class = "b"
seed = 3
[motion]
kind = "table"
t = [0.0, 5.0, 10.0]
v = [10.0, 20.0, 15.0]
[simulation]
duration = 8.0
fs = 500.0
delay = "pade"
[constraints]
stroke = 0.1
[controllers]
methods = ["passive", "lqr"]
band = [1.0, 6.0]
""")
    sc = Scenario.from_toml(p)
    assert sc.vehicle.m_c == 700.0 and sc.road_class == "B" and sc.seed == 3
    assert isinstance(sc.motion, SpeedTable) and sc.delay == "pade"
    assert sc.constraints == rb.synthesis.Constraints(stroke=0.1)
    assert sc.controllers == {"methods": ["passive", "lqr"], "band": [1.0, 6.0],
                              "robust_refine": False}


@pytest.mark.parametrize("text,key", [
    ("[vehicle]\nmass = 1.0\n", "vehicle.mass"),
    ("[roads]\nclass = 'C'\n", "roads"),
    ("[road]\nclass = 'Z'\n", "road.class"),
    ("[simulation]\nduration = 0.0\n", "simulation.duration"),
    ("[simulation]\nfs = -1\n", "simulation.fs"),
    ("[motion]\nkind = 'constant_speed'\na = 1.0\n", "motion.a"),
    ("[motion]\nkind = 'table'\nt = [0, 2, 1]\nv = [1, 1, 1]\n", "motion.t[2]"),
    ("[vehicle]\nm_c = -5.0\n", "vehicle.m_c"),
    ("[controllers]\nband = [5.0, 2.0]\n", "controllers.band"),
    ("[constraints]\nforce = 0\n", "constraints.force"),
])
def test_bad_files_name_the_key(tmp_path, text, key):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ConfigError) as e:
        Scenario.from_toml(p)
    assert e.value.field == key, str(e.value)


def test_vehicle_kinds_and_roundtrip(tmp_path):
    for kind, cls in (("quarter", rb.QuarterCar), ("full", rb.FullCar)):
        p = tmp_path / f"{kind}.toml"
        p.write_text(f"[vehicle]\nkind = '{kind}'\n[road]\ncoherence = 0.5\n")
        sc = Scenario.from_toml(p)
        assert isinstance(sc.vehicle, cls) and sc.road.coherence == 0.5
        assert Scenario.from_dict(sc.to_dict()) == sc
    full = Scenario(vehicle=rb.FullCar())
    w = full.wheel_inputs()
    assert w.wheels.names == ("fl", "fr", "rl", "rr")
    assert w.profile.tracks == (0.75, -0.75)


def test_check_runs_on_the_scenario():
    sc = Scenario(road_class="E", seed=3, vehicle=rb.HalfCar(a=0.9, b=1.1))
    c = sc.check()
    assert "class E" in c.label and "seed 3" in c.label
    assert c.inputs.wheels.wheelbase == pytest.approx(2.0)
    assert c.timepts.size == 14001


@pytest.mark.parametrize("table", ["vehicle", "road", "motion", "simulation", "constraints",
                                   "actuator", "sensors", "payload", "semiactive"])
def test_every_table_refuses_an_unknown_key_by_one_rule(table):
    """#23: one config reader — every table's unknown key is the same ConfigError, naming the
    key's TOML path and the keys the table takes."""
    from ridebands.errors import ConfigError

    with pytest.raises(ConfigError) as e:
        Scenario.from_dict({table: {"no_such_key": 1.0}})
    msg = str(e.value)
    assert msg.startswith(f"{table}.no_such_key = 1") and f"a known key of [{table}]: " in msg


@pytest.mark.parametrize("text, path", [("[actuator]\ndelay = 5.0\n", "actuator.delay"),
                                        ("[vehicle]\nm_c = -3.0\n", "vehicle.m_c"),
                                        ("[constraints]\nstroke = 0.0\n", "constraints.stroke"),
                                        ("[semiactive]\nc_min = -1.0\n", "semiactive.c_min"),
                                        ("[payload]\nmass = 2.0\n", "payload.mass")])
def test_a_models_parameter_error_is_named_by_its_toml_path(tmp_path, text, path):
    """The models validate their arguments (ParameterError, knowing nothing of files); the
    config reader names the key by its path in the file."""
    from ridebands.errors import ConfigError

    f = tmp_path / "s.toml"
    f.write_text(text)
    with pytest.raises(ConfigError) as e:
        Scenario.from_toml(f)
    assert str(e.value).startswith(path + " = "), e.value


# -- design weights from the scenario file (#26) ---------------------------------------------

_WEIGHTS_CASE = """
[vehicle]
kind = "quarter"
[simulation]
duration = 2.0
fs = 500.0
[controllers]
methods = ["passive", "lqr", "h2-of"]
band = [1.0, 3.0]
[weights.lqr]
stroke = 4.0
pitch = 2.0
[weights.comfort]
stroke = 1.5
command = 0.05
"""


@pytest.fixture
def made(monkeypatch):
    """Every controller the registry's ``lqr`` and ``h2-of`` entries make, with the weights
    they were handed."""
    import dataclasses

    from ridebands.synthesis import REGISTRY

    out = []
    for method in ("lqr", "h2-of"):
        entry = REGISTRY[method]

        def record(car, c, _fn=entry.function, _m=method, **kw):
            d = _fn(car, c, **kw)
            out.append((_m, kw.get("weights"), d.controller))
            return d

        monkeypatch.setitem(REGISTRY, method, dataclasses.replace(entry, function=record))
    return out


def _gains_equal(K1, K2):
    import numpy as np

    for M in ("A", "B", "C", "D"):
        a, b = np.asarray(getattr(K1, M)), np.asarray(getattr(K2, M))
        if a.shape != b.shape or not np.allclose(a, b, rtol=1e-8,
                                                 atol=1e-8 * max(np.abs(a).max(initial=0), 1)):
            return False
    return True


def test_toml_weights_reach_the_cli_design_and_a_sweep_case_alike(tmp_path, made):
    from ridebands.cli import main
    from ridebands.sweep import run_case
    from ridebands.synthesis import ComfortWeights, design

    cfg = tmp_path / "w.toml"
    cfg.write_text(_WEIGHTS_CASE)
    sc = Scenario.from_toml(cfg)
    assert sc.lqr_weights == {"pitch": 2.0, "roll": 0.5, "stroke": 4.0, "load": 1.0,
                              "force": 0.1}
    assert sc.comfort_weights == ComfortWeights(stroke=1.5, command=0.05)
    for method in ("lqr", "h2-of"):
        assert main(["design", "--method", method, "--config", str(cfg),
                     "--out", str(tmp_path / method)]) == 0
        row = run_case(Scenario.from_toml(cfg).to_dict(), {"controller": method})
        assert row["status"] == "ok", row["error"]
    by_door = {}
    for method, weights, K in made:
        by_door.setdefault(method, []).append((weights, K))
    made.clear()
    # the independent reference: the weights handed to design() by hand, on a context that
    # does not come from the file
    plain = Scenario(vehicle=rb.QuarterCar(), duration=2.0, fs=500.0)
    ctx = plain.design_context(band_hz=(1.0, 3.0))
    ref = {"lqr": design("lqr", ctx.replace(lqr_weights={"stroke": 4.0, "pitch": 2.0})),
           "h2-of": design("h2-of", ctx.replace(
               comfort_weights=ComfortWeights(stroke=1.5, command=0.05)))}
    default = {m: design(m, ctx) for m in ("lqr", "h2-of")}
    for method in ("lqr", "h2-of"):
        (w_cli, K_cli), (w_sweep, K_sweep) = by_door[method]
        assert w_cli == w_sweep
        assert _gains_equal(K_cli, ref[method].controller), method
        assert _gains_equal(K_sweep, ref[method].controller), method
        # and the weight matters: the default weights give another controller
        assert not _gains_equal(K_cli, default[method].controller), method
    assert ref["lqr"].details.lqr_weights["stroke"] == 4.0


@pytest.mark.parametrize("text, key", [
    ("[weights.lqr]\npich = 2.0\n", "weights.lqr.pich"),
    ("[weights.lqr]\nforce = 0.0\n", "weights.lqr.force"),
    ("[weights.comfort]\nstroke = -1.0\n", "weights.comfort.stroke"),
    ("[weights.comfort]\ncrest = \"3\"\n", "weights.comfort.crest"),
    ("[weights.comfort]\nload_ratio = 1.0\n", "weights.comfort.load_ratio"),
    ("[weights]\nhinf = {gamma = 1.0}\n", "weights.hinf"),
    ("[weights]\nlqr = 2.0\n", "weights.lqr"),
])
def test_bad_weights_are_refused_naming_the_key(tmp_path, text, key):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(text)
    with pytest.raises(ConfigError) as e:
        Scenario.from_toml(cfg)
    assert e.value.field == key
    # the scenario as a Python object is checked the same way
    if key.startswith("weights.lqr."):
        with pytest.raises(ConfigError):
            Scenario(lqr_weights={key.rsplit(".", 1)[1]: 0.0})


def test_weights_round_trip_and_default_to_the_designs_defaults():
    from ridebands.synthesis import DEFAULT_LQR_WEIGHTS, ComfortWeights

    sc = Scenario()
    assert sc.lqr_weights == DEFAULT_LQR_WEIGHTS and sc.comfort_weights == ComfortWeights()
    w = Scenario.from_dict({"weights": {"comfort": {"pitch": 2.5}}})
    assert Scenario.from_dict(w.to_dict()) == w
    assert w.design_context(band_hz=(4.0, 7.0)).comfort_weights.pitch == 2.5


def test_robust_refine_goes_from_the_table_to_the_design(tmp_path):
    """``[controllers] robust_refine = true`` reaches design_robust(refine=True) through the
    design context, on a non-default quarter car (the refinement's record is in the details);
    not a bool is refused with the field's name; left out, the LQG design is not refined."""
    from ridebands.synthesis import design

    base = {"vehicle": {"kind": "quarter", "m_s": 360.0}, "road": {"class": "B", "seed": 2},
            "simulation": {"duration": 2.0}}
    on = Scenario.from_dict({**base, "controllers": {"robust_refine": True}})
    assert on.design_context().robust_refine and on.to_dict()["controllers"]["robust_refine"]
    d = design("robust", on.design_context())
    assert d.details.refinement is not None and "kept" in d.details.refinement
    off = Scenario.from_dict(base)
    assert "robust_refine" not in off.to_dict()["controllers"]
    # a [controllers] table without methods keeps the default methods (it gave all twelve)
    assert on.controllers["methods"] == off.controllers["methods"] == list(
        rb.scenario.DEFAULT_METHODS)
    assert design("robust", off.design_context()).details.refinement is None
    with pytest.raises(ConfigError, match="controllers.robust_refine"):
        Scenario.from_dict({**base, "controllers": {"robust_refine": "yes"}})
