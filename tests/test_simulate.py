"""simulate(): names, multi-trace batches, the two model forms agree, bad input."""

import control
import matplotlib.pyplot as plt
import numpy as np
import pytest

import ridebands as rb
from ridebands.scenario import Scenario


@pytest.fixture(scope="module")
def paper():
    sc = Scenario()
    return sc, sc.wheel_inputs(), sc.time_grid()


def test_paper_case_response_is_named_and_plots(paper):
    sc, w, t = paper
    sys = rb.half_car_model(sc.vehicle)
    r = rb.simulate(sys, w, t)
    assert isinstance(r, control.TimeResponseData)
    assert list(r.output_labels) == list(sys.output_labels)
    assert list(r.state_labels) == list(sys.state_labels)
    assert r.outputs.shape == (6, t.size)
    assert sc.motion.s(t[-1]) == pytest.approx(196.0) and sc.motion.v(t[-1]) == 28.0
    cp = r.plot()
    plt.close("all")
    assert cp is not None
    # the input trace is the wheel inputs sampled on t
    np.testing.assert_allclose(r.inputs, w.displacement(t), rtol=1e-14)


def test_displacement_and_velocity_forms_agree(paper):
    """The same physics two ways: road heights into the paper's form, road velocities into
    the synthesis form. Body accelerations, deflections and tire loads must coincide."""
    sc, w, t = paper
    rd = rb.simulate(rb.half_car_model(sc.vehicle), w, t)
    rv = rb.simulate(rb.half_car_model(sc.vehicle, road_input="velocity"), w, t)
    for k in range(6):
        scale = np.abs(rd.outputs[k]).max()
        assert np.max(np.abs(rv.outputs[k] - rd.outputs[k])) < 1e-5 * scale


def test_linear_method_equals_forced_response(paper):
    sc, w, t = paper
    sys = rb.half_car_model(sc.vehicle)
    u = w.sample(t)
    r = rb.simulate(sys, u, t, x0=None)
    ref = control.forced_response(sys, t, u)
    assert np.linalg.norm(r.outputs - ref.outputs) / np.linalg.norm(ref.outputs) < 1e-9


def test_equilibrium_start_has_no_transient(paper):
    sc, w, t = paper
    sys = rb.half_car_model(sc.vehicle)
    r = rb.simulate(sys, w, t)
    # at rest on the road: no acceleration and no dynamic load at t = 0
    np.testing.assert_allclose(r.outputs[[0, 1, 4, 5], 0], 0.0, atol=1e-9)


def test_batch_is_multi_trace_and_equals_single(paper):
    sc, _, t = paper
    prof = sc.road_profile(n_realisations=3)
    w = rb.wheel_inputs(prof, sc.motion, sc.vehicle.wheelbase)
    sys = rb.half_car_model(sc.vehicle)
    r = rb.simulate(sys, w, t[:3001])
    assert r.outputs.shape == (6, 3, 3001) and r.ntraces == 3
    single = rb.simulate(sys, rb.wheel_inputs(prof.realisation(2), sc.motion, 2.8), t[:3001])
    np.testing.assert_allclose(r.outputs[:, 2], single.outputs, rtol=0,
                               atol=1e-12 * np.abs(single.outputs).max())


def test_actuated_model_gets_zero_forces(paper):
    sc, w, t = paper
    r1 = rb.simulate(rb.half_car_model(sc.vehicle, actuators=True), w, t[:2001])
    r0 = rb.simulate(rb.half_car_model(sc.vehicle), w, t[:2001])
    np.testing.assert_allclose(r1.outputs, r0.outputs, rtol=0, atol=1e-12)


def test_bad_input(paper):
    sc, w, t = paper
    sys = rb.half_car_model()
    with pytest.raises(rb.SimulationError) as e:
        rb.simulate(sys, w, np.arange(0, 2, 1 / 50.0))  # 50 Hz < 10 x 8.54 Hz
    assert e.value.field == "fs" and "85" in str(e.value)
    with pytest.raises(rb.ParameterError, match="method"):
        rb.simulate(sys, w.sample(t), t, method="gl3")
    with pytest.raises(rb.SimulationError, match="inputs"):
        rb.simulate(sys, np.zeros((3, t.size)), t)
    with pytest.raises(rb.ParameterError, match="sys"):
        rb.simulate("car", w, t)


def test_ensemble_equals_single_runs_and_is_chunk_independent():
    sc = Scenario(duration=3.0)
    sys = rb.half_car_model(sc.vehicle)
    t = sc.time_grid()
    a = rb.simulate_ensemble(sys, sc, 5, outputs=["z_c_ddot", "tire_r"], chunk=2)
    b = rb.simulate_ensemble(sys, sc, 5, outputs=["z_c_ddot", "tire_r"], chunk=5, method="gl3")
    assert a.outputs.shape == (2, 5, t.size)
    for j in (0, 4):
        prof = sc.road_profile().__class__.iso8608("C", float(sc.motion.s(3.0)) + 1.0, seed=0,
                                                   x_start=-(2.8 + 2.2), first=j)
        ref = rb.simulate(sys, sc.wheel_inputs(prof), t, method="linear")
        np.testing.assert_allclose(a.outputs[0, j], ref.outputs[0], rtol=0,
                                   atol=1e-12 * np.abs(ref.outputs[0]).max())
        # GL3 and linear differ only by the linear interpolation of the input
        assert np.max(np.abs(b.outputs[0, j] - a.outputs[0, j])) < 1e-2 * np.abs(
            ref.outputs[0]).max()
    with pytest.raises(rb.ParameterError, match="outputs"):
        rb.simulate_ensemble(sys, sc, 2, outputs=["nope"])
    with pytest.raises(rb.ParameterError, match="n_runs"):
        rb.simulate_ensemble(sys, sc, 0)


def test_product_gl3_agrees_on_the_half_car(paper):
    """For the half-car (|λ|Δt <= 0.06 at 1 kHz) both GL3 forms agree to rounding."""
    sc, w, t = paper
    sys = rb.half_car_model(sc.vehicle)
    a = rb.simulate(sys, w, t[:4001])
    b = rb.simulate(sys, w, t[:4001], gl3_form="product")
    assert np.max(np.abs(a.outputs - b.outputs)) < 1e-6 * np.abs(a.outputs).max()
    with pytest.raises(rb.ParameterError, match="gl3_form"):
        rb.simulate(sys, w, t[:100], gl3_form="simpson")
