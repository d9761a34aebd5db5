"""The LMI engine against references independent of the LMIs: control.lqr (state-feedback
H2), the two-Riccati LQG (output-feedback H2), the DGKF γ-bisection (output-feedback H∞),
control.hinfsyn (slycot) by the closed-loop norm its controller achieves, dense frequency
sweeps (finite frequency, norms) and the Gramians (limits)."""

import math
import warnings

import control
import numpy as np
import pytest

import ridebands as rb
from ridebands.errors import DesignError, ParameterError
from ridebands.synthesis import OutputLimit, examples, h2syn, hinfsyn, lft, norms
from ridebands.synthesis.riccati import hinf_gamma, lqg

PLANTS = {"quarter_lag": examples.quarter_car_lag_plant,
          "half_measured": examples.half_car_measured_plant}


def _sweep_norm(sys, f, inputs=None, outputs=None):
    """σ̄ of sys over a frequency grid by python-control's frequency_response."""
    sub = norms.subsystem(sys, inputs, outputs)
    H = np.asarray(control.frequency_response(sub, 2 * np.pi * np.asarray(f)).complex)
    H = H.reshape(sub.noutputs, sub.ninputs, -1)
    return np.linalg.svd(np.moveaxis(H, -1, 0), compute_uv=False)[:, 0]


# -- norms ----------------------------------------------------------------------------------

@pytest.mark.slow
def test_hinf_norm_against_a_dense_sweep():
    sys = rb.half_car_model(road_input="velocity")
    f = np.geomspace(0.01, 500, 200000)
    ref = _sweep_norm(sys, f, outputs=["z_c_ddot"]).max()
    assert norms.hinf_norm(sys, outputs=["z_c_ddot"]) == pytest.approx(ref, rel=1e-6)
    for band in ((4.0, 7.0), (0.0, 2.0), (9.0, math.inf)):
        fb = np.linspace(band[0], min(band[1], 500.0), 100001)
        ref = _sweep_norm(sys, fb, outputs=["z_c_ddot"]).max()
        assert norms.band_peak(sys, band, outputs=["z_c_ddot"])[0] == pytest.approx(ref,
                                                                                    rel=1e-6)


def test_h2_and_peak_gains_against_lyapunov():
    sys = rb.quarter_car_model(road_input="velocity")
    W = control.lyap(np.asarray(sys.A), np.asarray(sys.B) @ np.asarray(sys.B).T)
    C = np.asarray(sys.C)
    assert norms.h2_norm(sys, outputs=["defl"]) == pytest.approx(math.sqrt(C[1] @ W @ C[1]))
    g = norms.peak_gains(sys)
    assert g["defl"] == pytest.approx(math.sqrt(C[1] @ W @ C[1]))


# -- state feedback -------------------------------------------------------------------------

def test_state_feedback_h2_is_lqr():
    rng = np.random.default_rng(2)
    n, m = 5, 2
    A = rng.standard_normal((n, n)) - 2 * np.eye(n)
    B2 = rng.standard_normal((n, m))
    B1 = rng.standard_normal((n, 1))
    C1 = np.vstack([rng.standard_normal((2, n)), np.zeros((m, n))])
    D12 = np.vstack([np.zeros((2, m)), 0.3 * np.eye(m)])
    P = control.ss(A, np.hstack([B1, B2]), C1, np.hstack([np.zeros((4, 1)), D12]),
                   inputs=["w", "u1", "u2"], outputs=["z1", "z2", "z3", "z4"])
    K, CL, norm, info = h2syn(P, 0, 2, state_feedback=True)
    Kl, _, _ = control.lqr(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12)
    # the gain to the solver's precision (an SDP's argmin is good to about the square root
    # of its gap), the cost to far better: the closed loop of control.lqr's gain
    assert np.linalg.norm(np.asarray(K.D) + Kl) / np.linalg.norm(Kl) < 2e-3
    cl_lqr = control.ss(A - B2 @ Kl, B1, C1 - D12 @ Kl, np.zeros((4, 1)))
    assert norm == pytest.approx(norms.h2_norm(cl_lqr), rel=1e-6)
    assert info.state_feedback and K.nstates == 0
    assert norm == pytest.approx(info.certificate, rel=1e-3)


# -- output feedback: the Riccati references ------------------------------------------------

@pytest.mark.parametrize("name", ["quarter_lag", "half_measured"])
def test_output_feedback_hinf_is_the_riccati_optimum(name):
    """γ within 1 % of the DGKF bisection optimum; the γ returned is the verified closed-loop
    norm and lies within 0.5 % of the certificate (and below it)."""
    P, nmeas, ncon = PLANTS[name]()
    g_opt = hinf_gamma(P, nmeas, ncon)
    K, CL, gamma, info = hinfsyn(P, nmeas, ncon)
    assert gamma == pytest.approx(norms.hinf_norm(CL), rel=1e-6)  # verified on the closed loop
    assert g_opt * (1 - 1e-4) <= gamma <= 1.01 * g_opt
    assert gamma <= info.certificate * (1 + 2e-3)
    assert abs(gamma / info.certificate - 1) <= 5e-3
    assert K.nstates == P.nstates and list(K.input_labels) == list(P.output_labels[-nmeas:])
    assert max(np.linalg.eigvals(np.asarray(CL.A)).real) < 0


@pytest.mark.slow
def test_output_feedback_hinf_on_the_weighted_plant():
    P, nmeas, ncon = examples.weighted_half_car_plant()
    assert P.nstates == 16
    g_opt = hinf_gamma(P, nmeas, ncon)
    K, CL, gamma, info = hinfsyn(P, nmeas, ncon)
    assert g_opt * (1 - 1e-4) <= gamma <= 1.01 * g_opt
    assert abs(gamma / info.certificate - 1) <= 5e-3


@pytest.mark.parametrize("name", ["quarter_lag",
                                  pytest.param("half_measured", marks=pytest.mark.slow)])
def test_output_feedback_h2_is_lqg(name):
    P, nmeas, ncon = PLANTS[name]()
    _, n_lqg = lqg(P, nmeas, ncon)
    K, CL, n, info = h2syn(P, nmeas, ncon, riccati=False)  # the LMIs, against the Riccati
    assert info.family == "classic"
    assert n_lqg * (1 - 1e-6) <= n <= 1.005 * n_lqg
    assert n == pytest.approx(norms.h2_norm(CL), rel=1e-9)
    assert np.all(np.asarray(K.D) == 0)  # the H2-optimal controller is strictly proper
    # the default path returns the Riccati optimum where no limit is active, verified
    K2, CL2, n2, info2 = h2syn(P, nmeas, ncon)
    assert info2.family == "riccati" and info2.status == "solved"
    assert n2 == pytest.approx(n_lqg, rel=1e-9) and n2 == pytest.approx(norms.h2_norm(CL2))


def test_h2_falls_back_to_the_lmis_when_a_limit_is_active():
    """A peak limit the LQG loop breaks: the Riccati shortcut is refused and the LMI optimum
    meets the limit at a higher H2 norm."""
    P, nmeas, ncon = PLANTS["quarter_lag"]()
    _, n_lqg = lqg(P, nmeas, ncon)
    free = h2syn(P, nmeas, ncon, objective=["z_s_ddot_w", "u_cmd_w"])
    g = norms.peak_gains(free[1], inputs=list(P.input_labels[:-ncon]),
                         outputs=["defl_w"])["defl_w"]
    lim = OutputLimit("defl_w", 0.7 * g, energy=1.0)
    K, CL, n, info = h2syn(P, nmeas, ncon, objective=["z_s_ddot_w", "u_cmd_w"], constraints=[lim])
    assert info.family == "classic"
    assert info.limits["defl_w"]["ratio"] <= 1 + 1e-4 and n > free[2] * (1 + 1e-3)


@pytest.mark.parametrize("sf", [True, False])
def test_h2_limit_by_lagrange_multipliers_against_the_lmis(sf):
    """An H2 limit the LQG/LQR loop breaks: the Riccati family finds the multiplier, meets
    the limit with it active (complementary slackness), and is no worse than the LMI optimum
    (which shares one Lyapunov matrix between objective and limit, so is an upper bound)."""
    P, nmeas, ncon = PLANTS["quarter_lag"]()
    obj = ["z_s_ddot_w", "u_cmd_w"]
    free = h2syn(P, nmeas, ncon, objective=obj, state_feedback=sf)
    wn = list(P.input_labels[:-ncon])
    g = norms.h2_norm(free[1], inputs=wn, outputs=["defl_w"])
    lim = OutputLimit("defl_w", 0.8 * g, "h2")
    K, CL, n, info = h2syn(P, nmeas, ncon, objective=obj, constraints=[lim],
                           state_feedback=sf)
    assert info.family == "riccati" and info.multipliers["defl_w"] > 0
    achieved = norms.h2_norm(CL, inputs=wn, outputs=["defl_w"])
    assert achieved <= lim.bound * (1 + 1e-5)
    assert achieved >= lim.bound * (1 - 1e-3)  # active
    assert norms.h2_norm(CL, inputs=wn, outputs=obj) == pytest.approx(n, rel=1e-9)
    _, _, n_lmi, info_lmi = h2syn(P, nmeas, ncon, objective=obj, constraints=[lim],
                                  state_feedback=sf, riccati=False)
    assert info_lmi.limits["defl_w"]["ratio"] <= 1 + 1e-4
    assert free[2] < n <= n_lmi * (1 + 1e-3)


def test_coupled_h2_limits_reach_the_lagrangian_optimum():
    """Four coupled H2 limits of a compact car's comfort plant (tire load and force on both
    axles, class C at 30 m/s, 60 rad/s actuators): the multipliers are met by Newton's method,
    not limit by limit (that rule drove them up ×14, ended with a dual gap of 1.4 and sent
    the design to the LMIs for 90–440 s). Certified by the KKT conditions with references
    outside the engine: the limits by python-control's lft and the Gramians, the dual bound
    by the separate two-Riccati LQG (synthesis.riccati.lqg) of the Lagrangian's plant."""
    from ridebands.synthesis import Actuator, Sensors, comfort_plant
    from ridebands.synthesis.riccati import lqg

    car = rb.HalfCar(m_c=550, J_c=750, a=1.05, b=1.55, m_tf=40, m_tr=35, k_f=25000,
                     k_r=22000, c_f=1500, c_r=1300, k_tf=2e5, k_tr=2e5)
    P, nmeas, ncon, limits = comfort_plant(car, rb.synthesis.Constraints(),
                                           actuator=Actuator(60.0), sensors=Sensors(),
                                           speed=30.0, road="C")
    K, CL, n, info = h2syn(P, nmeas, ncon, constraints=limits, margin=0.1, riccati="only")
    lam = info.multipliers
    assert sum(v > 0 for v in lam.values()) >= 2  # coupled: several limits active
    w = list(P.input_labels[:-ncon])
    cl = lft(P, K, nmeas, ncon)
    for lim in limits:
        ratio = norms.h2_norm(cl, inputs=w, outputs=[lim.output]) / lim.bound
        assert ratio <= 1 + 1e-6
        if lam[lim.output] > 0:
            assert ratio >= 1 - 1e-5  # complementary slackness
    # the dual bound: the Lagrangian's minimum (LQG of z with √λ·l appended) less Σ λ·b²
    lab, C, D = list(P.output_labels), np.asarray(P.C), np.asarray(P.D)
    keep = [i for i, o in enumerate(lab[:-nmeas]) if not o.startswith("lim_")]
    Cs, Ds, names = [C[keep]], [D[keep]], [lab[i] for i in keep]
    for lim in limits:
        if lam[lim.output] > 0:
            i = lab.index(lim.output)
            Cs.append(math.sqrt(lam[lim.output]) * C[i:i + 1])
            Ds.append(math.sqrt(lam[lim.output]) * D[i:i + 1])
            names.append(lim.output)
    Pl = control.ss(P.A, P.B, np.vstack(Cs + [C[-nmeas:]]), np.vstack(Ds + [D[-nmeas:]]),
                    inputs=P.input_labels, outputs=names + lab[-nmeas:])
    _, n_lag = lqg(Pl, nmeas, ncon)
    dual = n_lag**2 - sum(lam[lim.output] * lim.bound**2 for lim in limits)
    assert dual <= n**2 <= dual * (1 + 1e-5)


def test_slycot_hinfsyn_is_judged_by_what_its_controller_achieves():
    """control.hinfsyn prints a γ its controller does not reach (docs/reference.md §9); the
    engine's verified γ is at most the norm slycot's controller achieves."""
    pytest.importorskip("slycot")
    P, nmeas, ncon = examples.quarter_car_lag_plant()
    Ks, _, printed, _ = control.hinfsyn(P, nmeas, ncon)
    Ks = control.ss(Ks.A, Ks.B, Ks.C, Ks.D, inputs=list(P.output_labels[-nmeas:]),
                    outputs=list(P.input_labels[-ncon:]))
    achieved = norms.hinf_norm(lft(P, Ks, nmeas, ncon))
    _, _, gamma, _ = hinfsyn(P, nmeas, ncon)
    assert gamma <= achieved * (1 + 1e-3)
    assert printed < 0.5 * achieved  # the pitfall itself, measured


# -- finite frequency, limits, robust -------------------------------------------------------

def test_finite_frequency_state_feedback_against_a_sweep():
    P = rb.synthesis.suspension_plant(rb.QuarterCar())
    band = (1.0, 3.0)
    K, CL, gamma, info = hinfsyn(P, 0, 1, band_hz=band, objective=["z_s_ddot"],
                                 constraints=[OutputLimit(n, 1.0, "peak", 0.01) for n in
                                              ("stroke", "load", "force")],
                                 state_feedback=True, margin=0.1)
    f = np.linspace(*band, 20001)
    ref = _sweep_norm(CL, f, outputs=["z_s_ddot"]).max()
    assert gamma == pytest.approx(ref, rel=1e-5)
    assert gamma <= info.certificate * (1 + 2e-3)
    for name, lim in info.limits.items():
        assert lim["verified"] <= 1.0 + 1e-4, name
    ol = _sweep_norm(P, f, inputs=["q_dot"], outputs=["z_s_ddot"]).max()
    assert gamma < 0.8 * ol


def test_limits_are_active_and_hold():
    """A peak limit on the stroke binds: without it the stroke bound is exceeded, with it the
    Gramian bound holds."""
    P = rb.synthesis.suspension_plant(rb.QuarterCar(), rb.synthesis.Constraints(stroke=0.02))
    free = h2syn(P, 0, 1, objective=["z_s_ddot", "force"], state_feedback=True)
    g = norms.peak_gains(free[1], outputs=["stroke"])["stroke"] * math.sqrt(0.01)
    assert g > 1.0
    K, CL, n, info = h2syn(P, 0, 1, objective=["z_s_ddot", "force"], state_feedback=True,
                           constraints=[OutputLimit("stroke", 1.0, "peak", 0.01)])
    assert info.limits["stroke"]["verified"] <= 1.0 + 1e-6
    assert info.limits["stroke"]["verified"] > 0.99  # active
    assert n > free[2]


def test_robust_state_feedback_over_payload_vertices():
    """One gain for a ±20 % body mass: γ holds at both vertices and on a grid inside."""
    cars = [rb.QuarterCar(m_s=973.0 * k) for k in (0.8, 1.2)]
    Ps = [rb.synthesis.suspension_plant(c) for c in cars]
    K, CLs, gamma, info = hinfsyn(Ps, 0, 1, objective=["z_s_ddot"], state_feedback=True,
                                  constraints=[OutputLimit("force", 1.0, "peak", 0.01)])
    assert len(CLs) == 2 and info.vertices == 2
    for k in np.linspace(0.8, 1.2, 5):
        Pk = rb.synthesis.suspension_plant(rb.QuarterCar(m_s=973.0 * k))
        cl = lft(control.ss(Pk.A, Pk.B, np.vstack([Pk.C, np.eye(4)]),
                            np.vstack([Pk.D, np.zeros((4, 2))]), inputs=Pk.input_labels,
                            outputs=list(Pk.output_labels) + [f"x{i}" for i in range(4)],
                            states=Pk.state_labels), K, 4, 1)
        assert norms.hinf_norm(cl, inputs=["q_dot"], outputs=["z_s_ddot"]) <= \
            info.certificate * (1 + 2e-3)


@pytest.mark.slow
def test_robust_output_feedback_over_vertices():
    """V–K iteration: one controller with one quadratic certificate at every vertex; the
    certificate holds at the vertices and on a grid between them."""
    def plant(k):
        return examples.quarter_car_lag_plant(rb.QuarterCar(m_s=973.0 * k))

    Ps = [plant(k)[0] for k in (0.8, 1.2)]
    K, CLs, gamma, info = hinfsyn(Ps, 2, 1)
    for k in np.linspace(0.8, 1.2, 5):
        assert norms.hinf_norm(lft(plant(k)[0], K, 2, 1)) <= info.certificate * (1 + 2e-3)
    nominal = hinfsyn(plant(1.0)[0], 2, 1)[2]
    assert gamma >= nominal * (1 - 1e-3)  # robustness is not free


# -- the controller and the closed loop as python-control objects ---------------------------

def test_controller_and_closed_loop_work_with_python_control():
    import matplotlib.pyplot as plt

    P, nmeas, ncon = examples.quarter_car_lag_plant()
    K, CL, gamma, info = hinfsyn(P, nmeas, ncon)
    fb = control.interconnect([P, K], inputs=list(P.input_labels[:-ncon]),
                              outputs=list(P.output_labels[:-nmeas]), check_unused=False)
    np.testing.assert_allclose(np.sort_complex(np.linalg.eigvals(np.asarray(fb.A))),
                               np.sort_complex(np.linalg.eigvals(np.asarray(CL.A))),
                               rtol=1e-8)
    cp = control.bode_plot(CL[[0], [0]], omega=np.geomspace(1, 300, 40))
    plt.close("all")
    assert cp is not None
    assert set(info.to_dict()) >= {"certificate", "verified", "status", "solves", "scaling"}


# -- failures name their cause --------------------------------------------------------------

def _plant(A, B1, B2, C1, D12, C2, D21):
    nw, nu = B1.shape[1], B2.shape[1]
    nz, ny = C1.shape[0], C2.shape[0]
    D = np.block([[np.zeros((nz, nw)), D12], [D21, np.zeros((ny, nu))]])
    return control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]), D,
                      inputs=[f"w{i}" for i in range(nw)] + [f"u{i}" for i in range(nu)],
                      outputs=[f"z{i}" for i in range(nz)] + [f"y{i}" for i in range(ny)])


@pytest.mark.parametrize("case,match", [
    ("unstabilisable", "not stabilisable"), ("undetectable", "not detectable"),
    ("d12", "D12"), ("d21", "D21")])
def test_every_failure_names_its_cause(case, match):
    A = np.array([[1.0, 0.0], [0.0, -1.0]])
    B1 = np.eye(2)
    B2 = np.array([[1.0], [0.0]])
    C1 = np.array([[1.0, 0.0], [0.0, 0.0]])
    D12 = np.array([[0.0], [1.0]])
    C2 = np.array([[1.0, 1.0]])
    D21 = np.array([[0.0, 1.0]])
    if case == "unstabilisable":
        B2 = np.array([[0.0], [1.0]])
    if case == "undetectable":
        C2 = np.array([[0.0, 1.0]])
    if case == "d12":
        D12 = np.zeros((2, 1))
    if case == "d21":
        D21 = np.zeros((1, 2))
    P = _plant(A, B1, B2, C1, D12, C2, D21)
    # singular D12/D21 is refused by the classic LMIs (and wherever limits, bands, margins or
    # vertices are asked for); the plain problem has the elimination route (test_hinfsyn.py)
    fam = "classic" if case in ("d12", "d21") else "auto"
    with pytest.raises(DesignError, match=match):
        hinfsyn(P, 1, 1, family=fam)
    if case in ("d12", "d21"):
        K, _, gamma, info = hinfsyn(P, 1, 1)
        assert info.family == "elimination"
        assert info.lower_bound <= gamma <= 1.01 * info.lower_bound


def test_infeasible_limits_name_the_limit():
    P = rb.synthesis.suspension_plant(rb.QuarterCar(), rb.synthesis.Constraints(stroke=0.001))
    with pytest.raises(DesignError, match="stroke"):
        hinfsyn(P, 0, 1, band_hz=(1.0, 3.0), objective=["z_s_ddot"], state_feedback=True,
                constraints=[OutputLimit(n, 1.0, "peak", 0.01) for n in
                             ("stroke", "load", "force")])


def test_bad_arguments():
    P, nmeas, ncon = examples.quarter_car_lag_plant()
    with pytest.raises(ParameterError, match="constraints"):
        hinfsyn(P, nmeas, ncon, constraints=[OutputLimit("nope")])
    with pytest.raises(ParameterError, match="band"):
        hinfsyn(P, nmeas, ncon, band_hz=(5.0, 2.0))
    with pytest.raises(ParameterError, match="objective"):
        hinfsyn(P, nmeas, ncon, objective=["defl_m"])
    with pytest.raises(rb.ParameterTypeError):
        hinfsyn("P", 1, 1)


@pytest.mark.slow
def test_no_solver_warning_reaches_the_user():
    """Every cvxpy/Clarabel warning is captured into info.solves; none is emitted."""
    P, nmeas, ncon = examples.half_car_measured_plant()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        K, CL, n, info = h2syn(P, nmeas, ncon, riccati=False)
    assert all("warnings" in s for s in info.solves)


def _under_solver_settings(design):
    """``design()`` under Clarabel's default settings, tolerances 1e-7 and two threads."""
    from ridebands.synthesis import lmi

    saved = dict(lmi.CLARABEL_OPTIONS)
    out = []
    try:
        for opts in ({}, {"tol_gap_abs": 1e-7, "tol_gap_rel": 1e-7, "tol_feas": 1e-7},
                     {"max_threads": 2}):
            lmi.CLARABEL_OPTIONS.clear()
            lmi.CLARABEL_OPTIONS.update({**saved, **opts})
            out.append(design())
    finally:
        lmi.CLARABEL_OPTIONS.clear()
        lmi.CLARABEL_OPTIONS.update(saved)
    return out


@pytest.mark.slow
def test_classic_output_feedback_hinf_reproducible_across_tolerances_and_threads():
    """The classic family's H∞ certificate to 0.5 % under Clarabel's tolerances and threads:
    the quarter car's hinf-of was 0.51 % apart (3.7728 / 3.7535) in the symmetric −γI, −γI
    form, whose re-scaling had not settled in six solves; 0.09 % in the γ² form."""
    from ridebands.synthesis.realistic import design_hinf_of

    designs = _under_solver_settings(lambda: design_hinf_of(rb.QuarterCar()))
    assert all(d.info.verified <= d.info.certificate for d in designs)
    values = [d.info.certificate for d in designs]
    assert max(values) / min(values) - 1 <= 5e-3, values


@pytest.mark.slow
def test_reproducible_across_tolerances_and_threads():
    """A certified bound must not depend on the solver's tolerance or thread count (0.5 %):
    the 14 m/s band of the scheduled bank moved 6.84 → 6.08 in 0.1."""
    car = rb.HalfCar()
    values = _under_solver_settings(
        lambda: rb.synthesis.design_ffhinf(car, band_hz=(0.66, 1.09)).bound)
    assert max(values) / min(values) - 1 <= 5e-3, values
