"""The one controller interface (#23, ridebands.synthesis.controller): Design, ScheduledDesign,
the preview bank and the passive car implement it, each against an independent computation;
the study, the sweep and the report ask no controller for its type."""

import ast
import pathlib

import numpy as np
import pytest

import ridebands as rb
from ridebands import comfort, stochastic
from ridebands.errors import ParameterError, ParameterTypeError
from ridebands.synthesis import design, design_lqr, design_scheduled
from ridebands.synthesis.controller import Controller, LTILoop, lti_statistics
from ridebands.synthesis.plants import performance_outputs
from ridebands.synthesis.preview_bank import PreviewBank, design_preview_bank

SRC = pathlib.Path(rb.__file__).parent


def test_design_statistics_are_the_pem_of_the_stochastic_module_with_the_noise():
    """Design.statistics of an output-feedback design (noise inputs) against a direct call of
    stochastic.comfort_value with the sensors' densities written out by hand; the noise's
    share is in it (the road-only value is lower)."""
    car = rb.QuarterCar()
    sc = rb.Scenario(vehicle=car, duration=2.0)
    d = design("h2-of", sc.design_context(band_hz=(1.0, 3.0), check=None))
    assert isinstance(d, Controller) and d.time_invariant and d.statistics_method == "pem"
    t = np.linspace(0.0, 2.0, 41)
    rms, ex = d.statistics(sc, t)
    ch = sc.sensors.channels(car)
    noise = {"n_acc": ch["acc"], "n_defl": ch["defl"]}
    axes = comfort.seat_axes(car)
    ref = stochastic.comfort_value(d.closed_loop, axes, sc.road, sc.motion, t, delay=sc.delay,
                                   noise=noise)
    road_only = stochastic.comfort_value(d.closed_loop, axes, sc.road, sc.motion, t,
                                         delay=sc.delay)
    assert ex["a_v"] == pytest.approx(ref["a_v"], rel=1e-12)
    assert ex["a_v"] > road_only["a_v"] * (1 + 1e-6)
    ref_rms = stochastic.pem(d.closed_loop, sc.road, sc.motion, t, delay=sc.delay,
                             outputs=performance_outputs(car))
    for k in performance_outputs(car):
        # the PEM of the road alone is a lower bound of the loop's RMS with the noise
        assert np.all(rms.rms[k][1:] >= ref_rms.rms[k][1:] * (1 - 1e-9))
    # a Monte Carlo option is not taken by an exact statistic
    with pytest.raises(TypeError):
        d.statistics(sc, t, n_runs=10)


def test_scheduled_monte_carlo_within_its_band_of_the_frozen_loop_pem():
    """At constant speed the LTV scheduled loop is the LTI loop of K(v): its Monte Carlo
    RMS(t) (400 runs) holds the PEM of frozen_loop(v) inside its own 99 % χ² band (pointwise,
    at most 5 % of the times outside), and its a_v is the PEM's within 1.5 %; the frozen loop
    of another speed's gain is outside the band on a quarter of the times or more."""
    car = rb.HalfCar()  # the band depends on the speed (wheelbase filter): two gains
    d = design_scheduled(car, None, speeds=[5.0, 25.0], check=None)
    assert not d.time_invariant and d.statistics_method == "montecarlo"
    assert np.abs(d.gain(5.0) - d.gain(25.0)).max() > 0.1 * np.abs(d.gain(15.0)).max()
    sc = rb.Scenario(vehicle=car, motion=rb.ConstantSpeed(15.0), duration=3.0, fs=500.0)
    frozen = d.frozen_loop(15.0)
    base = rb.half_car_model(actuators=True, road_input="velocity")
    nw = 2
    ref_lam = np.linalg.eigvals(np.asarray(base.A) + np.asarray(base.B)[:, nw:] @ d.gain(15.0))
    lam = np.linalg.eigvals(np.asarray(frozen.A))
    assert np.allclose(np.sort_complex(lam), np.sort_complex(ref_lam), rtol=1e-9, atol=1e-9)
    mc, mc_ex = d.statistics(sc, n_runs=400)
    t = sc.time_grid()
    late = t > 0.5

    def inside(loop):
        pem, ex = lti_statistics(loop, sc, t)
        return {k: float(np.mean(((pem.rms[k] >= mc.lower[k]) & (pem.rms[k] <= mc.upper[k]))
                                 [late])) for k in performance_outputs(car)}, ex

    frac, pem_ex = inside(frozen)
    assert min(frac.values()) >= 0.95, frac
    assert mc_ex["a_v"] == pytest.approx(pem_ex["a_v"], rel=0.015)
    assert min(inside(d.frozen_loop(25.0))[0].values()) <= 0.75
    with pytest.raises(ParameterTypeError):
        d.statistics(sc, t)


def test_preview_bank_simulate_without_taps_is_the_lqr_design_simulate():
    """PreviewBank.simulate reads the profile and the speed history of the wheel inputs: a
    one-design bank with the LQR's state gain and zero tap gains is the LQR design's loop
    sampled at the step, against Design.simulate (PTIM on the continuous loop, an
    independent path) within 3 % at 0.5 ms once the start has decayed (the preview loop
    starts at rest, Design.simulate at the road's equilibrium)."""
    car = rb.HalfCar()
    lqr = design_lqr(car, check=None)
    b = design_preview_bank(car, speeds=[10.0], dx=0.1)
    assert isinstance(b, PreviewBank) and isinstance(b, Controller)
    assert (b.name, b.time_invariant, b.verification, b.statistics_method) == \
        ("preview", False, None, "montecarlo")
    ref = PreviewBank([type(b[0])(**{**b[0].__dict__, "Kp": np.zeros_like(b[0].Kp),
                                     "Kx": np.asarray(lqr.controller.D)})])
    inputs = rb.WheelInputs(rb.RoadProfile.iso8608("D", x_end=40.0, seed=3),
                            rb.ConstantAcceleration(a=2.0, v0=3.0), car)
    t = np.arange(0.0, 3.0, 5e-4)
    out = ref.simulate(inputs, t)
    y = lqr.simulate(inputs, np.arange(0.0, 3.0, 1e-4))
    zi = np.interp(t, np.arange(0.0, 3.0, 1e-4), y["z_c_ddot"])
    assert "t" not in out
    late = t > 1.5
    err = np.max(np.abs(out["z_c_ddot"] - zi)[late]) / np.max(np.abs(zi))
    assert err < 0.03
    # the wrong speed history is seen: the same bank at another constant speed is far off
    other = ref.simulate(rb.WheelInputs(inputs.profile, rb.ConstantSpeed(6.0), car), t)
    assert np.max(np.abs(other["z_c_ddot"] - zi)[late]) / np.max(np.abs(zi)) > 10 * err
    with pytest.raises(ParameterError, match="vehicle"):
        b.statistics(rb.Scenario(vehicle=rb.QuarterCar()))
    with pytest.raises(ParameterTypeError):
        b.statistics(rb.Scenario(), t)
    with pytest.raises(ParameterError, match="delay"):
        b.statistics(rb.Scenario(delay="pade"))


def test_preview_bank_monte_carlo_against_the_pem():
    """PreviewBank.statistics (#23: exact statistics through the one interface, a Monte
    Carlo for a time-varying loop) against an independent computation: with its gains set
    to zero the preview loop is the passive car, whose RMS(t) the PEM gives exactly (frequency
    domain, no simulation). The Monte Carlo of 200 road realisations through
    simulate_preview holds the PEM inside its own 99 % χ² band (at most 5 % of the times
    outside once the start has decayed) and its a_v is the PEM's within 2 %. The bank with
    its gains is seen: its band leaves the passive car's PEM on most times, below it."""
    import dataclasses

    car = rb.HalfCar()
    b = design_preview_bank(car, speeds=[4.0, 10.0], dx=0.1)
    zero = PreviewBank([dataclasses.replace(d, Kx=np.zeros_like(d.Kx), Kp=np.zeros_like(d.Kp))
                        for d in b])
    sc = rb.Scenario(vehicle=car, motion=rb.ConstantAcceleration(a=2.0, v0=3.0),
                     duration=3.0, fs=1000.0)
    t = sc.time_grid()
    idx = np.arange(0, t.size, 50)
    late = t[idx] > 0.5
    pem, pem_ex = lti_statistics(sc.model(road_input="velocity"), sc, t[idx])
    perf = performance_outputs(car)

    def inside(mc):
        return {k: float(np.mean(((pem.rms[k] >= mc.lower[k][idx])
                                  & (pem.rms[k] <= mc.upper[k][idx]))[late])) for k in perf}

    mc, mc_ex = zero.statistics(sc, n_runs=200)
    assert mc.method == "montecarlo" and mc.info["n_runs"] == 200
    assert min(inside(mc).values()) >= 0.95, inside(mc)
    assert mc_ex["a_v"] == pytest.approx(pem_ex["a_v"], rel=0.02)
    act, act_ex = b.statistics(sc, n_runs=50)
    assert inside(act)["z_c_ddot"] <= 0.5
    assert np.mean(act.upper["z_c_ddot"][idx][late] < pem.rms["z_c_ddot"][late]) >= 0.5
    assert act_ex["a_v"] < 0.95 * pem_ex["a_v"]


def test_the_passive_loop_is_a_controller_with_the_pem_statistics():
    sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=1.0)
    p = LTILoop("passive", sc.model(road_input="velocity"))
    assert isinstance(p, Controller)
    t = np.linspace(0.0, 1.0, 11)
    rms, ex = p.statistics(sc, t)
    ref = stochastic.pem(p.closed_loop, sc.road, sc.motion, t, delay=sc.delay)
    np.testing.assert_allclose(rms.rms["z_s_ddot"], ref.rms["z_s_ddot"], rtol=1e-9,
                               atol=1e-15)
    assert ex["a_v"] > 0


def test_study_runs_every_family_through_the_interface():
    """A study with a design, a scheduled bank and the preview: the controllers' entries come
    from the interface (the preview's limits judged on the realisation, its statistics a
    Monte Carlo with its band, as a scheduled bank's)."""
    sc = rb.Scenario(duration=2.0, controllers={"methods": ["passive", "lqr"],
                                                "band": [1.0, 3.0]})
    r = rb.run_study(sc, methods=["lqr", "preview"], realism=False)
    assert set(r.controllers) == {"lqr", "preview"} and set(r.designs) == {"lqr"}
    assert r.rms["preview"].method == "montecarlo" and r.rms["preview"].lower
    assert 0 < r.metrics["preview"]["a_v_exact"] < r.metrics["lqr"]["a_v_exact"] * 1.2
    assert r.metrics["lqr"]["a_v_exact"] == pytest.approx(
        lti_statistics(r.designs["lqr"].closed_loop, sc)[1]["a_v"], rel=1e-12)


def _isinstance_names(path):
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "isinstance":
            for n in ast.walk(node.args[1]):
                if isinstance(n, ast.Name | ast.Attribute):
                    yield getattr(n, "id", None) or n.attr


@pytest.mark.parametrize("module", ["study.py", "sweep.py", "report.py"])
def test_no_isinstance_on_controller_types(module):
    """The study, the sweep and the report ask the interface, never a controller's type."""
    names = set(_isinstance_names(SRC / module))
    assert not names & {"Design", "ScheduledDesign", "PreviewDesign", "PreviewBank"}, names


def test_the_isinstance_grep_can_fail(tmp_path):
    f = tmp_path / "bad.py"
    f.write_text("def f(d):\n    return isinstance(d, ScheduledDesign)\n")
    assert "ScheduledDesign" in set(_isinstance_names(f))
