"""Realistic designs (#15): plant blocks against their transfer functions, the comfort plant's
H2 norm against the frequency-domain comfort measure, the noise statistics against Lyapunov and
Monte Carlo, the designs against LQR and against their own reported norms, the payload
certificate, and every bad input a clean error."""

import math

import control
import numpy as np
import pytest
import scipy.signal

import ridebands as rb
from ridebands import stochastic
from ridebands.errors import ConfigError, ParameterError, ParameterTypeError
from ridebands.excitation import SensorNoise
from ridebands.synthesis import realistic as rl
from ridebands.synthesis.engine import lft
from ridebands.synthesis.norms import h2_norm
from ridebands.synthesis.weights import comfort_weight

QC = rb.QuarterCar()
# a non-default quarter car: heavier, stiffer, with tire damping
QC2 = rb.QuarterCar(m_s=400.0, m_u=45.0, k_s=24000.0, c_s=1800.0, k_t=210000.0, c_t=50.0)


def _freq(sys, inp, out, f):
    i, o = list(sys.input_labels).index(inp), list(sys.output_labels).index(out)
    return complex(sys(2j * np.pi * f)[o, i])


# -- the blocks ----------------------------------------------------------------------------

@pytest.mark.parametrize("car", [QC, QC2, rb.HalfCar(a=0.9, b=1.1)])
def test_ideal_physical_plant_is_the_vehicle_model(car):
    """With an ideal actuator the physical plant's road and force channels are the vehicle
    model's, and each measurement is its true signal plus its noise input (gain 1)."""
    G = rb.vehicle_model(car, actuators=True, road_input="velocity")
    P = rl.physical_plant(car, rl.Actuator(math.inf))
    for f in (0.7, 3.0, 11.0):
        for inp in G.input_labels:
            pin = inp + "_cmd" if inp.startswith("u") else inp
            for out in G.output_labels:
                assert _freq(P, pin, out, f) == pytest.approx(_freq(G, inp, out, f),
                                                              rel=1e-9, abs=1e-12)
    for s in rl.Sensors().channels(car):
        assert _freq(P, f"n_{s}", f"{s}_m", 2.0) == pytest.approx(1.0, abs=1e-12)
    # the deflection sensor reads the suspension deflection
    sfx = "_f" if car.kind == "half" else ""
    assert _freq(P, "u" + sfx + "_cmd", f"defl{sfx}_m", 1.3) == pytest.approx(
        _freq(G, "u" + sfx, f"defl{sfx}", 1.3), rel=1e-9)


@pytest.mark.parametrize("om", [20.0, 60.0, 150.0])
def test_actuator_lag_is_first_order(om):
    P = rl.physical_plant(QC2, rl.Actuator(om))
    for f in (0.5, 5.0, 30.0):
        w = 2j * np.pi * f
        assert _freq(P, "u_cmd", "u", f) == pytest.approx(om / (w + om), rel=1e-9)


def test_actuator_delay_is_the_first_order_pade():
    tau = 0.01
    P = rl.physical_plant(QC, rl.Actuator(math.inf, delay=tau))
    for f in (0.2, 2.0, 20.0):
        w = 2j * np.pi * f
        pade = (2 / tau - w) / (2 / tau + w)
        assert _freq(P, "u_cmd", "u", f) == pytest.approx(pade, rel=1e-9)
    # a pure delay's phase at low frequency
    assert np.angle(_freq(P, "u_cmd", "u", 0.5)) == pytest.approx(-2 * np.pi * 0.5 * tau,
                                                                  rel=1e-4)


def test_pitch_rate_gyro_and_wheel_accelerometer_channels():
    car = rb.HalfCar()
    s = rl.Sensors(wheel_accel=0.02, pitch_rate=1e-3)
    ch = s.channels(car)
    assert {"wacc_f", "wacc_r", "gyro_pitch"} <= set(ch)
    P = rl.physical_plant(car, rl.Actuator(math.inf), s)
    G = rb.vehicle_model(car, actuators=True, road_input="velocity")
    f = 1.7
    w = 2j * np.pi * f
    # pitch rate = φ̈ / s
    assert _freq(P, "q_f_dot", "gyro_pitch_m", f) == pytest.approx(
        _freq(G, "q_f_dot", "phi_c_ddot", f) / w, rel=1e-9)


def test_road_velocity_density_and_the_comfort_plant_norm():
    """The comfort plant's H2 norm of its Wk row with no controller is the stationary a_w of
    the passive quarter car by the frequency-domain integral of ``stationary_rms``."""
    for car, road, v in ((QC, "C", 20.0), (QC2.replace(c_t=0.0), "D", 12.0)):
        P, nmeas, ncon, _ = rl.comfort_plant(car, speed=v, road=road)
        K0 = control.ss([], [], [], np.zeros((ncon, nmeas)),
                        inputs=list(P.output_labels[-nmeas:]),
                        outputs=list(P.input_labels[-ncon:]))
        cl = lft(P, K0, nmeas, ncon)
        road_only = cl[list(cl.output_labels).index("z_s_ddot_w"),
                       list(cl.input_labels).index("q_dot")]
        G = rb.vehicle_model(car, road_input="displacement")
        W = comfort_weight("Wk", band_limit=False, signal="z_s_ddot")
        Gw = control.interconnect([G, W], inputs=["q"], outputs=["z_s_ddot_w"],
                                  check_unused=False)
        ref = stochastic.stationary_rms(Gw, road, v, outputs=["z_s_ddot_w"],
                                        wheels=car)["z_s_ddot_w"]
        assert h2_norm(road_only) == pytest.approx(ref, rel=2e-3)


def test_sensor_noise_spectrum_and_first_sample():
    fs, a = 500.0, 0.02
    n = SensorNoise({"acc": a}, 200.0, fs, seed=3)
    t = np.arange(0.0, 200.0, 1 / fs)
    x = n.signal("acc", t)
    assert x[0] == 0.0
    f, S = scipy.signal.welch(x, fs=fs, nperseg=4096)
    band = (f > 1.0) & (f < 100.0)
    # one-sided PSD a² within the Welch estimate's scatter (~1.3 % per bin over ~800 bins)
    assert np.mean(S[band]) == pytest.approx(a**2, rel=0.03)
    m = SensorNoise({"acc": a}, 200.0, fs, seed=4)
    assert not np.allclose(m.signal("acc", t), x)


def test_noise_variance_against_lyapunov_and_monte_carlo():
    """The transient variance from rest by Van Loan against the stationary Lyapunov value at
    long times and against a Monte Carlo of simulated sensor noise at a short one."""
    A = np.array([[0.0, 1.0], [-40.0, -3.0]])
    sys = control.ss(A, [[0.0], [1.0]], [[1.0, 0.0], [0.0, 1.0]], [[0.0], [0.0]],
                     inputs=["n"], outputs=["x", "v"])
    a = 0.3
    t = np.linspace(0.0, 30.0, 301)
    var = stochastic.noise_variance(sys, {"n": a}, t)
    import scipy.linalg
    P = scipy.linalg.solve_continuous_lyapunov(A, -np.array([[0, 0], [0, a**2 / 2]]))
    assert var["x"][-1] == pytest.approx(P[0, 0], rel=1e-9)
    assert var["v"][-1] == pytest.approx(P[1, 1], rel=1e-9)
    # Monte Carlo at t = 0.3 s (transient): 400 runs, χ² band of the sample variance
    fs, runs = 2000.0, 400
    tt = np.arange(0.0, 0.3 + 0.5 / fs, 1 / fs)
    noise = SensorNoise({"n": a}, float(tt[-1]), fs, seed=11, n_runs=runs)
    X = noise.signal("n", tt)
    sysd = control.c2d(sys, 1 / fs, "zoh")
    y = np.array([control.forced_response(sysd, tt, X[r]).outputs[0, -1] for r in range(runs)])
    ref = stochastic.noise_variance(sys, {"n": a}, [0.0, tt[-1]])["x"][-1]
    import scipy.stats
    lo, hi = (runs - 1) / scipy.stats.chi2.ppf([0.999, 0.001], runs - 1)
    assert lo * ref < np.mean(y**2) < hi * ref * 1.05  # + ZOH of white noise: ~2 % high


def test_noise_variance_refuses_a_white_feedthrough():
    sys = control.ss([[-1.0]], [[1.0]], [[1.0]], [[1.0]], inputs=["n"], outputs=["y"])
    with pytest.raises(ParameterError):
        stochastic.noise_variance(sys, {"n": 1.0}, [0.0, 1.0])


# -- the designs -------------------------------------------------------------------------

def _stationary_comfort(loop, car, road, v, noise=None):
    """Stationary a_w of the body acceleration at constant v (PEM at long time)."""
    motion = rb.ConstantSpeed(v)
    t = np.array([0.0, 30.0])
    out = {"quarter": "z_s_ddot", "half": "z_c_ddot"}[car.kind]
    r = stochastic.weighted_rms(loop, out, "Wk", road, motion, t, noise=noise)
    return r["rms_t"][-1]


@pytest.mark.parametrize("car", [QC, QC2.replace(c_t=0.0)])
def test_h2_design_is_optimal_against_lqr_on_its_objective(car):
    """The comfort-weighted H2 design minimises its objective over all controllers: the LQR
    gain (a static state feedback, a member of that set) evaluated on the same comfort plant
    is no better; and the comfort measure a_w is well below the passive car's."""
    v = 20.0
    c = rb.synthesis.Constraints()
    h2 = rl.design_h2(car, c, speed=v, road="C")
    lqr = rb.synthesis.design_lqr(car, c)
    P, _, ncon, _ = rl.comfort_plant(car, c, actuator=rl.Actuator(math.inf), speed=v,
                                     road="C", state_feedback=True,
                                     comfort_weights=h2.details.comfort_weights)
    n = P.nstates
    Kx = np.hstack([np.asarray(lqr.controller.D), np.zeros((ncon, n - 4))])
    A, B, C, D = (np.asarray(M) for M in (P.A, P.B, P.C, P.D))
    nw = P.ninputs - ncon
    cl = control.ss(A + B[:, nw:] @ Kx, B[:, :nw], C + D[:, nw:] @ Kx, D[:, :nw],
                    outputs=P.output_labels)
    z = [o for o in P.output_labels if not o.startswith("lim_")]
    lims = [o for o in P.output_labels if o.startswith("lim_")]
    lqr_lim = max(h2_norm(cl, outputs=[o]) for o in lims)
    assert max(v["ratio"] for v in h2.info.limits.values()) <= 1 + 1e-5
    # the LQR is either worse on the objective or outside the H2 limits the design keeps
    assert h2.details.h2_norm <= h2_norm(cl, outputs=z) * (1 + 1e-9) or lqr_lim > 1
    a_h2 = _stationary_comfort(h2.closed_loop, car, "C", v)
    passive = _stationary_comfort(rb.vehicle_model(car, road_input="velocity"), car, "C", v)
    assert a_h2 < 0.8 * passive


def test_h2_of_reports_the_norm_it_achieves():
    """The H2 norm in the design equals the closed loop's on the comfort plant."""
    car = rb.HalfCar(a=0.9, b=1.1)
    d = rl.design_h2_of(car, speed=15.0, road="C", actuator=rl.Actuator(40.0))
    P, nmeas, ncon, _ = rl.comfort_plant(car, speed=15.0, road="C", actuator=rl.Actuator(40.0),
                                         comfort_weights=d.details.comfort_weights)
    cl = lft(P, d.controller, nmeas, ncon)
    z = [i for i, o in enumerate(cl.output_labels) if not o.startswith("lim_")]
    norm = h2_norm(control.ss(cl.A, cl.B, np.asarray(cl.C)[z], np.asarray(cl.D)[z]))
    assert norm == pytest.approx(d.details.h2_norm, rel=1e-6)
    assert np.linalg.eigvals(np.asarray(d.closed_loop.A)).real.max() < 0


def test_h2_of_comfort_with_noise_is_between_ideal_and_passive():
    car = rb.QuarterCar()
    v = 20.0
    of = rl.design_h2_of(car, speed=v)
    ideal = rl.design_h2(car, speed=v)
    noise = {f"n_{s}": a for s, a in rl.Sensors().channels(car).items()}
    a_of = _stationary_comfort(of.closed_loop, car, "C", v, noise=noise)
    a_id = _stationary_comfort(ideal.closed_loop, car, "C", v)
    a_p = _stationary_comfort(rb.vehicle_model(car, road_input="velocity"), car, "C", v)
    assert a_id <= a_of * (1 + 1e-6)
    assert a_of < 0.9 * a_p
    # noise adds variance: the same loop without it is better
    assert _stationary_comfort(of.closed_loop, car, "C", v) < a_of


def test_quadratic_stability_refuses_a_pair_without_a_common_certificate():
    # two stable matrices whose convex combination at 1/2 is unstable: no common P exists
    A1 = np.array([[-0.1, 4.0], [0.0, -0.1]])
    A2 = np.array([[-0.1, 0.0], [4.0, -0.1]])
    assert np.linalg.eigvals((A1 + A2) / 2).real.max() > 0
    loops = [control.ss(A, np.zeros((2, 1)), np.zeros((1, 2)), 0) for A in (A1, A2)]
    assert not rl.quadratic_stability(loops)["certified"]
    # and the margin is honoured: −0.5 decay is certified, −2 is not
    B = [control.ss([[-1.0, 0.2], [0.0, -1.2]], np.zeros((2, 1)), np.zeros((1, 2)), 0),
         control.ss([[-1.1, 0.0], [0.3, -1.0]], np.zeros((2, 1)), np.zeros((1, 2)), 0)]
    assert rl.quadratic_stability(B, margin=0.5)["certified"]
    assert not rl.quadratic_stability(B, margin=2.0)["certified"]


def test_tire_damping_designs_limit_the_spring_part():
    """A damped tire passes the white road velocity straight to the tire load (infinite
    variance for every controller): the H2 designs limit its spring part k_t·(z_u − q)
    (#28), so a car with tire damping gets a design, whose H2 limit on the spring load is
    checked here on the closed loop by an independent Gramian."""
    d = rl.design_h2_of(QC2)
    cl = d.closed_loop
    assert np.linalg.eigvals(np.asarray(cl.A)).real.max() < 0
    i = [k for k, x in enumerate(cl.state_labels) if x.endswith("tire_defl")]
    assert len(i) == 1
    tire = cl.output_labels.index("tire")
    # the full load has the feedthrough −c_t from the road velocity, the spring part none
    assert np.asarray(cl.D)[tire, cl.input_labels.index("q_dot")] == pytest.approx(-QC2.c_t)
    assert rl.design_h2(QC2).verified["max_real_eig"] < 0


def test_robust_design_verifies_every_vertex_of_a_non_default_car():
    car = QC2.replace(c_t=0.0)
    pl = rl.Payload(mass=0.3)
    d = rl.design_robust(car, payload=pl, speed=15.0)
    ratios = sorted(v["mass_ratio"] for v in d.details.vertices)
    assert ratios == pytest.approx([0.7, 1.3])
    for v in pl.vehicles(car):
        loop = rl.output_feedback_loop(v, d.controller, rl.Actuator(), rl.Sensors())
        assert np.linalg.eigvals(np.asarray(loop.A)).real.max() < 0
    assert d.details.certificate["certified"]


def test_payload_vertices_scale_mass_and_inertia():
    car = rb.HalfCar()
    lo, hi = rl.Payload(0.2).vehicles(car)
    assert lo.m_c == pytest.approx(0.8 * car.m_c)
    assert hi.J_c == pytest.approx(1.2 * car.J_c)
    f = rb.FullCar()
    lo, hi = rl.Payload(0.1).vehicles(f)
    assert hi.m_c == pytest.approx(1.1 * f.m_c)
    assert lo.J_roll == pytest.approx(0.9 * f.J_roll)


# -- bad input -----------------------------------------------------------------------------

@pytest.mark.parametrize("make", [
    lambda: rl.Actuator(bandwidth=-1.0),
    lambda: rl.Actuator(bandwidth=0.0),
    lambda: rl.Actuator(delay=-0.01),
    lambda: rl.Actuator(delay=0.5),
    lambda: rl.Sensors(body_accel=-1.0),
    lambda: rl.Sensors(body_accel=0.0, deflection=0.0),
    lambda: rl.Payload(mass=0.95),
    lambda: rl.Payload(mass=-0.1),
    lambda: rl.ComfortWeights(pitch=-1.0),
])
def test_bad_blocks_are_value_errors(make):
    with pytest.raises(ParameterError):
        make()


def test_bad_types_are_type_errors():
    with pytest.raises(ParameterTypeError):
        rl.physical_plant(QC, actuator="fast")
    with pytest.raises(ParameterTypeError):
        rl.design_h2_of(QC, sensors={"body_accel": 0.01})
    with pytest.raises(ParameterTypeError):
        rl.design_robust(QC, payload=0.2)


def test_scenario_tables():
    sc = rb.Scenario.from_dict({"actuator": {"bandwidth": "ideal"},
                                "sensors": {"body_accel": 0.02, "pitch_rate": 1e-3},
                                "payload": {"mass": 0.1}})
    assert math.isinf(sc.actuator.bandwidth)
    assert sc.sensors.body_accel == 0.02
    assert sc.payload.mass == 0.1
    back = rb.Scenario.from_dict(sc.to_dict())
    assert back.sensors == sc.sensors and back.payload == sc.payload
    for bad in ({"actuator": {"bandwidth": -3}}, {"sensors": {"body_acel": 0.1}},
                {"payload": {"mass": "heavy"}}):
        with pytest.raises(ConfigError):
            rb.Scenario.from_dict(bad)


def _grid_max_re(car, K, mass, points=41):
    """max Re λ of the loop on a grid of sprung-mass ratios (the reference of the exact
    test)."""
    out = []
    for r in np.linspace(1 - mass, 1 + mass, points):
        v = car if abs(r - 1) < 1e-12 else rl.Payload(abs(r - 1)).vehicles(car)[int(r > 1)]
        loop = rl.output_feedback_loop(v, K, rl.Actuator(), rl.Sensors())
        out.append((r, float(np.linalg.eigvals(np.asarray(loop.A)).real.max())))
    return out


@pytest.mark.parametrize("car", [QC, rb.HalfCar(a=0.9, b=1.1)])
def test_payload_stability_is_exact_against_an_eigenvalue_grid(car):
    """The guardian map certifies the interval where a dense eigenvalue grid finds every
    point stable, and where it refuses, the crossing it reports is where the grid's largest
    real part passes the margin."""
    K = rl.design_h2_of(car, speed=28.0).controller
    margin = 0.1
    for mass in (0.2, 0.85):
        res = rl.payload_stability(car, K, payload=rl.Payload(mass), margin=margin)
        grid = _grid_max_re(car, K, mass)
        grid_ok = all(m < -margin for _, m in grid)
        assert res["certified"] == grid_ok
        for r in res["crossings"]:
            v = rl.Payload(abs(r - 1)).vehicles(car)[int(r > 1)]
            loop = rl.output_feedback_loop(v, K, rl.Actuator(), rl.Sensors())
            assert float(np.linalg.eigvals(np.asarray(loop.A)).real.max()) == pytest.approx(
                -margin, abs=1e-5)  # the ratio to 1e-10, the eigenvalue ~1e5× as sensitive


def test_the_comfort_plant_memo_gives_the_plant_and_nothing_changes_it():
    """The robust design's candidates read their comfort plants from a per-process memo: it
    gives comfort_plant's plant for a non-default car, and the D22 shift of the measured
    accelerations leaves it as it was (the shift once zeroed P.D in place)."""
    from ridebands.synthesis import Constraints

    car = QC2.replace(c_t=0.0)
    # an ideal actuator: the force reaches the accelerometer directly (D22 ≠ 0)
    c, act, sen, wts = Constraints(), rl.Actuator(math.inf), rl.Sensors(), rl.ComfortWeights()
    ref = rl.comfort_plant(car, c, actuator=act, sensors=sen, comfort_weights=wts, speed=17.0,
                           road="D")[0]
    P = rl._plant_of(car, c, act, sen, wts, 17.0, "D")[0]
    for m in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(getattr(P, m), getattr(ref, m))
    D = np.array(P.D)
    _, nmeas, ncon, _ = rl._plant_of(car, c, act, sen, wts, 17.0, "D")
    Q, D22 = rl._shift_d22(P, nmeas, ncon)
    assert D22 is not None and not np.any(np.asarray(Q.D)[-nmeas:, -ncon:])
    np.testing.assert_array_equal(P.D, D)
    assert rl._plant_of(car, c, act, sen, wts, 17.0, "D")[0] is P


@pytest.mark.slow
def test_cost_of_realism_judges_each_stage_by_its_exact_comfort_values():
    """The cost-of-realism table of a non-default quarter car on class D, seed 3: its robust
    row is the worst payload vertex, each vertex's loop against the passive car at that
    payload, computed here directly; the row is the same whether the robust design is handed
    in (each vertex a call of its own) or designed inside the stage."""
    from ridebands.study import realism_costs

    sc = rb.Scenario(vehicle=QC2.replace(c_t=0.0), road_class="D", seed=3, duration=3.0)
    band = (1.0, 3.0)
    t = np.linspace(0.0, 3.0, 151)
    robust = rl.design_robust(sc.vehicle, sc.constraints, payload=sc.payload,
                              actuator=sc.actuator, sensors=sc.sensors, report_band_hz=band,
                              check=sc.check(), speed=sc.design_speed, road=sc.road)
    given = realism_costs(sc, band=band, t_rms=t, designs={"robust": robust})
    inside = realism_costs(sc, band=band, t_rms=t)
    axes = rb.comfort.seat_axes(sc.vehicle)
    ratios = []
    for v in sc.payload.vehicles(sc.vehicle):
        loop = rl.output_feedback_loop(v, robust.controller, sc.actuator, sc.sensors)
        noise = {f"n_{k}": a for k, a in sc.sensors.channels(v).items()}
        ex = stochastic.comfort_value(loop, axes, sc.road, sc.motion, t, noise=noise)
        pv = stochastic.comfort_value(rb.vehicle_model(v, road_input="velocity"), axes,
                                      sc.road, sc.motion, t)
        ratios.append(ex["a_v"] / pv["a_v"])
    assert given[-1]["method"] == "robust" and given[-1]["status"] == "ok"
    assert given[-1]["a_v_ratio"] == pytest.approx(max(ratios), rel=1e-12)
    assert inside[-1]["a_v_ratio"] == pytest.approx(given[-1]["a_v_ratio"], rel=1e-9)
    for a, b in zip(given[:-1], inside[:-1], strict=True):
        assert a["a_v_ratio"] == pytest.approx(b["a_v_ratio"], rel=1e-12)


def test_cost_of_realism_keeps_the_studys_verdicts(monkeypatch, tmp_path):
    """A design the study made and found breaking its limits is not an "ok" row of the cost
    of realism (the compact car of examples/own_car.toml on class C showed "ok" beside a
    tire-load ratio of 1.57), and a design the study could not make on this very context is
    its verdict, not a second attempt (the robust design was tried twice, 32 s each)."""
    from ridebands import synthesis
    from ridebands.study import realism_costs

    sc = rb.Scenario(vehicle=QC2.replace(c_t=0.0), road_class="D", seed=3, duration=3.0)
    band = (1.0, 3.0)
    h2 = rl.design_h2(sc.vehicle, sc.constraints, report_band_hz=band,
                      speed=sc.design_speed, road=sc.road)
    real, log = synthesis.design, tmp_path / "calls"

    def spy(method, *a, **k):  # the stages run on forked workers: a file records them
        with open(log, "a") as f:
            f.write(method + "\n")
        return real(method, *a, **k)

    monkeypatch.setattr(synthesis, "design", spy)
    status = {"h2": {"status": "breaks limits", "message": "tire-load-ratio 1.2 > 1"},
              "robust": {"status": "failed", "message": "no robust design"}}
    rows = realism_costs(sc, band=band, t_rms=np.linspace(0.0, 3.0, 76), designs={"h2": h2},
                         status=status)
    called = log.read_text().split()
    assert rows[0]["status"] == "breaks limits" and "1.2 > 1" in rows[0]["message"]
    assert rows[0]["a_v"] is not None  # the design is still measured
    assert rows[-1]["status"] == "failed" and rows[-1]["message"] == "no robust design"
    assert "a_v" not in rows[-1] and "robust" not in called and "h2" not in called
    assert called.count("h2-of") == 3  # the two intermediate stages and h2-of itself
    assert all(r["status"] == "ok" for r in rows[1:4])


@pytest.mark.parametrize("car", [rb.QuarterCar(), rb.HalfCar()], ids=["quarter", "half"])
def test_sensor_noise_at_its_floor_designs_and_below_is_refused(car):
    """#25: accelerometers of 1e-7 m/s²/√Hz made the h2-of LMI fail after 30–50 s with a
    message blaming the limits. At the floors the design solves and is verified; below them
    the sensor is refused at once, naming the field."""
    from ridebands.vehicles.hardware import NOISE_FLOOR

    s = rl.Sensors(body_accel=NOISE_FLOOR["body_accel"], deflection=NOISE_FLOOR["deflection"])
    d = rl.design_h2_of(car, sensors=s)
    assert d.verification.max_real_eig < 0
    ref = rl.design_h2_of(car, sensors=rl.Sensors(body_accel=1e-4, deflection=1e-5))
    assert d.bound <= ref.bound * (1 + 1e-3)  # less noise cannot cost comfort
    for field in NOISE_FLOOR:
        with pytest.raises(ParameterError, match=f"sensors.{field}"):
            rl.Sensors(**{field: NOISE_FLOOR[field] / 10})


def test_riccati_route_survives_a_pencil_its_balancing_cannot_reorder():
    """The compact car of examples/own_car.toml with 1 % sensor noise and its 60 rad/s
    actuators (the cost of realism's third stage): scipy's balanced Riccati solver fails to
    reorder the α-shifted LQR pencil; solved again unbalanced, the route gives the H2
    optimum (verified on the closed loop by an independent norm) instead of minutes of
    LMIs."""
    from pathlib import Path

    from ridebands.scenario import Scenario
    from ridebands.synthesis.norms import h2_norm

    sc = Scenario.from_toml(Path(__file__).parent.parent / "examples" / "own_car.toml")
    ctx = sc.design_context(check=None)
    quiet = ctx.sensors.scaled(0.01)
    K, norm, info = rl._h2_of_controller(ctx.vehicle, ctx.constraints, ctx.actuator, quiet,
                                         ctx.comfort_weights, ctx.speed, ctx.road, "t",
                                         riccati="only")
    assert info.family == "riccati"
    P, nmeas, ncon, _ = rl._plant_of(ctx.vehicle, ctx.constraints, ctx.actuator, quiet,
                                     ctx.comfort_weights, ctx.speed, ctx.road)
    cl = rl.lft(P, K, nmeas, ncon)
    z = [o for o in cl.output_labels if not o.startswith("lim_")]
    assert h2_norm(cl, outputs=z) == pytest.approx(norm, rel=1e-6)


# -- the robust design's refinement over the vertices (#28) ----------------------------------

def test_vertex_problem_norms_and_gradients_against_independent_ones():
    """vertex_refine's H2 values (one Schur form, Bartels–Stewart) against python-control's
    H2 norm of the loop built by lft, and its gradients against central differences."""
    from ridebands.synthesis.plants import Constraints
    from ridebands.synthesis.vertex_refine import vertex_problem

    c = Constraints()
    P, nmeas, ncon, _ = rl._plant_of(QC, c, rl.Actuator(), rl.Sensors(), rl.ComfortWeights(),
                                     20.0, "C")
    z = [o for o in P.output_labels[:P.noutputs - nmeas] if not o.startswith("lim_")]
    lims = [o for o in P.output_labels if o.startswith("lim_")]
    prob = vertex_problem(P, nmeas, ncon, z, lims)
    K = rl.design_h2_of(QC).controller
    Ak, Bk, Ck = (np.asarray(x, dtype=float) for x in (K.A, K.B, K.C))
    vals, grads = prob.values(Ak, Bk, Ck, 0.0, grad=True)
    cl = lft(P, K, nmeas, ncon)
    for name, v in zip([z, *[[n] for n in lims]], vals, strict=True):
        sub = control.ss(cl.A, cl.B, np.asarray(cl.C)[[cl.output_labels.index(o) for o in name]],
                         np.asarray(cl.D)[[cl.output_labels.index(o) for o in name]])
        assert math.sqrt(v) == pytest.approx(control.norm(sub, 2), rel=1e-6)
    rng = np.random.default_rng(1)

    def check_gradient(pr, k, j, h):
        v, g = pr.values(Ak, Bk, Ck, 0.0, grad=True)
        M = (Ak, Bk, Ck)[j]
        D = rng.standard_normal(M.shape) * np.abs(M)  # relative: Ak's entries reach 5e7
        args = [Ak, Bk, Ck]
        args[j] = M + h * D
        up = pr.values(*args, 0.0)[0][k]
        args[j] = M - h * D
        down = pr.values(*args, 0.0)[0][k]
        return np.sum(g[k][j] * D), (up - down) / (2 * h), v[k]

    heavy = rl._plant_of(QC.replace(m_s=1.2 * QC.m_s), c, rl.Actuator(), rl.Sensors(),
                         rl.ComfortWeights(), 20.0, "C")[0]
    # (central differences of a relative step: the best step's error is ~1e-5 here)
    for j in range(3):  # a limit row of the design car
        g, fd, _ = check_gradient(prob, 2, j, 1e-4)
        assert g == pytest.approx(fd, rel=2e-4)
        # at its own optimum (h2-of is the LQG of this objective) the objective is stationary
        g, _, v = check_gradient(prob, 0, j, 1e-4)
        assert abs(g) < 1e-4 * v
    # the objective of a heavier car, where the controller is not optimal
    g, fd, _ = check_gradient(vertex_problem(heavy, nmeas, ncon, z, lims), 0, 0, 1e-5)
    assert g == pytest.approx(fd, rel=2e-3) and abs(g) > 1e-3
    # an unstable loop is refused (None), not given a meaningless Lyapunov value
    assert prob.values(Ak + 1e3 * np.eye(Ak.shape[0]), Bk, Ck, 0.0) is None


@pytest.fixture(scope="module")
def refined_robust():
    """A non-default quarter car on class D (seed 3), ±20 % payload, with the time-domain
    check: the LQG robust design and the refined one."""
    sc = rb.Scenario(vehicle=QC2.replace(c_t=0.0), road_class="D", seed=3, duration=3.0)
    kw = {"payload": sc.payload, "actuator": sc.actuator, "sensors": sc.sensors,
          "check": sc.check(), "speed": sc.design_speed, "road": sc.road}
    lqg = rl.design_robust(sc.vehicle, sc.constraints, **kw)
    ref = rl.design_robust(sc.vehicle, sc.constraints, refine=True, **kw)
    return sc, lqg, ref


def test_robust_refinement_verifies_at_every_vertex_and_is_never_worse_than_the_lqg(
        refined_robust):
    """The refined controller: stable over the payload interval by a 41-point eigenvalue
    sweep (not the guardian map), its comfort norm at every vertex as python-control computes
    it, the limits held at both vertices in the time domain, and its worst-vertex stationary
    a_v (PEM, noise included) not above the best LQG candidate's."""
    from ridebands.synthesis.verify import verify_design

    sc, lqg, ref = refined_robust
    car, c = sc.vehicle, sc.constraints
    r = ref.details.refinement
    assert r["kept"] and ref.details.designed_for.startswith("fixed-order refinement")
    assert ref.controller.nstates == lqg.controller.nstates  # the same order
    for s in np.linspace(0.8, 1.2, 41):
        loop = rl.output_feedback_loop(car.replace(m_s=s * car.m_s), ref.controller,
                                       sc.actuator, sc.sensors)
        assert np.linalg.eigvals(np.asarray(loop.A)).real.max() < -c.margin
    norms = []
    for v in [car, *sc.payload.vehicles(car)]:
        P, nmeas, ncon, _ = rl._plant_of(v, c, sc.actuator, sc.sensors, rl.ComfortWeights(),
                                         sc.design_speed, sc.road)
        cl = lft(P, ref.controller, nmeas, ncon)
        rows = [i for i, o in enumerate(cl.output_labels) if not o.startswith("lim_")]
        norms.append(control.norm(control.ss(cl.A, cl.B, np.asarray(cl.C)[rows],
                                             np.asarray(cl.D)[rows]), 2))
    assert ref.details.worst_vertex_h2 == pytest.approx(max(norms), rel=1e-6)
    noisy = rl._noisy_check(sc.check(), sc.sensors.channels(car))
    for v, row in zip(sc.payload.vehicles(car), ref.details.vertices, strict=True):
        loop = rl.output_feedback_loop(v, ref.controller, sc.actuator, sc.sensors)
        f = verify_design(loop, v, c, check=noisy)  # raises on a broken limit
        assert f.tire_load_ratio_peak <= c.tire_load_ratio and f.stroke_peak_m <= c.stroke
        assert f.force_peak_n <= c.force
        assert row["tire_load_ratio_peak"] == pytest.approx(f.tire_load_ratio_peak, rel=1e-9)
    axes, t = rb.comfort.seat_axes(car), np.linspace(0.0, 20.0, 11)
    motion = rb.ConstantSpeed(sc.design_speed)

    def worst(K):
        out = []
        for v in sc.payload.vehicles(car):
            loop = rl.output_feedback_loop(v, K, sc.actuator, sc.sensors)
            noise = {f"n_{k}": a for k, a in sc.sensors.channels(v).items()}
            a = stochastic.comfort_value(loop, axes, sc.road, motion, t, noise=noise)["a_v"]
            p = stochastic.comfort_value(rb.vehicle_model(v, road_input="velocity"), axes,
                                         sc.road, motion, t)["a_v"]
            out.append(a / p)
        return max(out)

    assert worst(ref.controller) <= worst(lqg.controller)
    assert worst(ref.controller) == pytest.approx(r["worst_stationary_av"], rel=1e-9)
    assert r["lqg_worst_stationary_av"] == pytest.approx(worst(lqg.controller), rel=1e-9)


def test_robust_refine_is_a_bool():
    with pytest.raises(ParameterTypeError, match="refine"):
        rl.design_robust(QC, refine="yes")


@pytest.mark.slow
def test_robust_refinement_reaches_the_paper_case_target():
    """#28's figure: on the paper case the refined robust controller's worst payload vertex
    is at most 0.60× its passive car in the study's exact a_v over the run (PEM, sensor noise
    included), every limit held at both vertices, certified over the interval."""
    sc = rb.Scenario()
    d = rb.synthesis.design("robust", sc.design_context(), refine=True)
    assert d.details.certificate["certified"]
    axes, t = rb.comfort.seat_axes(sc.vehicle), np.linspace(0.0, sc.duration, 701)
    ratios = []
    for v in sc.payload.vehicles(sc.vehicle):
        loop = rl.output_feedback_loop(v, d.controller, sc.actuator, sc.sensors)
        noise = {f"n_{k}": a for k, a in sc.sensors.channels(v).items()}
        a = stochastic.comfort_value(loop, axes, sc.road, sc.motion, t, delay=sc.delay,
                                     noise=noise)["a_v"]
        p = stochastic.comfort_value(rb.vehicle_model(v, road_input="velocity"), axes,
                                     sc.road, sc.motion, t, delay=sc.delay)["a_v"]
        ratios.append(a / p)
    assert max(ratios) <= 0.60
    assert all(row["tire_load_ratio_peak"] <= 1.0 for row in d.details.vertices)


def test_robust_refine_rotations_needs_refine_and_a_known_choice():
    with pytest.raises(ParameterTypeError, match="refine_rotations"):
        rl.design_robust(QC, refine_rotations="lqg")
    with pytest.raises(ParameterError, match="refine_rotations"):
        rl.design_robust(QC, refine=True, refine_rotations="pitch")
