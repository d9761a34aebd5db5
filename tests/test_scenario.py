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
    assert sc.controllers == {"methods": ["passive", "lqr"], "band": [1.0, 6.0]}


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
