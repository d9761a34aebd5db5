"""Every design judged against the limit of performance of its own objective (#28)."""

import math

import numpy as np
import pytest

import ridebands as rb
from ridebands.synthesis import design_hinf, design_lqr, h2syn
from ridebands.synthesis.designs import _weighted_plant
from ridebands.synthesis.gap import design_optimality
from ridebands.synthesis.plants import Constraints


def test_ef_hinf_on_a_quarter_car_sits_on_the_invariant_point():
    """The frequency-wise lower bound of the entire-band H∞ objective is the tire-hop
    invariant point √(k_t·m_u)/m_s, and design_hinf reaches it."""
    car = rb.QuarterCar(m_s=420.0, k_t=180000.0)
    o = design_optimality(design_hinf(car))
    floor = math.sqrt(car.k_t * car.m_u) / car.m_s
    assert o["objective"] == "hinf" and o["lower_kind"].startswith("frequency-wise")
    # it binds at the tire-hop frequency √(k_t/m_u)
    assert f"{math.sqrt(car.k_t / car.m_u) / (2 * math.pi):.3f} Hz" in o["lower_kind"]
    assert o["limit_lower"] == pytest.approx(floor, rel=1e-4)
    assert o["limit_lower"] <= o["limit_upper"] * (1 + 1e-6)
    assert 0 <= o["gap_lower"] < 2e-3


def test_lqr_is_at_its_riccati_optimum_checked_by_scipy():
    """LQR has no hard limit: its optimum is the Riccati one, computed here by scipy's
    solve_continuous_are (the H2 norm² of the optimal state feedback is trace(B1ᵀ X B1))."""
    import scipy.linalg

    car = rb.HalfCar(m_c=720.0, c_f=900.0)
    d = design_lqr(car)
    o = design_optimality(d)
    P, _ = _weighted_plant(car, Constraints(), d.details.lqr_weights)
    A, B = np.asarray(P.A), np.asarray(P.B)
    nu = 2
    B1, B2 = B[:, :-nu], B[:, -nu:]
    C, D12 = np.asarray(P.C), np.asarray(P.D)[:, -nu:]
    X = scipy.linalg.solve_continuous_are(A, B2, C.T @ C, D12.T @ D12, s=C.T @ D12)
    ref = math.sqrt(np.trace(B1.T @ X @ B1))
    assert o["limit_lower"] == pytest.approx(ref, rel=1e-7)
    assert o["value"] == pytest.approx(ref, rel=1e-7) and o["gap"] == 0.0


def test_a_design_off_the_optimum_is_reported_as_such():
    """An H2 problem whose design is not the optimum (a detuned gain) gets a positive gap:
    the check is not vacuous."""
    car = rb.QuarterCar()
    d = design_lqr(car)
    P, _ = _weighted_plant(car, Constraints(), d.details.lqr_weights)
    _, _, opt, _ = h2syn(P, 0, 1, state_feedback=True)
    d.details = d.details.replace(h2_norm=1.05 * opt)  # as if the design were 5 % worse
    o = design_optimality(d)
    assert o["gap"] == pytest.approx(0.05, abs=1e-3) and o["limit_lower"] == pytest.approx(opt)


def test_methods_without_a_bound_say_why():
    sc = rb.Scenario(vehicle=rb.QuarterCar(), duration=2.0)
    d = rb.synthesis.design("passive-opt", sc.vehicle, sc.constraints, check=sc.check(),
                            **sc.design_options("passive-opt"))
    o = design_optimality(d)
    assert o["objective"] is None and "passive" in o["reason"]
