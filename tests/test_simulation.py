"""simulate() and simulate_ensemble(): python-control's argument order, names, multi-trace
batches, the two model forms agree, the road as a time-varying python-control system."""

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
    r = rb.simulate(sys, t, w)
    assert isinstance(r, control.TimeResponseData)
    assert list(r.output_labels) == list(sys.output_labels)
    assert list(r.state_labels) == list(sys.state_labels)
    assert r.outputs.shape == (6, t.size)
    assert sc.motion.s(t[-1]) == pytest.approx(196.0) and sc.motion.v(t[-1]) == 28.0
    cp = r.plot()
    plt.close("all")
    assert cp is not None
    np.testing.assert_allclose(r.inputs, w.displacement(t), rtol=1e-14)


def test_argument_order_and_aliases(paper):
    """(sys, timepts, inputs) as in control.forced_response; x0 and return_x accepted as
    aliases of initial_state and return_states; both at once is an error."""
    sc, w, t = paper
    sys = rb.half_car_model()
    u = w.sample(t[:2001])
    a = rb.simulate(sys, t[:2001], u, initial_state=None, return_states=False)
    b = rb.simulate(sys, t[:2001], u, x0=None, return_x=False)
    np.testing.assert_array_equal(a.outputs, b.outputs)
    assert a.return_x is False and a.nstates == 0
    with pytest.raises(TypeError, match="alias"):
        rb.simulate(sys, t[:10], u[:, :10], initial_state=None, x0=None)
    with pytest.raises(TypeError, match="unexpected"):
        rb.simulate(sys, t[:10], u[:, :10], X0=None)
    with pytest.raises(TypeError):
        rb.simulate(sys, t[:10], u[:, :10], "equilibrium")  # options are keyword-only


def test_displacement_and_velocity_forms_agree(paper):
    """The same physics two ways: road heights into the paper's form, road velocities into
    the synthesis form. Body accelerations, deflections and tire loads must coincide."""
    sc, w, t = paper
    rd = rb.simulate(rb.half_car_model(sc.vehicle), t, w)
    rv = rb.simulate(rb.half_car_model(sc.vehicle, road_input="velocity"), t, w)
    for k in range(6):
        scale = np.abs(rd.outputs[k]).max()
        assert np.max(np.abs(rv.outputs[k] - rd.outputs[k])) < 1e-5 * scale


def test_linear_method_equals_forced_response(paper):
    sc, w, t = paper
    sys = rb.half_car_model(sc.vehicle)
    u = w.sample(t)
    r = rb.simulate(sys, t, u, initial_state=None)
    ref = control.forced_response(sys, t, u)
    assert np.linalg.norm(r.outputs - ref.outputs) / np.linalg.norm(ref.outputs) < 1e-9


def test_equilibrium_start_has_no_transient(paper):
    sc, w, t = paper
    r = rb.simulate(rb.half_car_model(sc.vehicle), t, w)
    np.testing.assert_allclose(r.outputs[[0, 1, 4, 5], 0], 0.0, atol=1e-9)


def test_batch_is_multi_trace_and_equals_single(paper):
    sc, _, t = paper
    prof = sc.road_profile(n_runs=3)
    w = rb.wheel_inputs(prof, sc.motion, sc.vehicle)
    sys = rb.half_car_model(sc.vehicle)
    r = rb.simulate(sys, t[:3001], w)
    assert r.outputs.shape == (6, 3, 3001) and r.ntraces == 3
    single = rb.simulate(sys, t[:3001], rb.wheel_inputs(prof.realisation(2), sc.motion, 2.8))
    np.testing.assert_allclose(r.outputs[:, 2], single.outputs, rtol=0,
                               atol=1e-12 * np.abs(single.outputs).max())


def test_actuated_model_gets_zero_forces(paper):
    sc, w, t = paper
    r1 = rb.simulate(rb.half_car_model(sc.vehicle, actuators=True), t[:2001], w)
    r0 = rb.simulate(rb.half_car_model(sc.vehicle), t[:2001], w)
    np.testing.assert_allclose(r1.outputs, r0.outputs, rtol=0, atol=1e-12)


def test_full_car_equals_forced_response():
    """The 7-DOF car over a two-track class D road from rest: PTIM (linear form) equals
    control.forced_response on the same samples."""
    car = rb.FullCar()
    sc = Scenario(vehicle=car, road_class="D", seed=4, duration=4.0)
    t = sc.time_grid()
    w = sc.wheel_inputs()
    sys = rb.full_car_model(car)
    u = w.sample(t)
    r = rb.simulate(sys, t, u, initial_state=None)
    ref = control.forced_response(sys, t, u)
    assert np.linalg.norm(r.outputs - ref.outputs) / np.linalg.norm(ref.outputs) < 1e-9


def test_bad_input(paper):
    sc, w, t = paper
    sys = rb.half_car_model()
    with pytest.raises(rb.SimulationError) as e:
        rb.simulate(sys, np.arange(0, 2, 1 / 50.0), w)  # 50 Hz < 10 x 8.54 Hz
    assert e.value.field == "fs" and "85" in str(e.value)
    with pytest.raises(rb.ParameterError, match="method"):
        rb.simulate(sys, t, w.sample(t), method="gl3")
    with pytest.raises(rb.SimulationError, match="inputs"):
        rb.simulate(sys, t, np.zeros((3, t.size)))
    with pytest.raises(rb.ParameterTypeError, match="sys"):
        rb.simulate("car", t, w)
    with pytest.raises(rb.ParameterError, match="initial_state"):
        rb.simulate(sys, t[:10], np.zeros((2, 10)), initial_state=np.full(8, np.nan))
    with pytest.raises(rb.ParameterError, match="timepts"):
        rb.simulate(sys, [0.0, np.nan], np.zeros((2, 2)))


def test_memory_is_estimated_before_allocating(monkeypatch):
    """A grid that cannot fit is refused with the estimate and the limit, not a MemoryError
    deep in numpy."""
    monkeypatch.setenv("RIDEBANDS_MAX_MEMORY", str(50e6))
    with pytest.raises(rb.ResourceError, match="MB"):
        Scenario(duration=14.0, fs=1e6).time_grid()
    t = np.linspace(0, 1.0, 1000001)
    with pytest.raises(rb.ResourceError, match="simulate"):
        rb.simulate(rb.half_car_model(), t, lambda tt: np.zeros((2, np.size(tt))))


def test_ensemble_equals_single_runs_and_is_chunk_independent():
    sc = Scenario(duration=3.0, seed=7)
    sys = rb.half_car_model(sc.vehicle)
    t = sc.time_grid()
    inputs = sc.random_inputs()
    a = rb.simulate_ensemble(sys, t, inputs, n_runs=5, outputs=["z_c_ddot", "tire_r"], chunk=2)
    b = rb.simulate_ensemble(sys, t, inputs, n_runs=5, outputs=["z_c_ddot", "tire_r"],
                             chunk=5, method="gl3")
    assert a.outputs.shape == (2, 5, t.size)
    for j in (0, 4):
        prof = rb.RoadProfile.iso8608("C", float(sc.motion.s(3.0)) + 1.0, seed=7,
                                      x_start=-(2.8 + 2.2), first=j)
        ref = rb.simulate(sys, t, sc.wheel_inputs(prof), method="linear")
        np.testing.assert_allclose(a.outputs[0, j], ref.outputs[0], rtol=0,
                                   atol=1e-12 * np.abs(ref.outputs[0]).max())
        # GL3 and linear differ only by the linear interpolation of the input
        assert np.max(np.abs(b.outputs[0, j] - a.outputs[0, j])) < 1e-2 * np.abs(
            ref.outputs[0]).max()
    with pytest.raises(rb.ParameterError, match="outputs"):
        rb.simulate_ensemble(sys, t, inputs, n_runs=2, outputs=["nope"])
    with pytest.raises(rb.ParameterError, match="n_runs"):
        rb.simulate_ensemble(sys, t, inputs, n_runs=0)
    with pytest.raises(rb.ParameterError, match="chunk"):
        rb.simulate_ensemble(sys, t, inputs, n_runs=2, chunk=-1)
    with pytest.raises(rb.ParameterError, match="seed"):
        rb.RandomInputs("C", sc.motion, sc.vehicle, seed=1.5)


def test_product_gl3_agrees_on_the_half_car(paper):
    """For the half-car (|λ|Δt <= 0.06 at 1 kHz) both GL3 forms agree to rounding."""
    sc, w, t = paper
    sys = rb.half_car_model(sc.vehicle)
    a = rb.simulate(sys, t[:4001], w)
    b = rb.simulate(sys, t[:4001], w, gl3_form="product")
    assert np.max(np.abs(a.outputs - b.outputs)) < 1e-6 * np.abs(a.outputs).max()
    with pytest.raises(rb.ParameterError, match="gl3_form"):
        rb.simulate(sys, t[:100], w, gl3_form="simpson")


# -- the time-varying road as a python-control system -----------------------------------

@pytest.mark.slow
@pytest.mark.parametrize("car", [rb.HalfCar(a=0.9, b=1.1), rb.FullCar()])
def test_road_system_with_python_control_and_ptim(car):
    """Eq. 2 + Eq. 14 as a NonlinearIOSystem joined to the vehicle by control.interconnect:
    control.input_output_response (tight RK45; it interpolates the input linearly, so it is
    given the input every 0.1 ms) and ridebands' PTIM path (fourth-order commutator-free
    Magnus at 1 ms) agree to 1e-6 relative on a smooth input while the speed changes from 5
    to 9 m/s."""
    motion = rb.ConstantAcceleration(2.0, 5.0)
    road = rb.road_system(motion, rb.FilteredNoiseRoad("C", correlation=0.6), wheels=car)
    veh = rb.vehicle_model(car)
    ic = control.interconnect([road, veh], inputs=road.input_labels,
                              outputs=["z_c_ddot", "phi_c_ddot"] + [
                                  o for o in veh.output_labels if o.startswith("defl")][:1],
                              name="road_vehicle", check_unused=False)
    t = np.linspace(0.0, 2.0, 2001)
    nw = road.ninputs

    def u(tt):
        tt = np.asarray(tt)
        return np.stack([np.sin(2 * np.pi * (0.7 + 0.3 * j) * tt) for j in range(nw)])

    ours = rb.simulate(ic, t, u, initial_state=None)
    fine = np.linspace(0.0, 2.0, 20001)
    ref = control.input_output_response(ic, fine, u(fine), X0=np.zeros(ic.nstates),
                                        t_eval=t, solve_ivp_method="RK45",
                                        solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-14})
    for k in range(ours.outputs.shape[0]):
        err = np.max(np.abs(ours.outputs[k] - ref.outputs[k])) / np.max(np.abs(ref.outputs[k]))
        assert err < 1e-6, (ic.output_labels[k], err)


def test_road_system_frozen_linearisation_is_road_subsystem():
    """The interconnection linearised at time t equals road_subsystem(v(t)) joined to the
    vehicle, exactly (the ridebands matrices and python-control's linearize)."""
    car = rb.HalfCar()
    motion = rb.ConstantAcceleration(2.0, 5.0)
    road = rb.road_system(motion, "C", wheels=car)
    veh = rb.half_car_model(car)
    ic = control.interconnect([road, veh], inputs=["w"], outputs=["z_c_ddot", "tire_r"],
                              check_unused=False)
    for tk in (0.0, 2.5):
        frozen = control.interconnect([rb.road_subsystem(float(motion.v(tk)), "C", car), veh],
                                      inputs=["w"], outputs=["z_c_ddot", "tire_r"],
                                      check_unused=False)
        A, B, C, D = rb.simulation.ltv_matrices(ic)(np.array(tk))
        for got, ref in ((A, frozen.A), (B, frozen.B), (C, frozen.C), (D, frozen.D)):
            np.testing.assert_allclose(got, np.asarray(ref), rtol=1e-13, atol=1e-13)
        lin = control.linearize(ic, np.zeros(ic.nstates), [0.0], t=tk)
        np.testing.assert_allclose(np.asarray(lin.A), np.asarray(frozen.A), rtol=1e-5,
                                   atol=1e-5 * np.abs(np.asarray(frozen.A)).max())
