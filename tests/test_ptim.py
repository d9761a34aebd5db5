"""PTIM against scipy's expm, python-control's forced_response and analytic solutions."""

import control
import numpy as np
import pytest
import scipy.linalg

import ridebands as rb
from ridebands import ptim

A = np.asarray(rb.half_car_model().A)
B = np.asarray(rb.half_car_model().B)


@pytest.mark.parametrize("dt", [1e-4, 3e-4, 1e-3, 3e-3, 1e-2])
def test_expm_2n_equals_scipy(dt):
    E = scipy.linalg.expm(A * dt)
    T = ptim.expm_2n(A, dt)
    assert np.linalg.norm(T - E) / np.linalg.norm(E) <= 1e-13


def test_incremental_storage_is_what_keeps_the_digits():
    """Squaring I + T_a instead of the increment loses ~5 digits (docs/reference.md §3)."""
    dt = 1e-3
    E = scipy.linalg.expm(A * dt)
    At = A * dt / 2**20
    T = np.eye(8) + At + At @ At @ (np.eye(8) + At / 3 + At @ At / 12) / 2
    for _ in range(20):
        T = T @ T
    naive = np.linalg.norm(T - E) / np.linalg.norm(E)
    ours = np.linalg.norm(ptim.expm_2n(A, dt) - E) / np.linalg.norm(E)
    assert naive > 1e-12 and ours < naive / 1000


def test_expm_2n_stacked():
    H = np.stack([A, 0.5 * A, -A.T])
    T = ptim.expm_2n(H, 2e-3)
    for k in range(3):
        np.testing.assert_allclose(T[k], scipy.linalg.expm(H[k] * 2e-3), rtol=0, atol=1e-13)


def _sine_inputs(t):
    t = np.asarray(t)
    return np.stack([0.01 * np.sin(2 * np.pi * 3.0 * t) + 0.004 * np.sin(2 * np.pi * 11.0 * t),
                     0.008 * np.cos(2 * np.pi * 5.0 * t)])


def _analytic(t):
    """Exact response from x(0) = 0 to the sinusoids: steady harmonic + homogeneous decay."""
    comps = [(0, 0.01, 3.0, "sin"), (0, 0.004, 11.0, "sin"), (1, 0.008, 5.0, "cos")]
    x = np.zeros((8, t.size))
    x0p = np.zeros(8)
    for j, amp, f, kind in comps:
        w = 2 * np.pi * f
        G = np.linalg.solve(1j * w * np.eye(8) - A, B[:, j]) * amp
        ph = np.exp(1j * w * t)
        xp = (G[:, None] * ph).imag if kind == "sin" else (G[:, None] * ph).real
        x += xp
        x0p += G.imag if kind == "sin" else G.real
    # homogeneous part e^{At}(0 - x_p(0)), exponentials by scipy
    x -= np.stack([scipy.linalg.expm(A * tk) @ x0p for tk in t], axis=1)
    return x


def test_linear_form_equals_forced_response():
    sys = rb.half_car_model()
    t = np.arange(3001) * 1e-3
    u = np.random.default_rng(0).standard_normal((2, t.size)) * 0.01
    ref = control.forced_response(sys, t, u, return_x=True).states
    for modal in (True, False):
        X = ptim.lti_linear(A, B, t, u[None], modal=modal)[0]
        assert np.linalg.norm(X - ref) / np.linalg.norm(ref) <= 1e-9


def test_gl3_beats_forced_response_and_has_order_5():
    T_end = 1.0
    errs = {}
    for dt in (4e-3, 2e-3, 1e-3):
        t = np.arange(int(round(T_end / dt)) + 1) * dt
        tg = ptim.gauss_times(t)
        ug = _sine_inputs(tg.ravel()).reshape(2, *tg.shape)[None]
        X = ptim.lti_gl3(A, B, t, ug)[0]
        ref = _analytic(t)
        errs[dt] = np.linalg.norm(X - ref) / np.linalg.norm(ref)
        if dt == 1e-3:
            sys = rb.half_car_model()
            fr = control.forced_response(sys, t, _sine_inputs(t), return_x=True).states
            err_fr = np.linalg.norm(fr - ref) / np.linalg.norm(ref)
            assert errs[dt] * 100 <= err_fr
    order = np.log2(errs[4e-3] / errs[2e-3]), np.log2(errs[2e-3] / errs[1e-3])
    assert min(order) >= 5.0, (errs, order)


def test_batch_equals_single_runs_and_modal_equals_loop():
    t = np.arange(2001) * 1e-3
    u = np.random.default_rng(3).standard_normal((5, 2, t.size)) * 0.01
    x0 = np.random.default_rng(4).standard_normal((5, 8)) * 1e-3
    Xb = ptim.lti_linear(A, B, t, u, x0=x0)
    for r in range(5):
        Xs = ptim.lti_linear(A, B, t, u[r:r + 1], x0=x0[r], modal=False)[0]
        np.testing.assert_allclose(Xb[r], Xs, rtol=0, atol=1e-12 * np.abs(Xs).max())
    C = np.eye(8)[[1, 3]]
    Y = ptim.lti_linear(A, B, t, u, x0=x0, C=C)
    np.testing.assert_allclose(Y, Xb[:, [1, 3]], rtol=0, atol=1e-12 * np.abs(Xb).max())


@pytest.mark.parametrize("kernel", ["linear", "gl3"])
def test_stepped_batch_equals_the_modal_recurrence(kernel):
    """Many runs with C take the stepped path (all runs, one product a step); it must give the
    modal recurrence's outputs, on a car that is not the paper's, with x0 and D-free C."""
    car = rb.HalfCar(m_c=900.0, J_c=1500.0, a=1.0, b=1.6, k_f=24000.0, c_f=1800.0)
    sys = rb.half_car_model(car)
    A2, B2 = np.asarray(sys.A), np.asarray(sys.B)
    C = np.asarray(sys.C)[[0, 1, 4]]
    t = np.arange(1501) * 1e-3
    R = ptim.BATCH_RUNS + 5
    rng = np.random.default_rng(11)
    x0 = rng.standard_normal((R, 8)) * 1e-3
    if kernel == "linear":
        u = rng.standard_normal((R, 2, t.size)) * 0.01
        run = lambda **kw: ptim.lti_linear(A2, B2, t, u, x0=x0, C=C, **kw)  # noqa: E731
    else:
        u = rng.standard_normal((R, 2, t.size - 1, 3)) * 0.01
        run = lambda **kw: ptim.lti_gl3(A2, B2, t, u, x0=x0, C=C, **kw)  # noqa: E731
    stepped, modal = run(), run(modal=True)
    assert stepped.shape == modal.shape == (R, 3, t.size)
    np.testing.assert_allclose(stepped, modal, rtol=0, atol=1e-11 * np.abs(modal).max())


def test_ltv_piecewise_constant_is_exact():
    """H switching between two matrices: PTIM-LTV equals the product of scipy exponentials."""
    dt = 2e-3
    S = 300
    H1, H2 = A, rb.half_car_model(rb.HalfCar(k_f=14000.0, c_r=600.0)).A
    Hs = np.stack([H1 if (k // 50) % 2 == 0 else np.asarray(H2) for k in range(S)])
    Bs = np.zeros((S, 8, 2))
    t = np.arange(S + 1) * dt
    x0 = np.array([0.01, 0, 0.002, 0, 0, 0.1, 0, -0.1])
    X = ptim.ltv_linear(Hs, Bs, t, np.zeros((1, 2, S + 1)), x0=x0)[0]
    x = x0.copy()
    for k in range(S):
        x = scipy.linalg.expm(Hs[k] * dt) @ x
    np.testing.assert_allclose(X[:, -1], x, rtol=1e-10, atol=1e-14)


def test_ltv_with_constant_h_equals_lti():
    t = np.arange(1001) * 1e-3
    tg = ptim.gauss_times(t)
    ug = _sine_inputs(tg.ravel()).reshape(2, *tg.shape)[None]
    S = t.size - 1
    X1 = ptim.lti_gl3(A, B, t, ug)[0]
    X2 = ptim.ltv_gl3(np.broadcast_to(A, (S, 8, 8)), np.broadcast_to(B, (S, 8, 2)), t, ug)[0]
    np.testing.assert_allclose(X2, X1, rtol=0, atol=1e-12 * np.abs(X1).max())


def test_bad_grid():
    with pytest.raises(rb.SimulationError, match="t"):
        ptim.lti_linear(A, B, [0.0, 0.1, 0.3], np.zeros((1, 2, 3)))


@pytest.mark.parametrize("w_dt", [1e2, 1e4, 1e6])
def test_expm_2n_chooses_the_squarings_from_the_norm(w_dt):
    """An undamped oscillator with ω·Δt up to 1e6 against its exact rotation matrix: the
    adaptive number of squarings keeps the error at rounding level (about 1e-16·ω·Δt, what
    any method loses representing the phase), where the fixed N = 20 of 0.1 leaves 7e-7 at
    ω·Δt = 1e4 (the issue's figure) and everything at 1e6."""
    w = 1e4
    H = np.array([[0.0, w], [-w, 0.0]])
    dt = w_dt / w
    exact = np.array([[np.cos(w_dt), np.sin(w_dt)], [-np.sin(w_dt), np.cos(w_dt)]])
    err = np.abs(ptim.expm_2n(H, dt) - exact).max()
    assert err < 2e-15 * w_dt + 1e-14, err
    fixed = np.abs(ptim.expm_2n(H, dt, N=20) - exact).max()
    if w_dt >= 1e4:
        assert fixed > 1e-7 and err < fixed / 1e4


def test_expm_2n_refuses_a_hopeless_step():
    with pytest.raises(rb.SimulationError, match="dt"):
        ptim.expm_2n(np.array([[-1e13]]), 1.0)
    with pytest.raises(rb.SimulationError, match="H"):
        ptim.expm_2n(np.array([[np.nan]]), 1.0)


def test_ltv_cf4_has_order_four():
    """A smoothly time-varying oscillator with a smooth input against scipy's DOP853 at
    rtol 1e-13: the commutator-free Magnus integrator converges at order 4 (the midpoint-
    frozen stepper at order 2)."""
    import scipy.integrate

    def Hf(t):
        w = 20.0 + 5.0 * np.sin(t)
        return np.array([[0.0, 1.0], [-w * w, -0.5 - 0.2 * np.cos(2 * t)]])

    def Bf(t):
        return np.array([[0.0], [1.0 + 0.3 * t]])

    def uf(t):
        return np.sin(7.0 * t)

    T = 2.0
    sol = scipy.integrate.solve_ivp(lambda t, x: Hf(t) @ x + Bf(t)[:, 0] * uf(t), (0, T),
                                    [0.1, 0.0], method="DOP853", rtol=1e-13, atol=1e-15)
    ref = sol.y[:, -1]
    errs4, errs2 = [], []
    for dt in (8e-3, 4e-3, 2e-3):
        t = np.arange(int(round(T / dt)) + 1) * dt
        tn = t[:-1, None] + dt * ptim.GL2_NODES[None, :]
        H = np.stack([[Hf(x) for x in row] for row in tn])
        B = np.stack([[Bf(x) for x in row] for row in tn])
        u = uf(tn)[None, None]
        X = ptim.ltv_cf4(H, B, t, u, x0=[0.1, 0.0])[0]
        errs4.append(np.linalg.norm(X[:, -1] - ref))
        tm = 0.5 * (t[1:] + t[:-1])
        X2 = ptim.ltv_linear(np.stack([Hf(x) for x in tm]), np.stack([Bf(x) for x in tm]), t,
                             uf(t)[None, None], x0=[0.1, 0.0])[0]
        errs2.append(np.linalg.norm(X2[:, -1] - ref))
    o4 = np.log2(np.array(errs4[:-1]) / errs4[1:])
    o2 = np.log2(np.array(errs2[:-1]) / errs2[1:])
    assert np.all(o4 > 3.7), (errs4, o4)
    assert np.all((o2 > 1.7) & (o2 < 2.5)), (errs2, o2)
