"""ridebands.synthesis.hinfsyn / h2syn on textbook plants (issue #24): D22 ≠ 0 by loop
shifting, the two-Riccati route with general D-terms, singular problems by the elimination
LMIs, the γ scaling laws, small COMPleib problems, and the messages. Every γ is checked
against an independent closed loop (python-control's StateSpace.lft and the Hamiltonian norm)
and against an independent reference: slycot's controller (judged by what it achieves), the
DGKF bisection of riccati.py, the classic LMIs, LQG, or an analytic infimum."""

import math
import os
import warnings

import control
import numpy as np
import pytest

from ridebands.errors import DesignError, ParameterError, ParameterTypeError, RidebandsError
from ridebands.synthesis import OutputLimit, h2syn, hinfsyn, norms
from ridebands.synthesis.engine.elimination import elimination_gamma
from ridebands.synthesis.riccati import hinf_gamma, lqg

DATA = os.path.join(os.path.dirname(__file__), "data", "compleib_few.npz")


def _independent(P, K, ny, nu):
    """‖P ⋆ K‖∞ by python-control's lft (not the engine's) and the Hamiltonian norm."""
    Kn = control.ss(K.A, K.B, K.C, K.D)
    return norms.hinf_norm(control.ss(P.A, P.B, P.C, P.D).lft(Kn, nu=nu, ny=ny))


def _slycot_achieved(P, ny, nu):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K, _, printed, _ = control.hinfsyn(P, ny, nu)
    return _independent(P, K, ny, nu), float(printed)


def sb10fd_plant():
    """slycot's SB10FD example (D11 ≠ 0, D22 ≠ 0)."""
    A = np.array(((-1.0, 0.0, 4.0, 5.0, -3.0, -2.0), (-2.0, 4.0, -7.0, -2.0, 0.0, 3.0),
                  (-6.0, 9.0, -5.0, 0.0, 2.0, -1.0), (-8.0, 4.0, 7.0, -1.0, -3.0, 0.0),
                  (2.0, 5.0, 8.0, -9.0, 1.0, -4.0), (3.0, -5.0, 8.0, 0.0, 2.0, -6.0)))
    B = np.array(((-3.0, -4.0, -2.0, 1.0, 0.0), (2.0, 0.0, 1.0, -5.0, 2.0),
                  (-5.0, -7.0, 0.0, 7.0, -2.0), (4.0, -6.0, 1.0, 1.0, -2.0),
                  (-3.0, 9.0, -8.0, 0.0, 5.0), (1.0, -2.0, 3.0, -6.0, -2.0)))
    C = np.array(((1.0, -1.0, 2.0, -4.0, 0.0, -3.0), (-3.0, 0.0, 5.0, -1.0, 1.0, 1.0),
                  (-7.0, 5.0, 0.0, -8.0, 2.0, -2.0), (9.0, -3.0, 4.0, 0.0, 3.0, 7.0),
                  (0.0, 1.0, -2.0, 1.0, -6.0, -2.0)))
    D = np.array(((1.0, -2.0, -3.0, 0.0, 0.0), (0.0, 4.0, 0.0, 1.0, 0.0),
                  (5.0, -3.0, -4.0, 0.0, 1.0), (0.0, 1.0, 0.0, 1.0, -3.0),
                  (0.0, 0.0, 1.0, 7.0, 1.0)))
    return control.ss(A, B, C, D)


def augw_plant():
    """control.augw with a biproper G: D22 = −1."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # augw's own use of the deprecated connect()
        return control.augw(control.ss(-1.0, 1.0, 1.0, 1.0), control.ss(-2.0, 2.0, 1.0, 2.0),
                            control.ss(-3.0, 3.0, 1.0, 3.0))


def random_plant(seed, n, m1=3, m2=2, p1=4, p2=2, d11=0.3, d22=0.0):
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    A -= (np.linalg.eigvals(A).real.max() - 0.3) * np.eye(n)  # a few unstable modes at most
    B = rng.standard_normal((n, m1 + m2))
    C = rng.standard_normal((p1 + p2, n))
    D = np.block([[d11 * rng.standard_normal((p1, m1)), rng.standard_normal((p1, m2))],
                  [rng.standard_normal((p2, m1)), d22 * rng.standard_normal((p2, m2))]])
    return control.ss(A, B, C, D)


def compleib_few():
    d = np.load(DATA)
    names = sorted({k.rsplit("_", 1)[0] for k in d.files})
    return {nm: (control.ss(d[f"{nm}_A"], d[f"{nm}_B"], d[f"{nm}_C"], d[f"{nm}_D"]),
                 *map(int, d[f"{nm}_sizes"])) for nm in names}


# -- D22 ≠ 0 --------------------------------------------------------------------------------

@pytest.mark.parametrize("plant, ny, nu", [(sb10fd_plant, 2, 2), (augw_plant, 1, 1)])
def test_d22_plants_against_slycot_by_the_achieved_norm(plant, ny, nu):
    P = plant()
    assert np.any(np.asarray(P.D)[-ny:, -nu:])  # a real D22
    K, CL, gamma, info = hinfsyn(P, ny, nu)
    assert info.family == "riccati"
    # the engine's closed loop is the original plant's (D22 included): an independent lft
    assert _independent(P, K, ny, nu) == pytest.approx(gamma, rel=1e-6)
    achieved, printed = _slycot_achieved(P, ny, nu)
    # never below the γ-iteration's lower bound, within 1 % of what slycot's controller gets
    assert info.lower_bound <= achieved * (1 + 1e-6)
    assert gamma <= 1.01 * achieved
    assert info.lower_bound <= gamma <= info.lower_bound * 1.005


def test_d22_by_the_classic_lmis_agrees_with_the_riccati_route():
    P = sb10fd_plant()
    _, _, g_ric, _ = hinfsyn(P, 2, 2)
    K, _, g_lmi, info = hinfsyn(P, 2, 2, family="classic")
    assert info.family == "classic"
    assert _independent(P, K, 2, 2) == pytest.approx(g_lmi, rel=1e-6)
    assert g_lmi == pytest.approx(g_ric, rel=5e-3)


def test_h2syn_with_d22_is_the_lqg_of_the_shifted_plant():
    A, B, C = -1.0, [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]]
    D0 = np.array([[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    D = D0.copy()
    D[2, 2] = 0.7  # D22
    P = control.ss(A, B, C, D)
    _, ref = lqg(control.ss(A, B, C, D0), 1, 1)  # the same loop, measured as y − D22·u
    K, CL, norm, info = h2syn(P, 1, 1)
    assert norm == pytest.approx(ref, rel=1e-6)
    Kn = control.ss(K.A, K.B, K.C, K.D)
    cl = control.ss(P.A, P.B, P.C, P.D).lft(Kn, nu=1, ny=1)
    assert norms.h2_norm(cl) == pytest.approx(norm, rel=1e-6)


# -- the Riccati route ----------------------------------------------------------------------

@pytest.mark.parametrize("seed", [0, 1, 2])
def test_riccati_route_is_the_dgkf_optimum(seed):
    P = random_plant(seed, 6, d11=0.0)
    K, _, gamma, info = hinfsyn(P, 2, 2)
    ref = hinf_gamma(P, 2, 2, rtol=1e-7)
    assert info.family == "riccati"
    assert info.lower_bound <= ref * (1 + 1e-6)
    assert gamma == pytest.approx(ref, rel=3e-3)  # conditioning 2e-3 + bisection 5e-4
    assert _independent(P, K, 2, 2) == pytest.approx(gamma, rel=1e-6)


@pytest.mark.parametrize("seed", [3, 4])
def test_riccati_route_with_d11_and_d22_against_the_lmis(seed):
    P = random_plant(seed, 5, d11=0.4, d22=0.3)
    _, _, g_ric, info = hinfsyn(P, 2, 2)
    assert info.family == "riccati"
    _, _, g_lmi, info_lmi = hinfsyn(P, 2, 2, family="classic")
    # two independent routes to the same optimum; the LMI certificate is a bound too
    assert g_ric == pytest.approx(g_lmi, rel=5e-3)
    assert info.lower_bound <= g_lmi * (1 + 1e-6)


def _in_other_units(P, sw, sz, st, nw=3, nz=4):
    """The plant with w → s_w·w (the new disturbance is w/s_w), z → s_z·z, t → t/s_t."""
    A, B, C, D = (np.array(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    B[:, :nw] *= sw
    D[:, :nw] *= sw
    C[:nz] *= sz
    D[:nz] *= sz
    return control.ss(st * A, st * B, C, D)


def test_gamma_follows_the_scaling_laws():
    P = random_plant(7, 5, d11=0.3)
    _, _, g0, i0 = hinfsyn(P, 2, 2)
    for sw, sz, st in ((1e3, 1.0, 1.0), (1.0, 1e-6, 1.0), (1e-4, 1e5, 1.0),
                       (1.0, 1.0, 1e4), (1.0, 1.0, 1e-5)):
        Ps = _in_other_units(P, sw, sz, st)
        K, _, g, info = hinfsyn(Ps, 2, 2)
        assert info.family == "riccati"
        assert g == pytest.approx(g0 * sw * sz, rel=3e-3)
        assert info.lower_bound == pytest.approx(i0.lower_bound * sw * sz, rel=1e-3)
        assert _independent(Ps, K, 2, 2) == pytest.approx(g, rel=1e-6)


def test_h2_norm_follows_the_scaling_laws():
    """#24: h2syn's answer does not depend on units — ‖T‖₂ scales with the disturbance and
    the performance outputs and as √s_t with time (t → t/s_t), to 1e-6, down to outputs in
    units 1e8 apart (the Riccati route once returned a controller 16 % above the optimum
    there)."""
    P = random_plant(7, 5, d11=0.0)
    _, _, n0, _ = h2syn(P, 2, 2)
    for sw, sz, st in ((1e8, 1.0, 1.0), (1.0, 1e-8, 1.0), (1.0, 1e8, 1.0), (1e-4, 1e5, 1.0),
                       (1.0, 1.0, 1e4), (1.0, 1.0, 1e-4)):
        Ps = _in_other_units(P, sw, sz, st)
        K, _, n, info = h2syn(Ps, 2, 2)
        assert info.family == "riccati"
        assert n == pytest.approx(n0 * sw * sz * math.sqrt(st), rel=1e-6), (sw, sz, st)
        Kn = control.ss(K.A, K.B, K.C, K.D)
        assert norms.h2_norm(control.ss(Ps.A, Ps.B, Ps.C, Ps.D).lft(Kn, nu=2, ny=2)) == \
            pytest.approx(n, rel=1e-6)


def test_riccati_route_on_fifty_states():
    P = random_plant(11, 50)
    K, _, gamma, info = hinfsyn(P, 2, 2)
    assert info.family == "riccati"
    assert _independent(P, K, 2, 2) == pytest.approx(gamma, rel=1e-6)
    assert gamma <= info.lower_bound * 1.01


def test_the_engine_runs_lapack_on_one_thread_and_restores_the_limit(monkeypatch):
    """The γ-iteration's Schur forms are small: the engine limits BLAS to one thread while it
    runs (OpenBLAS's threads made the n = 50 design 10× slower on a loaded machine) and gives
    the caller's limit back."""
    from threadpoolctl import threadpool_info

    from ridebands.synthesis import engine

    def blas_threads():
        return sorted(m["num_threads"] for m in threadpool_info() if m["user_api"] == "blas")

    seen = []
    route = engine.riccati_hinf_route

    def spy(*args, **kwargs):
        seen.append(blas_threads())
        return route(*args, **kwargs)

    monkeypatch.setattr(engine, "riccati_hinf_route", spy)
    before = blas_threads()
    assert before  # numpy's OpenBLAS is seen
    _, _, gamma, info = hinfsyn(random_plant(0, 6, d11=0.0), 2, 2)
    assert info.family == "riccati" and seen
    assert all(t == [1] * len(before) for t in seen)
    assert blas_threads() == before


# -- singular problems ----------------------------------------------------------------------

def test_singular_plant_against_its_infimum():
    """ẋ = 0.5x + w + u, z = x + w, y = x: D12 = 0, D21 = 0. ‖T_zw‖∞ >= abs(T(j∞)) = 1 for
    every controller, and u = −k·y gives 1 + 1/(k − 0.5) -> 1: the infimum is 1, not
    attained. (y = x is the state: output feedback is asked for explicitly.)"""
    P = control.ss(0.5, [[1.0, 1.0]], [[1.0], [1.0]], [[1.0, 0.0], [0.0, 0.0]])
    K, _, gamma, info = hinfsyn(P, 1, 1, state_feedback=False)
    assert info.family == "elimination"
    assert 1.0 < gamma <= 1.01
    assert info.lower_bound == pytest.approx(1.0, rel=1e-4)
    assert _independent(P, K, 1, 1) == pytest.approx(gamma, rel=1e-6)
    assert any("singular problem" in d for d in info.diagnostics)


def singular_random_plant(seed, n):
    """random_plant with noise-free measurements: D21 = 0, a singular problem."""
    P = random_plant(seed, n)
    D = P.D.copy()
    D[4:, :3] = 0.0
    return control.ss(P.A, P.B, P.C, D)


def test_singular_random_plant_of_twenty_states():
    """n = 20, D21 = 0 (seeded): the engine's interior-point infimum against the same LMIs
    solved by Clarabel through cvxpy (another solver and formulation), and the verified γ
    against it and against an independent closed loop."""
    P = singular_random_plant(40, 20)
    K, _, gamma, info = hinfsyn(P, 2, 2)
    assert info.family == "elimination"
    assert _independent(P, K, 2, 2) == pytest.approx(gamma, rel=1e-6)
    assert info.lower_bound <= gamma <= 1.01 * info.lower_bound
    assert info.solves[0]["solver"] == "interior point (ridebands)"
    m = (P.A, P.B[:, :3], P.B[:, 3:], P.C[:4], P.D[:4, :3], P.D[:4, 3:], P.C[4:], P.D[4:, :3])
    g_ipm = elimination_gamma(*m, k0=gamma)[0]
    g_clarabel = elimination_gamma(*m, k0=gamma, solver="clarabel")[0]
    # the infimum is not attained here (the certificate diverges): both solvers agree to
    # their accuracy on such a problem, ~1e-4
    assert g_ipm == pytest.approx(g_clarabel, rel=1e-3)
    assert info.lower_bound == pytest.approx(g_ipm, rel=1e-3)
    assert g_clarabel <= gamma * (1 + 1e-6)


def test_singular_route_claims_no_lower_bound_its_controller_beats(monkeypatch):
    """An SDP that stops above the infimum (as on COMPleib AC18 and FS) must not become a
    lower bound that the verified controller contradicts: here the infimum estimate is
    inflated by 10 % on purpose."""
    import ridebands.synthesis.engine.elimination as el

    real = el.elimination_gamma
    monkeypatch.setattr(el, "elimination_gamma",
                        lambda *a, **k: (1.1 * real(*a, **k)[0], *real(*a, **k)[1:]))
    P = control.ss(0.5, [[1.0, 1.0]], [[1.0], [1.0]], [[1.0, 0.0], [0.0, 0.0]])
    K, _, gamma, info = hinfsyn(P, 1, 1, state_feedback=False)
    assert info.family == "elimination"
    assert math.isnan(info.lower_bound)
    assert any(d.startswith("optimality: not claimed") for d in info.diagnostics)
    assert not any("% above it" in d for d in info.diagnostics)
    assert _independent(P, K, 1, 1) == pytest.approx(gamma, rel=1e-6)


def test_unverifiable_high_gain_closed_loop_is_a_design_error():
    """State feedback of the n = 20 plant: the classic LMIs return a gain of ~3e7, whose loop
    python-control's lft refuses as not well posed (a rank test at working precision); that
    is a DesignError naming it, not a bare ValueError."""
    P = singular_random_plant(40, 20)
    Psf = control.ss(P.A, P.B, np.vstack([P.C[:4], np.eye(20)]),
                     np.vstack([P.D[:4], np.zeros((20, 5))]))
    with pytest.raises(DesignError, match="cannot be verified"):
        hinfsyn(Psf, 20, 2, state_feedback=True)


def test_python_control_issue_367_plant():
    """The plant on which slycot's SB10FD fails (D21 = 0)."""
    A = np.array([[-1, 0, 0], [0, -12, -5], [0, 4, 0]], dtype=float)
    B = np.array([[2, 0], [0, 0.5], [0, 0]])
    C = np.array([[-0.5, 0, -0.5], [0, 0, 0], [-0.5, 0, -0.5]])
    D = np.array([[0, 0], [0, 1], [0, 0]], dtype=float)
    P = control.ss(A, B, C, D)
    K, _, gamma, info = hinfsyn(P, 1, 1)
    assert info.family == "elimination"
    assert info.lower_bound <= gamma <= 1.01 * info.lower_bound
    assert _independent(P, K, 1, 1) == pytest.approx(gamma, rel=1e-6)


@pytest.mark.parametrize("name", ["AC4", "DIS5", "HE1", "NN2", "REA1", "AC17", "NN17"])
def test_compleib_problems(name):
    P, ny, nu = compleib_few()[name]
    K, _, gamma, info = hinfsyn(P, ny, nu)
    assert _independent(P, K, ny, nu) == pytest.approx(gamma, rel=1e-6)
    assert math.isfinite(info.lower_bound)
    assert info.lower_bound <= gamma <= 1.01 * info.lower_bound + 1e-9
    if info.family == "riccati":  # regular: slycot solves it too, judged by what it achieves
        achieved, _ = _slycot_achieved(P, ny, nu)
        assert gamma <= 1.01 * achieved


# -- messages -------------------------------------------------------------------------------

def _P():
    return control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                      [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], inputs=["w", "n", "u"],
                      outputs=["z", "z_u", "y"])


@pytest.mark.parametrize("kwargs, exc, match", [
    ({"conditioning": -1}, ParameterError, "conditioning"),
    ({"conditioning": math.nan}, ParameterError, "conditioning"),
    ({"search": {"sigma": (1.0,)}}, ParameterError, "search"),
    ({"constraints": OutputLimit("z_u", 1.0)}, ParameterTypeError, "constraints"),
    ({"family": "lmi"}, ParameterError, "family"),
])
def test_hinfsyn_bad_arguments(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        hinfsyn(_P(), 1, 1, **kwargs)


def test_plant_with_nan_and_counts():
    A = np.array([[math.nan]])
    with pytest.raises(ParameterError, match="P.A"):
        hinfsyn(control.ss(A, [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                           [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]]), 1, 1)
    with pytest.raises(ParameterError, match="nmeas"):
        hinfsyn(_P(), 0, 1)
    with pytest.raises(ParameterError, match="nmeas"):
        h2syn(_P(), 0, 1)
    with pytest.raises(ParameterError, match="riccati"):
        h2syn(_P(), 1, 1, riccati="maybe")
    # an integral float is an integer (checks.check_int): the same design as with ints
    _, _, g1, _ = hinfsyn(_P(), 1, 1.0)
    _, _, g2, _ = hinfsyn(_P(), 1, 1)
    assert g1 == g2


def test_h2_feedthrough_no_controller_can_cancel_is_named():
    # z1 = x + w with D12 = 0 on z1: no D_K reaches it
    P = control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
                   [[1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]], inputs=["w", "n", "u"],
                   outputs=["z1", "z_u", "y"])
    with pytest.raises(DesignError, match="infinite for every controller.*z1"):
        h2syn(P, 1, 1)


def test_no_limit_no_margin_message_names_the_plant():
    # unstabilisable: an unstable mode the control cannot reach
    P = control.ss([[1.0, 0.0], [0.0, -1.0]], [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]],
                   [[1.0, 0.0], [0.0, 0.0], [1.0, 1.0]],
                   [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    with pytest.raises(DesignError, match="not stabilisable.*1\\+0j") as e:
        hinfsyn(P, 1, 1)
    assert "relax the limits" not in str(e.value)


@pytest.mark.parametrize("band", [(4.0, math.inf), (5.0, 5.0001)])
def test_bands_on_output_feedback(band):
    P = _P()
    try:
        K, _, gamma, info = hinfsyn(P, 1, 1, band_hz=band)
    except RidebandsError as e:
        assert "detectable" not in str(e)
        return
    ref = norms.hinf_norm(control.ss(P.A, P.B, P.C, P.D).lft(
        control.ss(K.A, K.B, K.C, K.D), nu=1, ny=1), band_hz=band)
    assert gamma == pytest.approx(ref, rel=1e-6)
