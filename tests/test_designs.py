"""The vehicle designs on the engine: LQR against control.lqr, FF-H∞ against passive and
EF-H∞, the invariant-point limit, the limits checked on the scenario the caller runs (not the
paper's), scheduling as an LTV loop, the quarter and full car, bad input."""

import json
import math

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands import stochastic
from ridebands.cli import main
from ridebands.errors import DesignError, LimitViolation, ParameterError
from ridebands.scenario import Scenario
from ridebands.synthesis import (
    Constraints,
    TimeDomainCheck,
    band_peak,
    design_ffhinf,
    design_hinf,
    design_lqr,
    design_scheduled,
    hinf_norm,
    state_feedback_loop,
    suspension_plant,
)

CAR = rb.HalfCar()
PASSIVE = rb.half_car_model(CAR, road_input="velocity")
W = ["q_f_dot", "q_r_dot"]


@pytest.fixture(scope="module")
def paper_check():
    return Scenario().check()


def test_plant_is_named_and_normalised():
    c = Constraints()
    P = suspension_plant(CAR, c)
    assert P.input_labels == ["q_f_dot", "q_r_dot", "u_f", "u_r"]
    assert P.output_labels == ["z_c_ddot", "phi_c_ddot", "stroke_f", "stroke_r", "load_f",
                               "load_r", "force_f", "force_r"]
    dc = np.asarray(control.dcgain(P))
    assert dc[2, 2] == pytest.approx(1 / CAR.k_f / c.stroke, rel=1e-9)
    assert dc[6, 2] == pytest.approx(1 / c.force)


def test_closed_loop_agrees_with_the_algebra():
    K = np.random.default_rng(0).standard_normal((2, 8)) * 100
    cl = state_feedback_loop(CAR, K)
    A = np.asarray(PASSIVE.A) + np.asarray(suspension_plant(CAR).B)[:, 2:] @ K
    np.testing.assert_allclose(np.asarray(cl.A), A, rtol=1e-12, atol=1e-9)
    assert cl.output_labels[-2:] == ["u_f", "u_r"] and cl.wheels == CAR.wheels


def test_lqr_equals_control_lqr_and_cuts_wk_rms_by_40_percent(paper_check):
    d = design_lqr(CAR, check=paper_check)
    assert d.details.lqr_relative_difference < 1e-3
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 14, 351)
    aw_p = stochastic.weighted_rms(PASSIVE, "z_c_ddot", "Wk", "C", m, t)["overall"]
    aw = stochastic.weighted_rms(d.closed_loop, "z_c_ddot", "Wk", "C", m, t)["overall"]
    assert aw <= 0.6 * aw_p
    v = d.verified
    assert v["stroke_peak_m"] <= 0.08 and v["tire_load_ratio_peak"] <= 1.0
    assert v["force_peak_n"] <= 2500 and v["time_domain"] == paper_check.label


@pytest.fixture(scope="module")
def band_4_7():
    return design_ffhinf(CAR, band_hz=(4.0, 7.0)), design_hinf(CAR, report_band_hz=(4.0, 7.0))


@pytest.mark.slow
def test_ffhinf_on_4_7_hz(band_4_7):
    ff, ef = band_4_7
    v = ff.verified
    assert v["band_peak"] <= 0.5 * v["passive_band_peak"]
    assert v["band_peak"] <= 0.9 * ef.verified["band_peak"]
    f = np.linspace(4, 7, 3001)
    H = np.asarray(ff.closed_loop[["z_c_ddot"], W](2j * np.pi * f))[0]
    assert np.sqrt((np.abs(H) ** 2).sum(axis=0)).max() == pytest.approx(v["band_peak"],
                                                                         rel=1e-4)
    assert v["band_peak"] <= ff.bound * (1 + 2e-3)
    assert v["max_real_eig"] < -0.1
    assert max(v["gramian_bound_ratio"].values()) <= 1.0 + 1e-6
    assert v["time_domain"] is None  # no case given: only the Gramian bounds


@pytest.mark.slow
def test_tire_hop_points_only_move_through_the_other_axle():
    """Per axle the tire-hop points are invariant (quarter-car fact), but the half car can
    lower |z̈_c/q̇_r| at 8.11 Hz by driving the *front* tire (docs/control.md)."""
    def at(sys, out, inp, f):
        return abs(np.asarray(sys[[out], [inp]](2j * np.pi * f))).max()

    assert at(PASSIVE, "z_c_ddot", "q_r_dot", 8.109) == pytest.approx(3.326, abs=0.01)
    rng = np.random.default_rng(3)
    for _ in range(3):
        K = rng.standard_normal((2, 8)) * 300
        cl = state_feedback_loop(CAR, K)
        if np.max(np.linalg.eigvals(np.asarray(cl.A)).real) < 0:
            assert at(cl, "z_c_ddot", "q_r_dot", 8.109) == pytest.approx(3.33, rel=0.03)
    ff = design_ffhinf(CAR, band_hz=(6.55, 9.25))
    zc = at(ff.closed_loop, "z_c_ddot", "q_r_dot", 8.109)
    if zc < 3.2:
        assert at(ff.closed_loop, "tire_f", "q_r_dot", 8.109) > 100 * at(PASSIVE, "tire_f",
                                                                        "q_r_dot", 8.109)
    assert ff.verified["band_peak"] < ff.verified["passive_band_peak"]


def test_limits_are_checked_on_the_callers_case_not_the_papers():
    """0.1 verified every gain on the paper's case whatever the scenario said: on a class E
    road LQR was reported 'verified' at 0.157 m stroke, tire-load ratio 3.21 and 3053 N.
    Now the check runs on the class E road the caller gives, and breaks are reported with
    the limit and the value."""
    sc = Scenario(road_class="E")
    with pytest.raises(LimitViolation) as e:
        design_lqr(CAR, check=sc.check())
    err = e.value
    assert {"stroke", "tire_load_ratio"} <= set(err.broken)
    value, limit = err.broken["stroke"]
    assert value > limit == 0.08
    assert "class E" in str(err) and "relax" in str(err)
    assert err.design is not None and err.design.verified["time_domain"] == sc.label()
    # on the paper's class C road the same design is within every limit
    d = design_lqr(CAR, check=Scenario().check())
    assert d.verified["stroke_peak_m"] <= 0.08


def test_a_different_wheelbase_is_checked_with_its_own_geometry():
    car = rb.HalfCar(a=0.9, b=1.1)
    sc = Scenario(vehicle=car)
    d = design_lqr(car, check=sc.check())
    assert d.closed_loop.wheels.wheelbase == pytest.approx(2.0)
    # the check used the 2.0 m rear lag: re-simulate on its inputs and compare the peaks
    r = rb.simulate(d.closed_loop, sc.time_grid(), sc.wheel_inputs())
    defl = max(np.abs(r.outputs[list(r.output_labels).index(k)]).max() for k in
               ("defl_f", "defl_r"))
    assert d.verified["stroke_peak_m"] == pytest.approx(defl, rel=1e-12)
    assert sc.wheel_inputs().wheels.wheelbase == pytest.approx(2.0)


def test_a_broken_limit_tightens_the_bounds():
    """After a broken limit the redesign must be more constrained: E, the disturbance energy
    the energy-to-peak bounds hold for, goes up by 1/0.6. It was multiplied by 0.6, which
    loosened them: on this car the redesign then broke the stroke limit worse (0.032 m against
    0.02 m) and the design was refused; now the first redesign holds it."""
    from ridebands.synthesis.designs import with_tightening

    car = rb.QuarterCar(m_s=300.0, k_s=18000.0)
    sc = Scenario(vehicle=car, duration=6.0, road_class="D")
    c = Constraints(stroke=0.02)
    # the first design (E = 0.01) breaks the stroke limit on this road: simulated here
    first = design_ffhinf(car, c, band_hz=(1.0, 3.0))
    r = rb.simulate(first.closed_loop, sc.time_grid(), sc.wheel_inputs())
    assert np.abs(r.outputs[list(r.output_labels).index("defl")]).max() > 0.02
    d = design_ffhinf(car, c, band_hz=(1.0, 3.0), check=sc.check())
    assert d.details.energy_tightened == 1 and d.details.energy == pytest.approx(0.01 / 0.6)
    assert d.verified["stroke_peak_m"] <= 0.02 and d.bound > first.bound
    seen = []

    def once(cc):
        seen.append(cc.energy)
        raise LimitViolation("stroke", broken={"stroke": (0.1, 0.08)})

    with pytest.raises(LimitViolation, match="after tightening the energy bound 2 times"):
        with_tightening(once, Constraints(energy=0.01), check=object())
    assert seen == pytest.approx([0.01, 0.01 / 0.6, 0.01 / 0.36])
    # another road where the tightened bounds become infeasible: the broken design is
    # reported as a limit violation, with the design attached, not as a bare LMI failure
    rough = Scenario(vehicle=car, duration=6.0, road_class="D", seed=3)
    with pytest.raises(LimitViolation, match="infeasible once the energy bound is tight") as e:
        design_ffhinf(car, c, band_hz=(1.0, 3.0), check=rough.check())
    assert e.value.broken and e.value.design is not None  # there: the tire-load ratio, 1.04


def test_quarter_and_full_car_designs():
    qc = rb.QuarterCar()
    chk = Scenario(vehicle=qc, duration=6.0).check()
    d = design_ffhinf(qc, band_hz=(1.0, 3.0), check=chk, family="dilated")
    assert d.verified["band_peak"] < 0.8 * d.verified["passive_band_peak"]
    assert d.K.shape == (1, 4)
    full = rb.FullCar()
    sc = Scenario(vehicle=full, duration=6.0)
    dl = design_lqr(full, check=sc.check())
    assert dl.K.shape == (4, 15) and dl.verified["force_peak_n"] <= 2500
    # the warp mode stays (no force reaches it) and everything else is stable
    lam = np.sort(np.abs(np.linalg.eigvals(np.asarray(dl.closed_loop.A))))
    assert lam[0] < 1e-8 and dl.verified["max_real_eig"] < -0.1


@pytest.mark.slow
def test_infeasible_and_bad_bands():
    with pytest.raises(DesignError, match="stroke"):
        design_ffhinf(CAR, Constraints(stroke=0.001), band_hz=(4.0, 7.0))
    for band in ((7.0, 4.0), (4.0, 60.0), (0.0, 5.0)):
        with pytest.raises(ParameterError, match="band"):
            design_ffhinf(CAR, band_hz=band)


@pytest.mark.slow
def test_scheduled_bank_runs_as_ltv(paper_check):
    d = design_scheduled(CAR, speeds=(7.0, 17.5, 28.0), check=paper_check)
    gains = np.asarray(d.details.gains)
    assert gains.shape == (3, 2, 8)
    np.testing.assert_allclose(d.gain(7.0), gains[0])
    np.testing.assert_allclose(d.gain(0.0), gains[0])  # held below the lowest
    np.testing.assert_allclose(d.gain(12.25), 0.5 * (gains[0] + gains[1]), rtol=1e-12)
    vv = np.array([3.0, 9.0, 20.0, 40.0])
    np.testing.assert_allclose(d.gain(vv), np.stack([d.gain(float(x)) for x in vv]))
    v = d.verified
    assert v["stroke_peak_m"] <= 0.08 and v["tire_load_ratio_peak"] <= 1.0
    assert v["force_peak_n"] <= 2500 and v["max_real_eig"] < -0.1
    # no single band: no in-band peak or H∞ norm is claimed for the bank
    assert np.isnan(v["band_peak"]) and np.isnan(v["hinf"])
    assert d.solver["status"] in ("optimal", "optimal_inaccurate")
    assert len(d.info["statuses"]) == 3
    lo, hi = rb.timefreq.band_at_speed(rb.half_car_model(CAR), "C", 14.0)
    assert 0.5 < lo < hi < 1.5  # at 14 m/s the wheelbase notch removes the wheel hop


def test_design_cli_json(capsys, tmp_path):
    code = main(["design", "--method", "lqr", "--band", "4", "7", "--json", "--out",
                 str(tmp_path)])
    out, _ = capsys.readouterr()
    assert code == 0
    d = json.loads(out)
    for key in ("method", "band_hz", "states", "inputs", "K", "bound", "verified",
                "solve_time_s", "solver"):
        assert key in d
    assert d["inputs"] == ["u_f", "u_r"] and len(d["K"]) == 2 and len(d["K"][0]) == 8
    assert d["states"][0] == "defl_f" and d["solver"]["name"] == "CLARABEL"
    for key in ("band_peak", "passive_band_peak", "hinf", "max_real_eig", "stroke_peak_m",
                "tire_load_ratio_peak", "force_peak_n", "time_domain"):
        assert key in d["verified"]
    assert (tmp_path / "bode_lqr.png").stat().st_size > 10000
    assert main(["design", "--method", "ffhinf", "--band", "9", "3"]) == 2
    assert main(["design", "--band", "4"]) == 2
    assert main(["design", "--method", "lqr", "--road-class", "E"]) == 2  # breaks limits
    err = capsys.readouterr()[1]
    assert "stroke" in err and "class E" in err and "Traceback" not in err


def test_band_peak_helper_matches_a_sweep():
    peak, f = band_peak(PASSIVE, (4.0, 8.0), inputs=W, outputs=["z_c_ddot"])
    assert peak == pytest.approx(4.536, abs=0.005) and 7.7 < f <= 8.0
    assert hinf_norm(PASSIVE, inputs=W, outputs=["z_c_ddot"]) > peak


def test_time_domain_check_validates_its_inputs():
    with pytest.raises(rb.ParameterTypeError):
        TimeDomainCheck("road", np.arange(3.0))
    with pytest.raises(rb.ParameterTypeError):
        design_lqr(CAR, check="paper")


@pytest.mark.parametrize("car", [rb.QuarterCar(), rb.QuarterCar(m_s=450.0, m_u=50.0, c_s=1200.0),
                                 rb.QuarterCar(m_s=300.0, k_s=18000.0)])
def test_ef_hinf_reaches_the_tire_hop_invariant_point(car):
    """EF-H∞ on a quarter car: no force between the masses moves |z̈_s/q̇| at the tire-hop
    frequency √(k_t/m_u), where it equals √(k_t·m_u)/m_s, so that is the floor of the entire
    band; design_hinf keeps the better of its two LMI families and must reach it (#28)."""
    floor = math.sqrt(car.k_t * car.m_u) / car.m_s
    d = design_hinf(car)
    assert floor * (1 - 1e-6) <= d.verified["hinf"] <= 1.01 * floor
    fams = d.details.families
    assert d.verified["hinf"] == min(f["gamma_verified"] for f in fams.values())
    # the closed loop's response at the tire-hop frequency is the passive car's
    f_hop = math.sqrt(car.k_t / car.m_u) / (2 * math.pi)
    H = abs(np.asarray(d.closed_loop[["z_s_ddot"], ["q_dot"]](2j * math.pi * f_hop))).max()
    assert H == pytest.approx(floor, rel=1e-3)


def test_tire_damping_designs_bound_the_spring_part_of_the_tire_load():
    """With c_t > 0 the dynamic tire load passes the road velocity straight through (its
    energy bound is infinite for every controller); the limit is on k_t·(z_u − q), and every
    design family then works (#28). The time-domain check stays on the full load."""
    from ridebands.synthesis import design_h2_of
    from ridebands.synthesis.plants import suspension_plant, tire_spring_load

    car = rb.QuarterCar(c_t=250.0, m_s=320.0)
    G = rb.vehicle_model(car, road_input="velocity")
    assert float(G.D[2, 0]) == -250.0
    spring = tire_spring_load(G, car)
    i = G.state_labels.index("tire_defl")
    assert np.all(spring.D[2] == 0) and spring.C[2, i] == car.k_t
    assert np.count_nonzero(spring.C[2]) == 1
    P = suspension_plant(car)
    lim = P.output_labels.index("load")
    assert np.all(np.asarray(P.D)[lim] == 0)
    assert np.asarray(P.C)[lim, i] == pytest.approx(car.k_t / car.static_tire_loads[0])
    sc = Scenario(vehicle=car, duration=5.0, road_class="C", seed=2)
    chk = sc.check()
    for d in (design_lqr(car, check=chk), design_hinf(car, check=chk),
              design_h2_of(car, check=chk)):
        v = d.verified
        assert all(np.isfinite(list(v["gramian_bound_ratio"].values())))
        assert v["max_real_eig"] < 0 and v["tire_load_ratio_peak"] <= 1.0
        if d.method == "hinf":  # its limits are the energy-to-peak bounds themselves
            assert max(v["gramian_bound_ratio"].values()) <= 1.0 + 1e-6
    # the check's tire load is the full one: k_t·e + c_t·ė from the simulated states
    d = design_lqr(car, check=chk)
    r = rb.simulate(d.closed_loop, chk.timepts, chk.inputs)
    lab = list(r.output_labels)
    tire = r.outputs[lab.index("tire")]
    x = r.states
    e, edot = x[i], np.gradient(x[i], chk.timepts)
    full = car.k_t * e + 250.0 * edot
    assert np.abs(tire).max() / car.static_tire_loads[0] == pytest.approx(
        d.verified["tire_load_ratio_peak"], rel=1e-12)
    # the check's load has the damping share (a finite difference of the state, to 1 %)
    assert np.abs(full).max() == pytest.approx(np.abs(tire).max(), rel=0.01)
    assert np.abs(full - car.k_t * e).max() > 0.05 * np.abs(tire).max()
    # and without tire damping the spring part is the tire load itself
    G0 = rb.vehicle_model(rb.QuarterCar(), road_input="velocity")
    s0 = tire_spring_load(G0, rb.QuarterCar())
    assert np.array_equal(np.asarray(s0.C), np.asarray(G0.C))
    assert np.array_equal(np.asarray(s0.D), np.asarray(G0.D))


def test_ff_hinf_keeps_the_better_of_the_dilated_and_youla_families():
    """design_ffhinf(family="best") also designs by the Youla parametrization under the same
    limits (the dilated gain as its central element) and keeps the lower verified band peak
    (#28); the dynamic state-feedback loop is checked against the feedback formula
    u = (I − K·G_xu)⁻¹·K·G_xw·w at a frequency in the band."""
    car = rb.QuarterCar(m_s=360.0, c_s=1100.0)
    chk = Scenario(vehicle=car, duration=6.0, seed=4).check()
    d = design_ffhinf(car, band_hz=(1.0, 3.0), check=chk, family="best")
    fams = d.details.families
    assert d.verified["band_peak"] <= fams["dilated"]["gamma_verified"] * (1 + 1e-9)
    assert d.details.family == min(fams, key=lambda f: fams[f]["gamma_verified"])
    if d.details.family == "youla":
        K = d.controller
        assert d.K is None and K.nstates == fams["youla"]["controller_order"] > 0
        G = rb.vehicle_model(car, actuators=True, road_input="velocity")
        s_ = 2j * np.pi * 2.0
        n = G.nstates
        A, B, C, D = (np.asarray(x) for x in (G.A, G.B, G.C, G.D))
        X = np.linalg.solve(s_ * np.eye(n) - A, B)  # states from [q_dot, u]
        Kj = np.asarray(K(s_)).reshape(1, n)
        u = np.linalg.solve(np.eye(1) - Kj @ X[:, 1:], Kj @ X[:, :1])
        z = (C @ X + D)[:, :1] + (C @ X + D)[:, 1:] @ u
        i = d.closed_loop.output_labels.index("z_s_ddot")
        got = np.asarray(d.closed_loop[["z_s_ddot"], ["q_dot"]](s_)).ravel()[0]
        assert got == pytest.approx(z[G.output_labels.index("z_s_ddot"), 0], rel=1e-8)
        assert d.closed_loop.output_labels[-1] == "u" and i == 0
        assert max(d.verified["gramian_bound_ratio"].values()) <= 1 + 1e-5
    assert d.verified["time_domain"] == chk.label


def test_the_per_method_results_are_typed_fields():
    """#23: ``Design.details`` is a frozen dataclass per method family; ``to_dict()`` gives
    the keys of ``ridebands design --json``; ``extra`` (the old string-keyed dict) still reads
    the same values, with a DeprecationWarning; the details survive pickling (worker
    processes, the cache)."""
    import dataclasses
    import pickle

    from ridebands.synthesis.details import HinfDetails, LQRDetails

    car = rb.QuarterCar()
    d = design_lqr(car, lqr_weights={"stroke": 2.0})
    assert isinstance(d.details, LQRDetails)
    assert d.details.lqr_weights["stroke"] == 2.0 and d.details.energy_tightened == 0
    # the gain is the Riccati one: the typed figure is the relative difference to control.lqr
    P = suspension_plant(car)
    w = d.details.lqr_weights
    scale = np.array([1.0, w["stroke"], w["load"], w["force"]])[:, None]
    C1, D12 = np.asarray(P.C) * scale, (np.asarray(P.D) * scale)[:, -1:]
    K_lqr, _, _ = control.lqr(P.A, np.asarray(P.B)[:, -1:], C1.T @ C1, D12.T @ D12, C1.T @ D12)
    rel = np.linalg.norm(d.K + K_lqr) / np.linalg.norm(K_lqr)
    assert d.details.lqr_relative_difference == pytest.approx(rel, rel=1e-3, abs=1e-9)
    j = d.to_dict()
    assert j["weights"] == w and j["h2_norm"] == d.details.h2_norm and "lqr_weights" not in j
    assert json.loads(json.dumps(j))["energy"] == d.details.energy
    with pytest.warns(DeprecationWarning, match="details"):
        old = d.extra
    assert old["weights"] == w and old["lqr_relative_difference"] == rel
    with pytest.raises(TypeError):
        old["h2_norm"] = 0.0  # read-only
    with pytest.warns(DeprecationWarning, match="LQRDetails"):
        assert d.details["h2_norm"] == d.details.h2_norm and "energy" in d.details
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.details.h2_norm = 0.0
    assert pickle.loads(pickle.dumps(d)).details == d.details
    h = design_hinf(car)
    assert isinstance(h.details, HinfDetails) and h.details.family in h.details.families
    assert h.details.gamma_verified == pytest.approx(h.details.families[h.details.family]
                                                     ["gamma_verified"], rel=1e-6)
    with pytest.raises(rb.errors.ParameterTypeError, match="details"):
        dataclasses.replace(d, details={"weights": w})
