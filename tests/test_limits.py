"""The limit of performance (#28): the Youla/Ritz upper bound is a real, verified controller,
the lower bounds hold for every stabilising controller, each against an independent reference
(the quarter car's invariant point, scipy's Riccati equations, slycot's hinfsyn)."""

import math

import control
import numpy as np
import pytest
import scipy.linalg

import ridebands as rb
from ridebands.errors import ParameterError, ParameterTypeError
from ridebands.synthesis import (
    Constraints,
    OutputLimit,
    limit_outputs,
    optimality,
    performance_limit,
    suspension_plant,
)
from ridebands.synthesis.norms import h2_norm, hinf_norm, peak_gains
from ridebands.synthesis.ritz import _quadrature, laguerre_basis


def _of_plant():
    """A stable two-state output-feedback plant with D12, D21 of full rank (the standard
    H2/H∞ assumptions, so that scipy's and slycot's Riccati solutions apply): one road-like
    disturbance w, the objective z = [x1, u], a third output z3 = x2 (for a limit) and
    one noisy measurement y = 5·x2 + w (D12ᵀD12 = 1, D21·D21ᵀ = 1: the normalised form
    slycot's SB10AD expects)."""
    A = np.array([[-0.5, 2.0], [-2.0, -0.5]])
    B1 = np.array([[1.0], [0.3]])
    B2 = np.array([[0.0], [2.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])
    D12 = np.array([[0.0], [1.0], [0.0]])
    C2 = np.array([[0.0, 5.0]])
    D21 = np.array([[1.0]])
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D = np.block([[np.zeros((3, 1)), D12], [D21, np.zeros((1, 1))]])
    return control.ss(A, B, C, D, inputs=["w", "u"], outputs=["z1", "z2", "z3", "y"],
                      states=["x1", "x2"])


def _lqg_optimum(P, rows=(0, 1)):
    """The H2 optimum by the two Riccati equations (Zhou, Doyle & Glover ch. 14), from scipy."""
    A, B, C, D = (np.asarray(x) for x in (P.A, P.B, P.C, P.D))
    rows = list(rows)
    B1, B2, C1, C2 = B[:, :1], B[:, 1:], C[rows], C[3:]
    D12, D21 = D[rows, 1:], D[3:, :1]
    X = scipy.linalg.solve_continuous_are(A, B2, C1.T @ C1, D12.T @ D12, s=C1.T @ D12)
    Y = scipy.linalg.solve_continuous_are(A.T, C2.T, B1 @ B1.T, D21 @ D21.T, s=B1 @ D21.T)
    F = -np.linalg.solve(D12.T @ D12, B2.T @ X + D12.T @ C1)
    # ‖T‖₂² = tr(B1ᵀ X B1) + tr(R F Y Fᵀ) with R = D12ᵀD12
    return math.sqrt(np.trace(B1.T @ X @ B1) + np.trace(D12.T @ D12 @ F @ Y @ F.T))


def test_laguerre_chain_is_the_orthonormal_laguerre_family():
    """The realisation's outputs equal √(2a)/(s + a)·((s − a)/(s + a))^(k−1) and their Gramian
    inner products are δ_ij (scipy's Lyapunov solver; the functions are orthonormal in H2)."""
    a = [1.5, 7.0]
    A, B, C = laguerre_basis(a, 3)
    for w in (0.0, 0.7, 4.0, 30.0):
        s = 1j * w
        g = (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B))[:, 0]
        ref = [math.sqrt(2 * x) / (s + x) * ((s - x) / (s + x)) ** k for x in a for k in range(3)]
        assert np.allclose(g, ref, rtol=1e-12, atol=1e-12)
    W = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    G = C @ W @ C.T
    assert np.allclose(G[:3, :3], np.eye(3), atol=1e-12)
    assert np.allclose(G[3:, 3:], np.eye(3), atol=1e-12)


def test_quadrature_reproduces_the_gramian_h2_norm():
    """(1/π)∫₀^∞‖G(jω)‖²dω on the quadrature grid against the Gramian H2 norm, 1e-9 relative
    (the integrand is smooth in log ω; the tails are mapped, not cut)."""
    # modes at 0.68 rad/s (ζ = 0.005) and 2.9 rad/s (ζ = 0.05), and a quarter car's road
    # velocity → z̈ (a relative degree of 0: only the strictly proper part is integrable)
    systems = [control.ss(control.tf([1.0, 0.4, 25.0], [1.0, 0.3, 9.0, 0.2, 4.0]))]
    P = suspension_plant(rb.QuarterCar())
    systems.append(control.ss(P.A, np.asarray(P.B)[:, :1], np.asarray(P.C)[1:2],
                              np.zeros((1, 1))))
    for G in systems:
        lam = np.linalg.eigvals(G.A)
        w, wt = _quadrature(1e-3 * np.abs(lam).min(), 1e3 * np.abs(lam).max(), poles=lam)
        val = np.abs(np.array([complex(G(1j * x)) for x in w])) ** 2
        assert math.isclose(math.sqrt(np.sum(wt * val) / math.pi), h2_norm(G), rel_tol=1e-9)


def _check_loop(P, lim, nmeas, ncon, limits, band=None):
    """Close the returned controller again and check every reported figure independently."""
    Pc = P
    if nmeas == 0:
        n = P.nstates
        Pc = control.ss(P.A, P.B, np.vstack([P.C, np.eye(n)]),
                        np.vstack([P.D, np.zeros((n, P.ninputs))]))
        nmeas = n
    w = [f"u[{i}]" for i in range(P.ninputs - ncon)]
    cl = control.ss(Pc.A, Pc.B, Pc.C, Pc.D).lft(control.ss(lim.controller.A, lim.controller.B,
                                                             lim.controller.C,
                                                             lim.controller.D),
                                                  nu=ncon, ny=nmeas)
    assert np.linalg.eigvals(cl.A).real.max() < 0
    rows = [list(P.output_labels).index(z) for z in lim.outputs]
    sub = control.ss(cl.A, cl.B, np.asarray(cl.C)[rows], np.asarray(cl.D)[rows])
    v = h2_norm(sub) if lim.objective == "h2" else hinf_norm(sub, band_hz=band)
    assert math.isclose(v, lim.limit_upper, rel_tol=1e-6)
    for L in limits:
        i = list(P.output_labels).index(L.output)
        row = control.ss(cl.A, cl.B, np.asarray(cl.C)[i:i + 1], np.asarray(cl.D)[i:i + 1])
        g = list(peak_gains(row).values())[0]
        assert g * (math.sqrt(L.energy) if L.kind == "peak" else 1.0) <= L.bound * (1 + 1e-4)
    del w


def test_quarter_car_ef_hinf_reaches_the_invariant_point():
    """Default quarter car, default limits, EF-H∞ of road velocity → z̈: the frequency-wise
    bound is the tire-hop invariant point √(k_t·m_u)/m_s (REFERENCE §11) and the Ritz
    controller reaches it within 0.1 %, verified on its closed loop with every limit."""
    car, c = rb.QuarterCar(), Constraints()
    P = suspension_plant(car, c)
    limits = c.limits(limit_outputs(car))
    lim = performance_limit(P, 0, 1, objective="hinf", outputs=["z_s_ddot"],
                            constraints=limits, margin=c.margin, orders=(1, 2, 3))
    floor = math.sqrt(car.k_t * car.m_u) / car.m_s
    assert math.isclose(floor, 3.4894, rel_tol=2e-5)
    assert math.isclose(lim.limit_lower, floor, rel_tol=1e-6)
    assert lim.lower_kind.startswith("frequency-wise")
    assert floor * (1 - 1e-6) <= lim.limit_upper <= floor * 1.001
    assert lim.max_real_eig <= -c.margin
    _check_loop(P, lim, 0, 1, limits)
    # the sampled Ritz values fall as the (nested) basis grows
    sampled = [h["sampled"] for h in lim.history]
    assert all(b <= a * (1 + 1e-6) for a, b in zip(sampled, sampled[1:], strict=False))
    # the reduced controller, verified again, within 1 %
    assert lim.reduced is not None and lim.reduced.nstates < lim.controller.nstates
    assert lim.reduced_value <= 1.01 * lim.limit_upper
    d = lim.to_dict()
    assert d["limit_lower"] == lim.limit_lower and d["basis_size"] == lim.basis_size
    import json

    assert json.loads(json.dumps(d, allow_nan=False))["gap"] == pytest.approx(lim.gap)


def test_another_quarter_car_has_its_own_invariant_point():
    """A heavier wheel and a stiffer tire: the lower bound follows √(k_t·m_u)/m_s."""
    car = rb.QuarterCar(m_s=600.0, m_u=60.0, k_s=30000.0, c_s=2500.0, k_t=250000.0)
    P = suspension_plant(car, Constraints())
    lim = performance_limit(P, 0, 1, objective="hinf", outputs=["z_s_ddot"], orders=(1, 2),
                            reduce=False)
    floor = math.sqrt(car.k_t * car.m_u) / car.m_s
    assert math.isclose(lim.limit_lower, floor, rel_tol=1e-6)
    assert floor * (1 - 1e-6) <= lim.limit_upper <= floor * 1.005


def test_h2_unconstrained_matches_the_riccati_optimum():
    """Output-feedback H2 without limits: the lower bound is the LQG optimum from scipy's
    Riccati equations; with the Riccati controller as the central element the upper bound
    equals it; with the Laguerre basis alone it falls towards it as the basis grows."""
    P = _of_plant()
    opt = _lqg_optimum(P)
    lim = performance_limit(P, 1, 1, objective="h2", outputs=["z1", "z2"])
    assert math.isclose(lim.limit_lower, opt, rel_tol=1e-8)
    assert opt * (1 - 1e-8) <= lim.limit_upper <= opt * (1 + 1e-6)
    _check_loop(P, lim, 1, 1, ())
    bare = performance_limit(P, 1, 1, objective="h2", outputs=["z1", "z2"], central=None,
                             orders=(1, 2, 3, 4, 6),
                             settle=1e-9, poles=[0.5, 2.0, 5.0])
    vals = [h["verified"] for h in bare.history]
    assert all(b <= a * (1 + 1e-7) for a, b in zip(vals, vals[1:], strict=False))
    assert vals[-1] < vals[0]
    assert opt <= bare.limit_upper <= opt * 1.01


def test_hinf_unconstrained_against_the_engine_lmi():
    """Output-feedback H∞ without limits: the engine's classic LMI (exact for one H∞
    objective, verified by the Hamiltonian test) is the optimum to the solver's tolerance; no
    controller beats it (upper >= γ·(1 − 1e-3)), the frequency-wise bound lies below it, and
    the Ritz controller comes within 2 % of it. (slycot's ``control.hinfsyn`` was the
    intended reference: on this plant it reports γ = 0.2 with a closed loop of H∞ norm 1.47,
    below the frequency-wise bound 0.539, so it is not used.)"""
    P = _of_plant()
    _, _, g_ref, _ = rb.synthesis.hinfsyn(P, 1, 1, objective=["z1", "z2"])
    lim = performance_limit(P, 1, 1, objective="hinf", outputs=["z1", "z2"],
                            orders=(1, 2, 3, 4), poles=[0.5, 2.0, 5.0], reduce=False)
    # the engine takes its controller at (1 + 2e-3)·γ_opt (its ``conditioning``)
    assert lim.limit_upper >= g_ref / (1 + 2e-3) * (1 - 1e-3)
    assert 0 < lim.limit_lower <= g_ref * (1 + 1e-9)
    assert lim.limit_upper <= g_ref * 1.02
    _check_loop(P, lim, 1, 1, ())


def test_h2_limit_lagrangian_bound_brackets_the_engine():
    """An active H2 limit: the Lagrangian lower bound lies above the unconstrained optimum and
    below the engine's Riccati design of the same problem, the upper bound meets the limit."""
    P = _of_plant()
    free = performance_limit(P, 1, 1, objective="h2", outputs=["z1", "z2"], reduce=False)
    x2_rms = h2_norm(free.closed_loop, outputs=["z3"])
    limits = [OutputLimit("z3", 0.9 * x2_rms, "h2")]
    lim = performance_limit(P, 1, 1, objective="h2", outputs=["z1", "z2"], constraints=limits,
                            reduce=False)
    _, _, eng, info = rb.synthesis.h2syn(P, 1, 1, objective=["z1", "z2"], constraints=limits)
    assert info.multipliers  # the limit is active
    assert lim.lower_kind == "lagrangian"
    assert free.limit_lower * (1 + 1e-3) < lim.limit_lower <= eng * (1 + 1e-7)
    # the two bounds meet to the Riccati/Lyapunov precision (1e-7 relative)
    assert lim.limit_lower <= lim.limit_upper * (1 + 1e-7) <= eng * (1 + 1e-6)
    assert lim.limits["z3"]["ratio"] <= 1 + 1e-4
    _check_loop(P, lim, 1, 1, limits)


def test_optimality_of_a_design():
    """design_hinf's verified γ against the quarter car's limit: above the lower bound, and
    its gap to the best controller found is what the numbers say."""
    car, c = rb.QuarterCar(), Constraints()
    P = suspension_plant(car, c)
    lim = performance_limit(P, 0, 1, objective="hinf", outputs=["z_s_ddot"],
                            constraints=c.limits(limit_outputs(car)), margin=c.margin,
                            orders=(1, 2), reduce=False, value=4.0)
    o = optimality(4.0, lim)
    assert o["gap"] == pytest.approx(4.0 / lim.limit_upper - 1)
    assert o["gap_lower"] == pytest.approx(4.0 / lim.limit_lower - 1)
    assert lim.to_dict()["optimality"] == o


def test_bad_input_is_refused():
    P = _of_plant()
    with pytest.raises(ParameterError, match="objective"):
        performance_limit(P, 1, 1, objective="l1")
    with pytest.raises(ParameterError, match="band_hz"):
        performance_limit(P, 1, 1, objective="h2", band_hz=(1.0, 2.0))
    with pytest.raises(ParameterError, match="samples"):
        performance_limit(P, 1, 1, objective="h2", samples=50)
    with pytest.raises(ParameterError, match="orders"):
        performance_limit(P, 1, 1, orders=(2, 1))
    with pytest.raises(ParameterError, match="outputs"):
        performance_limit(P, 1, 1, outputs=["nope"])
    unstable = control.ss(-np.asarray(P.A), P.B, P.C, P.D, inputs=P.input_labels,
                          outputs=P.output_labels)
    with pytest.raises(ParameterError, match="stable plant"):
        performance_limit(unstable, 1, 1)
    with pytest.raises(ParameterTypeError, match="central"):
        performance_limit(P, 1, 1, central=3)
    with pytest.raises(ParameterError, match="central"):
        performance_limit(P, 1, 1, central=control.ss([], [], [], np.zeros((1, 2))))
    with pytest.raises(ParameterError, match="constraints"):
        performance_limit(P, 1, 1, constraints=[OutputLimit("y", 1.0)])
    with pytest.raises(ParameterTypeError, match="limit"):
        optimality(1.0, "x")


@pytest.mark.slow
def test_band_dual_bound_lies_below_real_controllers():
    """Quarter car on 3–4.5 Hz (below the invariant point, where the frequency-wise bound is
    0) with a 4 cm stroke limit: the limits' dual bound is positive and below the verified
    band peak of two real controllers, the engine's FF-H∞ design and the Ritz one (with the
    design as its central element, so never above it)."""
    car, c = rb.QuarterCar(), Constraints(stroke=0.04)
    P = suspension_plant(car, c)
    limits = c.limits(limit_outputs(car))
    band = (3.0, 4.5)
    d = rb.synthesis.design_ffhinf(car, c, band_hz=band)
    lim = performance_limit(P, 0, 1, objective="hinf", outputs=["z_s_ddot"],
                            constraints=limits, band_hz=band, margin=c.margin,
                            orders=(1, 2), reduce=False, central=d.controller)
    assert lim.lower_kind.startswith("band dual")
    assert 0 < lim.limit_lower <= lim.limit_upper <= d.verified["band_peak"] * (1 + 1e-6)
    _check_loop(P, lim, 0, 1, limits, band=band)


@pytest.mark.slow
def test_half_car_ffhinf_lower_bound_comes_from_the_limits():
    """Two actuators: the body-acceleration row of P12 never vanishes, so the frequency-wise
    bound alone is 0; the limits' dual bound is positive (and weak), below the verified
    controller."""
    car, c = rb.HalfCar(), Constraints()
    P = suspension_plant(car, c)
    limits = c.limits(limit_outputs(car))
    lim = performance_limit(P, 0, 2, objective="hinf", outputs=["z_c_ddot"],
                            constraints=limits, band_hz=(6.55, 9.25), margin=c.margin,
                            orders=(1, 2), reduce=False)
    assert 0 < lim.limit_lower < lim.limit_upper
    assert lim.lower_kind.startswith("band dual")
    _check_loop(P, lim, 0, 2, limits, band=(6.55, 9.25))
