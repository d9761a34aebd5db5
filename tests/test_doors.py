"""One way through (#23): the four doors to a design — ``ridebands design``, ``ridebands bode``,
a sweep case and the study — give the same controller for a scenario whose blocks are not the
defaults, and a sweep over the actuator's bandwidth changes an ``h2-of`` row."""

import dataclasses

import numpy as np
import pytest

import ridebands as rb
from ridebands.cli import main
from ridebands.sweep import run_case
from ridebands.synthesis import REGISTRY

#: a non-default case: its own quarter car, actuator, sensors, payload and speed history
BASE = {
    "vehicle": {"kind": "quarter", "m_s": 300.0, "k_s": 18000.0, "c_s": 1200.0},
    "road": {"class": "D", "seed": 4},
    "motion": {"kind": "constant_acceleration", "a": 1.0, "v0": 6.0},
    "simulation": {"duration": 3.0, "fs": 500.0},
    "controllers": {"methods": ["passive", "h2-of"], "band": [1.0, 3.0]},
    "actuator": {"bandwidth": 30.0, "delay": 0.004},
    "sensors": {"body_accel": 0.03, "deflection": 1e-3, "wheel_accel": 0.05},
    "payload": {"mass": 0.1},
}


def _toml(d: dict) -> str:
    def value(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)
    return "\n".join(f"[{t}]\n" + "\n".join(f"{k} = {value(v)}" for k, v in kv.items())
                     for t, kv in d.items()) + "\n"


@pytest.fixture
def recorded(monkeypatch):
    """The controllers the registry's ``h2-of`` entry makes, in order."""
    out = []
    entry = REGISTRY["h2-of"]

    def record(car, c, **kw):
        d = entry.function(car, c, **kw)
        out.append(d.controller)
        return d

    monkeypatch.setitem(REGISTRY, "h2-of", dataclasses.replace(entry, function=record))
    return out


def _same(K1, K2):
    for M in ("A", "B", "C", "D"):
        a, b = np.asarray(getattr(K1, M)), np.asarray(getattr(K2, M))
        assert a.shape == b.shape, M
        np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(np.abs(a).max(), 1.0),
                                   err_msg=M)


def test_four_doors_give_the_same_controller(tmp_path, recorded, capsys):
    cfg = tmp_path / "car.toml"
    cfg.write_text(_toml(BASE))
    sc = rb.Scenario.from_toml(cfg)
    assert sc.design_speed == pytest.approx(9.0) and sc.actuator.bandwidth == 30.0

    assert main(["design", "--method", "h2-of", "--config", str(cfg),
                 "--out", str(tmp_path / "design")]) == 0
    assert main(["bode", "--controller", "h2-of", "--config", str(cfg),
                 "--out", str(tmp_path / "bode")]) == 0
    row = run_case(BASE, {"controller": "h2-of"})
    assert row["status"] == "ok", row["error"]
    cli_design, cli_bode, sweep_case = recorded
    recorded.clear()
    study = rb.run_study(sc, methods=["h2-of"]).designs["h2-of"].controller
    direct = rb.synthesis.design("h2-of", sc.design_context()).controller
    # the controller measures the scenario's sensors (wheel accelerometers included)
    assert direct.input_labels == ["acc_m", "defl_m", "wacc_m"]
    for K in (cli_design, cli_bode, sweep_case, study):
        _same(K, direct)
    # and the blocks matter: the default scenario of the same car gives another controller
    plain = rb.synthesis.design("h2-of", rb.Scenario(vehicle=sc.vehicle, duration=3.0,
                                                     fs=500.0).design_context(
        band_hz=(1.0, 3.0))).controller
    assert plain.input_labels != direct.input_labels or plain.nstates != direct.nstates \
        or not np.allclose(np.asarray(plain.D), np.asarray(direct.D))


def test_a_sweep_over_the_actuator_bandwidth_changes_the_rows():
    base = {k: v for k, v in BASE.items() if k not in ("actuator",)}
    rows = [run_case(base, {"actuator.bandwidth": bw, "controller": "h2-of"})
            for bw in (20.0, 200.0)]
    assert all(r["status"] == "ok" for r in rows), [r["error"] for r in rows]
    for key in ("a_w", "force_peak_n", "stroke_peak_m"):
        assert rows[0][key] != pytest.approx(rows[1][key], rel=1e-6), key
