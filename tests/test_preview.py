"""Preview (#16): the discrete closed loop's H2 cost against python-control's norm and a
Monte Carlo of the loop, the delay line against the road, convergence in the tap spacing,
the REFERENCE §10 ceilings, the simulation against ridebands' own LQR path, bad input."""

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands import comfort
from ridebands.errors import ParameterError
from ridebands.synthesis import design_lqr
from ridebands.synthesis.preview import design_preview, design_preview_bank, simulate_preview

CAR2 = rb.HalfCar(a=1.1, b=1.4)  # wheelbase 2.5 m


def test_cost_is_the_h2_norm_of_the_discrete_closed_loop():
    """The reported cost is σ²·‖CL‖₂² of the exposed discrete loop by python-control."""
    d = design_preview(CAR2, speed=12.0, dx=0.05)
    for cl, cost in ((d.closed_loop, d.cost), (d.reference_loop, d.reference_cost)):
        assert cl.dt == pytest.approx(0.05 / 12.0)
        h2 = control.norm(cl, p=2)
        assert d.noise_variance * h2**2 == pytest.approx(cost, rel=1e-8)


def test_cost_against_a_monte_carlo_of_the_loop():
    d = design_preview(CAR2, speed=20.0, dx=0.1)
    rng = np.random.default_rng(5)
    n = 200_000
    e = rng.standard_normal(n) * np.sqrt(d.noise_variance)
    y = control.forced_response(d.closed_loop, U=e).outputs
    est = float(np.sum(np.mean(y[:, 2000:] ** 2, axis=1)))
    # correlated samples: ~1/√(n/τ) with τ ~ 200 steps → a few %
    assert est == pytest.approx(d.cost, rel=0.08)


@pytest.mark.parametrize("v,ell,ceiling", [(14.0, 0.0, 0.80), (28.0, 0.0, 0.90),
                                           (10.0, 2.0, 0.60)])
def test_preview_figures(v, ell, ceiling):
    """#16's figures on the Table 1 car: the cost ratio, and the rear axle's stroke and tire
    load (wheelbase preview) at least 20 % lower at 14 m/s."""
    d = design_preview(rb.HalfCar(), speed=v, lookahead=ell)
    assert d.cost_ratio <= ceiling
    if v == 14.0:
        assert d.rms["stroke_r"] <= 0.8 * d.reference_rms["stroke_r"]
        assert d.rms["load_r"] <= 0.8 * d.reference_rms["load_r"]


def test_convergence_in_the_tap_spacing_towards_the_reference_ceiling():
    """REFERENCE §10: ≈ 0.71 at 5 m/s, 0.55 with ℓ = 2 m at 10 m/s; the discrete problem
    converges to it as Δx → 0, monotonically, the steps shrinking."""
    for v, ell, ref in ((5.0, 0.0, 0.71), (10.0, 2.0, 0.55)):
        r = [design_preview(rb.HalfCar(), speed=v, lookahead=ell, dx=dx).cost_ratio
             for dx in (0.1, 0.05, 0.025)]
        assert r[0] > r[1] > r[2]
        assert r[1] - r[2] < r[0] - r[1]
        assert r[2] == pytest.approx(ref, abs=0.015)


def test_more_lookahead_costs_less():
    r = [design_preview(CAR2, speed=10.0, lookahead=ell, dx=0.1).cost_ratio
         for ell in (0.0, 0.5, 1.0, 2.0)]
    assert all(b < a for a, b in zip(r, r[1:], strict=False))


def test_simulation_without_preview_gains_converges_to_ridebands_lqr_loop():
    """With the taps' gains zero and the LQR's state gain, the preview simulation is the LQR
    loop sampled at the step: against ridebands.simulate of the continuous LQR loop (PTIM on
    the interconnection, the road's exact lag; an independent path) the error is first order
    in the step — the held force — and below 3 % at 0.5 ms."""
    car = rb.HalfCar()
    lqr = design_lqr(car)
    b = design_preview_bank(car, speeds=[10.0], dx=0.1)[0]
    ref = [type(b)(**{**b.__dict__, "Kp": np.zeros_like(b.Kp),
                      "Kx": np.asarray(lqr.controller.D)})]
    motion = rb.ConstantAcceleration(a=2.0, v0=3.0)
    road = rb.RoadProfile.iso8608("D", x_end=40.0, seed=3)
    tf = np.arange(0.0, 2.0, 1e-4)
    sim = rb.simulate(lqr.closed_loop, tf, rb.WheelInputs(road, motion, car),
                      initial_state=np.zeros(8))
    zf = np.asarray(sim.outputs[list(sim.output_labels).index("z_c_ddot")])
    err = []
    for h in (1e-3, 5e-4):
        t = np.arange(0.0, 2.0, h)
        out = simulate_preview(ref, road, motion, t)
        zi = np.interp(t, tf, zf)
        err.append(np.max(np.abs(out["z_c_ddot"] - zi)) / np.max(np.abs(zi)))
    assert 1.8 < err[0] / err[1] < 2.2
    assert err[1] < 0.03


def test_constant_speed_exact_and_constant_tau_agree():
    """At constant speed τ is constant: the two delay lines are the same."""
    bank = design_preview_bank(CAR2, speeds=[15.0], dx=0.05)
    road = rb.RoadProfile.iso8608("C", x_end=80.0, seed=2)
    t = np.arange(0.0, 3.0, 1e-3)
    a = simulate_preview(bank, road, rb.ConstantSpeed(15.0), t)
    b = simulate_preview(bank, road, rb.ConstantSpeed(15.0), t, constant_tau=True)
    # before the start the constant-τ line holds zeros, the exact one the road: the start
    # transient differs and decays with the loop's slowest mode
    late = t > 2.5
    assert np.max(np.abs(a["defl_r"][late] - b["defl_r"][late])) <= 1e-4 * np.max(
        np.abs(a["defl_r"]))


def test_paper_case_exact_tau_beats_constant_tau_on_the_rear():
    car = rb.HalfCar()
    bank = design_preview_bank(car, speeds=[2.0, 10.0, 20.0, 30.0], dx=0.05)
    motion = rb.ConstantAcceleration(a=2.0)
    t = np.arange(0.0, 8.0, 1e-3)
    road = rb.RoadProfile.iso8608("C", x_end=80.0, seed=0)
    ex = simulate_preview(bank, road, motion, t)
    ct = simulate_preview(bank, road, motion, t, constant_tau=True)
    assert np.abs(ex["tire_r"]).max() < np.abs(ct["tire_r"]).max()
    assert comfort.a_w(ex["phi_c_ddot"], 1000.0, "We") < comfort.a_w(ct["phi_c_ddot"],
                                                                      1000.0, "We")


@pytest.mark.parametrize("kw", [{"dx": 0.075}, {"lookahead": 1.03}, {"speed": -1.0},
                                {"dx": 0.0}, {"lqr_weights": {"comfort": 1.0}},
                                {"lookahead_noise": -0.5}, {"lookahead_noise": float("nan")}])
def test_bad_input(kw):
    args = {"speed": 10.0, **kw}
    with pytest.raises(ParameterError):
        design_preview(rb.HalfCar(), **args)


def test_quarter_car_needs_a_lookahead():
    with pytest.raises(ParameterError, match="one axle"):
        design_preview(rb.QuarterCar(), speed=10.0)
    d = design_preview(rb.QuarterCar(m_s=300.0), speed=10.0, lookahead=1.5, dx=0.05)
    assert d.n_taps == 30 and d.cost_ratio < 0.95
    h2 = control.norm(d.closed_loop, p=2)
    assert d.noise_variance * h2**2 == pytest.approx(d.cost, rel=1e-8)


CAR4 = rb.FullCar(a=1.15, b=1.45, track_f=1.5, track_r=1.56)  # wheelbase 2.6 m


def test_full_car_preview_two_tracks():
    """The full car has a delay line per track: its cost is σ²·‖CL‖₂² by python-control
    (tracks independent), the left and right wheels of an axle are symmetric, the rear
    stroke and tire load fall by more than 20 % at 14 m/s; a rear wheel far off the front
    wheels' tracks is refused."""
    d = design_preview(CAR4, speed=14.0, dx=0.05)
    assert d.info["tracks"] == [0.75, -0.75]  # the front tracks; the rear wheels 3 cm out
    assert d.n_taps == 52 and d.closed_loop.ninputs == 2
    assert d.Kp.shape == (4, 2 * 52)
    h2 = control.norm(d.closed_loop, p=2)
    assert d.noise_variance * h2**2 == pytest.approx(d.cost, rel=1e-8)
    for ax in ("f", "r"):
        assert d.rms[f"stroke_{ax}l"] == pytest.approx(d.rms[f"stroke_{ax}r"], rel=1e-9)
    assert d.rms["stroke_rl"] / d.reference_rms["stroke_rl"] < 0.80
    assert d.rms["load_rl"] / d.reference_rms["load_rl"] < 0.85
    assert d.cost_ratio < 0.85
    with pytest.raises(ParameterError, match="front wheel's track"):
        design_preview(rb.FullCar(track_f=1.5, track_r=1.8), speed=14.0)


def test_lookahead_noise_between_exact_and_wheelbase_preview():
    """r = 0 is the exact look-ahead; the cost rises with r and tends to the wheelbase-only
    preview's as r → ∞ (the look-ahead then carries no information); the noisy loop's cost is
    the H2 norm of its closed loop with the two white inputs weighted (σ, r·σ)."""
    kw = dict(speed=10.0, dx=0.05)
    exact = design_preview(CAR2, lookahead=1.0, **kw)
    costs = [design_preview(CAR2, lookahead=1.0, lookahead_noise=r, **kw).cost
             for r in (0.0, 0.5, 2.0, 1e4)]
    wheelbase = design_preview(CAR2, **kw).cost
    assert costs[0] == pytest.approx(exact.cost, rel=1e-12)
    assert costs[0] < costs[1] < costs[2] < costs[3]
    assert costs[3] == pytest.approx(wheelbase, rel=1e-6)
    d = design_preview(CAR2, lookahead=1.0, lookahead_noise=0.7, **kw)
    cl = d.closed_loop
    assert cl.input_labels == ["e_0", "n_0"]
    sig = np.sqrt(d.noise_variance)
    scaled = cl * control.ss([], [], [], np.diag([sig, 0.7 * sig]), cl.dt)
    assert control.norm(scaled, p=2) ** 2 == pytest.approx(d.cost, rel=1e-8)


@pytest.mark.slow
def test_full_car_simulation_against_its_stationary_rms():
    """At constant speed on a long two-track road with independent tracks (the design's
    model), the simulated preview loop's stroke RMS at every corner is the design's
    stationary figure within the sampling error of 100 s (a few %)."""
    car = rb.FullCar(a=1.15, b=1.45)
    bank = design_preview_bank(car, speeds=[12.0], dx=0.05)
    road = rb.ISORoad("C", coherence="independent").profile(
        1300.0, seed=4, x_start=-3.0, tracks=car.wheels.tracks)
    t = np.arange(0.0, 100.0, 2e-3)
    out = simulate_preview(bank, road, rb.ConstantSpeed(12.0), t)
    d = bank[0]
    assert out["u_fl"].shape == t.shape
    for w in ("fl", "fr", "rl", "rr"):
        sim = np.sqrt(np.mean(out[f"defl_{w}"][5000:] ** 2))
        ref = d.rms[f"stroke_{w}"] * rb.synthesis.Constraints().stroke
        assert sim == pytest.approx(ref, rel=0.06), w


def test_bank_speeds_must_increase():
    with pytest.raises(ParameterError):
        design_preview_bank(rb.HalfCar(), speeds=[10.0, 5.0])


@pytest.mark.slow
def test_cli_design_preview_on_a_non_default_case(capsys, tmp_path):
    """`ridebands design --method preview --lookahead` on another road, seed and start speed:
    the JSON's loops are the three simulations, each judged on the limits."""
    import json

    from ridebands.cli import main

    code = main(["design", "--method", "preview", "--lookahead", "0.5", "--duration", "4",
                 "--v0", "8", "--road-class", "D", "--seed", "4", "--json",
                 "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert code == 0
    d = json.loads(out)
    assert set(d["loops"]) == {"lqr (no preview)", "preview", "constant tau"}
    assert d["stationary"]["cost_ratio"] < 1.0
    assert (tmp_path / "design_preview.json").exists() and (tmp_path / "preview.png").exists()
    for lp in d["loops"].values():
        assert lp["a_w"] > 0 and isinstance(lp["within_limits"], bool)


@pytest.mark.slow
def test_cli_full_car_preview_with_a_noisy_lookahead(capsys, tmp_path):
    """The full car from the CLI, with look-ahead noise: the rear figures are the worst rear
    wheel's, the figure is written."""
    import json

    from ridebands.cli import main

    code = main(["design", "--method", "preview", "--vehicle", "full", "--lookahead", "1",
                 "--lookahead-noise", "0.5", "--duration", "3", "--seed", "2", "--json",
                 "--out", str(tmp_path)])
    captured = capsys.readouterr()
    assert code == 0
    d = json.loads(captured.out)
    assert d["lookahead_noise"] == 0.5
    st = d["stationary"]
    assert st["rear_stroke_ratio"] == max(st["stroke_rl_ratio"], st["stroke_rr_ratio"])
    assert st["cost_ratio"] < 1.0 and "sensor noise 0.5×" in captured.err
    assert (tmp_path / "preview.png").exists()
    assert len(d["loops"]["preview"]["stroke_peak_m"]) == 4


def test_cli_lookahead_needs_preview(capsys):
    from ridebands.cli import main

    assert main(["design", "--method", "lqr", "--lookahead", "1"]) == 2
    assert "only with --method preview" in capsys.readouterr().err


@pytest.mark.slow
def test_preview_in_the_study_on_a_non_default_case():
    """`preview` as a study method: its row is judged in the time domain against the limits
    on the scenario's road; on a quarter car it fails with the reason."""
    sc = rb.Scenario(vehicle=CAR2, duration=4.0, road_class="D", seed=3,
                     controllers={"methods": ["passive", "lqr", "preview"],
                                  "band": [1.0, 3.0]})
    r = rb.run_study(sc)
    m = r.metrics["preview"]
    assert r.status["preview"]["status"] in ("ok", "breaks limits")
    # its statistics a Monte Carlo over the scenario's road (#23), below the passive car's
    assert 0 < m["a_v_exact"] < r.metrics["passive"]["a_v_exact"] and m["a_v"] > 0
    assert r.rms["preview"].method == "montecarlo"
    # the rear axle is where wheelbase preview pays
    assert m["stroke_peak_r_m"] < r.metrics["lqr"]["stroke_peak_r_m"]
    # one measure for the best bound when a row has no exact value; neither is buildable
    assert r.best_ideal() in ("lqr", "preview") and r.recommended() is None
    q = rb.run_study(rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0,
                                 controllers={"methods": ["passive", "preview"],
                                              "band": [1.0, 3.0]}))
    assert q.status["preview"]["status"] == "failed"
    assert "one axle" in q.status["preview"]["message"]


@pytest.mark.slow
def test_noisy_lookahead_simulation_against_its_stationary_rms():
    """The look-ahead sensor's error field in the simulation is the design's noise model: the
    simulated RMS of a noisy look-ahead loop (r = 1) matches its stationary figures, and
    lies between the exact look-ahead's and the wheelbase-only preview's."""
    kw = dict(speeds=[12.0], dx=0.05, lookahead=1.0)
    noisy = design_preview_bank(CAR2, lookahead_noise=1.0, **kw)
    road = rb.RoadProfile.iso8608("C", x_end=1300.0, seed=6, x_start=-3.0)
    t = np.arange(0.0, 100.0, 2e-3)
    out = simulate_preview(noisy, road, rb.ConstantSpeed(12.0), t, seed=3)
    d = noisy[0]
    for k, key in (("defl_f", "stroke_f"), ("defl_r", "stroke_r")):
        sim = np.sqrt(np.mean(out[k][5000:] ** 2))
        assert sim == pytest.approx(d.rms[key] * rb.synthesis.Constraints().stroke, rel=0.06)
    exact = design_preview_bank(CAR2, **kw)[0]
    wheelbase = design_preview_bank(CAR2, speeds=[12.0], dx=0.05)[0]
    assert exact.rms["stroke_f"] < d.rms["stroke_f"] < wheelbase.rms["stroke_f"]
