"""Active-suspension LMI designs: LQR against control.lqr, FF-H∞ against passive and EF-H∞,
the invariant-point limit, constraints in the time domain, scheduling, bad input."""

import json

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands import stochastic
from ridebands.cli import main
from ridebands.errors import DesignError
from ridebands.synthesis import (
    Constraints,
    band_peak,
    closed_loop,
    design_ffhinf,
    design_hinf,
    design_lqr,
    design_scheduled,
    hinf_norm,
    plant,
)
from ridebands.synthesis.lqr import lqr_weights

CAR = rb.HalfCar()
PASSIVE = rb.half_car_model(CAR, road_input="velocity")


def test_plant_is_named_and_normalised():
    c = Constraints()
    P = plant(CAR, c)
    assert P.input_labels == ["q_f_dot", "q_r_dot", "u_f", "u_r"]
    assert P.output_labels == ["z_c_ddot", "phi_c_ddot", "stroke_f", "stroke_r", "load_f",
                               "load_r", "force_f", "force_r"]
    dc = np.asarray(control.dcgain(P))
    # a static 1 N front force extends the front suspension by 1/k_f: normalised by the stroke
    assert dc[2, 2] == pytest.approx(1 / CAR.k_f / c.stroke, rel=1e-9)
    assert dc[6, 2] == pytest.approx(1 / c.force)


def test_closed_loop_and_norms_agree_with_python_control():
    K = np.random.default_rng(0).standard_normal((2, 8)) * 100
    cl = closed_loop(CAR, K)
    A = np.asarray(PASSIVE.A) + np.asarray(plant(CAR).B)[:, 2:] @ K
    np.testing.assert_allclose(np.asarray(cl.A), A, rtol=1e-12, atol=1e-9)
    assert cl.output_labels[-2:] == ["u_f", "u_r"]
    # H∞ norm against an independent dense sweep (control.system_norm cannot take this
    # non-square system: its Hamiltonian needs D square)
    f = np.geomspace(0.01, 500, 200000)
    H = np.asarray(PASSIVE[["z_c_ddot"], ["q_f_dot", "q_r_dot"]](2j * np.pi * f))[0]
    assert hinf_norm(PASSIVE) == pytest.approx(np.sqrt((np.abs(H) ** 2).sum(axis=0)).max(),
                                               rel=1e-6)


def test_lqr_equals_control_lqr_and_cuts_wk_rms_by_40_percent():
    d = design_lqr(CAR)
    P = plant(CAR)
    C1, D12 = lqr_weights(P)
    K_lqr, _, _ = control.lqr(P.A, np.asarray(P.B)[:, 2:], C1.T @ C1, D12.T @ D12, C1.T @ D12)
    np.testing.assert_allclose(d.K, -K_lqr, rtol=1e-3, atol=1e-3 * np.abs(K_lqr).max())
    m = rb.ConstantAcceleration(2.0)
    t = np.linspace(0, 14, 351)
    aw_p = stochastic.weighted_rms(PASSIVE, "z_c_ddot", "Wk", "C", m, t)["overall"]
    aw = stochastic.weighted_rms(d.closed_loop, "z_c_ddot", "Wk", "C", m, t)["overall"]
    assert aw <= 0.6 * aw_p
    v = d.verified
    assert v["stroke_peak_m"] <= 0.08 and v["tire_load_ratio_peak"] <= 1.0
    assert v["force_peak_n"] <= 2500


@pytest.fixture(scope="module")
def band_4_7():
    return design_ffhinf(CAR, band_hz=(4.0, 7.0)), design_hinf(CAR, report_band=(4.0, 7.0))


def test_ffhinf_on_4_7_hz(band_4_7):
    ff, ef = band_4_7
    v = ff.verified
    assert v["band_peak"] <= 0.5 * v["passive_band_peak"]
    assert v["band_peak"] <= 0.9 * ef.verified["band_peak"]
    assert v["band_peak"] <= ff.bound * (1 + 1e-3)  # the certificate holds on a dense sweep
    # independent sweep with python-control's frequency response
    f = np.linspace(4, 7, 301)
    H = np.asarray(ff.closed_loop[["z_c_ddot"], ["q_f_dot", "q_r_dot"]](2j * np.pi * f))[0]
    assert np.sqrt((np.abs(H) ** 2).sum(axis=0)).max() == pytest.approx(v["band_peak"], rel=1e-3)
    assert v["max_real_eig"] < -0.1
    assert v["stroke_peak_m"] <= 0.08 and v["tire_load_ratio_peak"] <= 1.0
    assert v["force_peak_n"] <= 2500
    # the energy-to-peak bounds of the certificate hold for the Gramian too
    assert max(v["gramian_bound_ratio"].values()) <= 1.0 + 1e-6


def test_tire_hop_points_only_move_through_the_other_axle():
    """The DFD band of the paper case contains the tire-hop points (8.11, 8.26 Hz). Per axle
    they are invariant (quarter-car fact), but the half-car can lower |z̈_c/q̇_r| at 8.11 Hz by
    driving the *front* tire: the design that does so pays with front tire load. Passive and
    random gains keep 3.33 there; a design below it must load the other tire heavily."""
    def at(sys, out, inp, f):
        return abs(np.asarray(sys[[out], [inp]](2j * np.pi * f))).max()

    assert at(PASSIVE, "z_c_ddot", "q_r_dot", 8.109) == pytest.approx(3.326, abs=0.01)
    rng = np.random.default_rng(3)
    for _ in range(3):  # random stabilising-ish gains leave it nearly unchanged
        K = rng.standard_normal((2, 8)) * 300
        cl = closed_loop(CAR, K)
        if np.max(np.linalg.eigvals(np.asarray(cl.A)).real) < 0:
            assert at(cl, "z_c_ddot", "q_r_dot", 8.109) == pytest.approx(3.33, rel=0.03)
    ff = design_ffhinf(CAR, band_hz=(6.55, 9.25))
    zc = at(ff.closed_loop, "z_c_ddot", "q_r_dot", 8.109)
    if zc < 3.2:
        assert at(ff.closed_loop, "tire_f", "q_r_dot", 8.109) > 100 * at(PASSIVE, "tire_f",
                                                                        "q_r_dot", 8.109)
    v = ff.verified
    assert v["band_peak"] < v["passive_band_peak"]
    assert v["tire_load_ratio_peak"] <= 1.0


def test_infeasible_and_bad_bands():
    with pytest.raises(DesignError, match="infeasible|relax"):
        design_ffhinf(CAR, Constraints(stroke=0.001), band_hz=(4.0, 7.0))
    for band in ((7.0, 4.0), (4.0, 60.0), (0.0, 5.0)):
        with pytest.raises(DesignError, match="band"):
            design_ffhinf(CAR, band_hz=band)


def test_scheduled_bank_runs_as_ltv():
    d = design_scheduled(CAR, speeds=(7.0, 17.5, 28.0), sigmas=(1.0,))
    assert len(d.extra["gains"]) == 3
    np.testing.assert_allclose(d.gain(7.0), d.extra["gains"][0])
    np.testing.assert_allclose(d.gain(0.0), d.extra["gains"][0])  # held below the lowest
    mid = 0.5 * (np.asarray(d.extra["gains"][0]) + np.asarray(d.extra["gains"][1]))
    np.testing.assert_allclose(d.gain(12.25), mid, rtol=1e-12)  # linear in v
    v = d.verified
    assert v["stroke_peak_m"] <= 0.08 and v["tire_load_ratio_peak"] <= 1.0
    assert v["force_peak_n"] <= 2500 and v["max_real_eig"] < -0.1
    # at 14 m/s the wheelbase notch removes the wheel hop: the band there is the body bounce
    from ridebands.synthesis import band_at_speed

    lo, hi = band_at_speed(CAR, 14.0)
    assert 0.5 < lo < hi < 1.5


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
    assert d["states"][0] == "defl_f" and d["solver"] == "CLARABEL"
    for key in ("band_peak", "passive_band_peak", "hinf", "max_real_eig", "stroke_peak_m",
                "tire_load_ratio_peak", "force_peak_n"):
        assert key in d["verified"]
    assert (tmp_path / "bode_lqr.png").stat().st_size > 10000
    assert main(["design", "--method", "ffhinf", "--band", "9", "3"]) == 2
    assert main(["design", "--band", "4"]) == 2
    capsys.readouterr()


def test_band_peak_helper_matches_a_sweep():
    peak, f = band_peak(PASSIVE, (4.0, 8.0))
    assert peak == pytest.approx(4.536, abs=0.005) and 7.7 < f <= 8.0
