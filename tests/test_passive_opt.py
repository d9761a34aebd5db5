"""passive-opt: the best passive suspension within the limits (#28), checked against an
independent scan of the exact a_v and the time-domain limits on a non-default case."""

import numpy as np
import pytest

import ridebands as rb
from ridebands import comfort, stochastic
from ridebands.errors import ParameterError, ParameterTypeError
from ridebands.scenario import Scenario
from ridebands.synthesis import design, design_passive_opt


def _a_v(car, motion, road, t):
    sys = rb.vehicle_model(car, road_input="velocity")
    return stochastic.comfort_value(sys, comfort.seat_axes(car), road, motion, t)["a_v"]


def test_the_tuned_damper_is_the_scan_minimum_on_a_quarter_car():
    """Without limits the tuned c_s is where the exact a_v of a dense independent scan is
    lowest (the scan's own resolution: 4 % steps in c_s)."""
    car, motion = rb.QuarterCar(m_s=380.0, c_s=2400.0), rb.ConstantSpeed(15.0)
    d = design_passive_opt(car, motion=motion, road="D")
    t = np.linspace(0.0, 14.0, 36)
    factors = np.exp(np.linspace(np.log(0.2), np.log(5.0), 83))
    scan = [_a_v(car.replace(c_s=car.c_s * f), motion, "D", t) for f in factors]
    best = factors[int(np.argmin(scan))]
    assert d.details.factors["c_s"] == pytest.approx(best, rel=0.05)
    assert d.details.a_v <= min(scan) * (1 + 1e-3)
    assert d.details.a_v < d.details.a_v_start
    assert d.vehicle.c_s == pytest.approx(car.c_s * d.details.factors["c_s"])
    # the closed loop is the tuned car: same transfer as its model, no force
    G = rb.vehicle_model(d.vehicle, road_input="velocity")
    s = 2j * np.pi * 1.3
    assert np.allclose(d.closed_loop[["z_s_ddot"], ["q_dot"]](s), G[["z_s_ddot"], ["q_dot"]](s))


@pytest.mark.slow
def test_the_tuned_half_car_holds_its_limits_on_a_non_default_case():
    """Class D, seed 5, from 5 m/s at 1.5 m/s², a 3 cm stroke limit: the tuned car holds
    every limit on the realisation (simulated here) and beats the starting car's a_v."""
    car = rb.HalfCar(m_c=620.0, c_f=1100.0, c_r=1300.0)
    sc = Scenario(vehicle=car, road_class="D", seed=5, duration=6.0,
                  motion=rb.ConstantAcceleration(1.5, v0=5.0),
                  constraints=rb.synthesis.Constraints(stroke=0.03))
    chk = sc.check()
    d = design("passive-opt", car, sc.constraints, check=chk, **sc.design_options("passive-opt"))
    r = rb.simulate(rb.vehicle_model(d.vehicle, road_input="velocity"), chk.timepts,
                    chk.inputs)
    lab = list(r.output_labels)
    stroke = max(np.abs(r.outputs[lab.index(k)]).max() for k in ("defl_f", "defl_r"))
    assert stroke <= 0.03
    assert d.verified["stroke_peak_m"] == pytest.approx(stroke, rel=1e-9)
    ratio = max(np.abs(r.outputs[lab.index(f"tire_{w}")]).max() / L
                for w, L in zip("fr", car.static_tire_loads, strict=True))
    assert ratio <= 1.0
    r0 = rb.simulate(rb.vehicle_model(car, road_input="velocity"), chk.timepts, chk.inputs)
    stroke0 = max(np.abs(r0.outputs[lab.index(k)]).max() for k in ("defl_f", "defl_r"))
    if stroke0 <= 0.03:  # the starting car holds the limit: the tuned one is better
        assert d.details.a_v < d.details.a_v_start
    else:  # it breaks it: stiffer dampers bring the car inside, at a price in a_v
        assert sum(d.details.factors.values()) > 2.0
    # a small step from the optimum along each factor breaks a limit or raises a_v
    t = np.linspace(0.0, 6.0, 36)
    a_opt = _a_v(d.vehicle, sc.motion, sc.road, t)
    for name in ("c_f", "c_r"):
        for f in (0.9, 1.1):
            v = d.vehicle.replace(**{name: getattr(d.vehicle, name) * f})
            rv = rb.simulate(rb.vehicle_model(v, road_input="velocity"), chk.timepts,
                             chk.inputs)
            sv = max(np.abs(rv.outputs[lab.index(k)]).max() for k in ("defl_f", "defl_r"))
            assert sv > 0.03 * 0.998 or _a_v(v, sc.motion, sc.road, t) >= a_opt * (1 - 2e-3)


def test_passive_opt_options_are_checked():
    car = rb.QuarterCar()
    with pytest.raises(ParameterError, match="motion"):
        design_passive_opt(car)
    with pytest.raises(ParameterError, match="bounds"):
        design_passive_opt(car, motion=rb.ConstantSpeed(10.0), bounds=(1.5, 3.0))
    with pytest.raises(ParameterTypeError, match="motion.*'lqr'"):
        design("lqr", car, motion=rb.ConstantSpeed(10.0))
    with pytest.raises(ParameterError, match="c_s"):
        design_passive_opt(car.replace(c_s=0.0), motion=rb.ConstantSpeed(10.0))
