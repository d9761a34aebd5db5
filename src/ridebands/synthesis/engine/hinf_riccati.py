"""The Riccati H∞ algorithm of the engine (layer 6): the route of a plain output-feedback
problem, and the loop shift of D22.

**Two-Riccati γ-iteration with general D-terms** (Glover & Doyle, Systems & Control Letters
11, 1988; Zhou, Doyle & Glover, *Robust and Optimal Control*, 1996, Thm 17.1). The plant
(D22 = 0) is first normalised: u = V·Σ⁻¹·ũ and z̃ = Q_zᵀ·z (an SVD of D12) give D12 = [0; I];
ỹ = Σ̃⁻¹·Ũᵀ·y and w = Q_w·w̃ (an SVD of D21) give D21 = [0, I]; both rotations are orthogonal,
so γ is unchanged. With D11 = [[D1111, D1112], [D1121, D1122]] (rows p1 − m2 | m2, columns
m1 − p2 | p2), R = D1•ᵀD1• − diag(γ²I, 0) and R̃ = D•1D•1ᵀ − diag(γ²I, 0), γ is achievable by
some stabilising controller iff

* γ > max(σ̄[D1111, D1112], σ̄[D1111ᵀ, D1121ᵀ]) (Parrott's bound),
* X∞ ⪰ 0 solves AᵀX + XA − (XB + C1ᵀD1•)R⁻¹(BᵀX + D1•ᵀC1) + C1ᵀC1 = 0 and stabilises
  A + B·F, F = −R⁻¹(D1•ᵀC1 + BᵀX∞) (B = [B1, B2]),
* Y∞ ⪰ 0 solves the dual equation (Aᵀ, Cᵀ = [C1; C2]ᵀ, B1B1ᵀ, R̃, B1D•1ᵀ) and stabilises
  A + L·C, L = −(B1D•1ᵀ + Y∞Cᵀ)R̃⁻¹,
* ρ(X∞Y∞) < γ².

The central controller (Q = 0) is K = [[Â, B̂1], [Ĉ1, D̂11]] with
D̂11 = −D1121·D1111ᵀ(γ²I − D1111D1111ᵀ)⁻¹D1112 − D1122, D̂12·D̂12ᵀ = I −
D1121(γ²I − D1111ᵀD1111)⁻¹D1121ᵀ, D̂21ᵀD̂21 = I − D1112ᵀ(γ²I − D1111D1111ᵀ)⁻¹D1112,
Z = (I − γ⁻²Y∞X∞)⁻¹, B̂2 = Z(B2 + L12)D̂12, Ĉ2 = −D̂21(C2 + F12), B̂1 = −ZL2 + B̂2D̂12⁻¹D̂11,
Ĉ1 = F2 + D̂11D̂21⁻¹Ĉ2, Â = A + BF + B̂1D̂21⁻¹Ĉ2 (F = [F11; F12; F2], L = [L11, L12, L2]
partitioned like w and z).

The route applies when D12 has full column rank, D21 full row rank and neither
(A, B2, C1, D12) nor (A, B1, C2, D21) has a zero on the imaginary axis; each is tested first
and a failed test is returned as the reason (the caller falls back to the LMIs). γ is found
by bisection between the largest γ found infeasible (reported as the lower bound) and the
smallest feasible; the controller is the central one at (1 + conditioning)·γ_feasible, which
keeps Z and the controller well conditioned.

**Loop shift of D22** (:func:`shift_d22`): a controller K0 designed for the plant with
D22 = 0 (measurement y − D22·u) gives u = K0·(y − D22·u), i.e. K = K0·(I + D22·K0)⁻¹.
"""

from __future__ import annotations

import math
import time

import numpy as np
import scipy.linalg

from ...errors import DesignError
from .problem import Problem

__all__: list[str] = []  # internal, called by the engine's dispatcher

#: relative rank tolerance of D12 and D21 (singular values below this × the largest are zero)
RANK_TOL = 1e-8
#: a zero λ is on the imaginary axis when abs(Re λ) <= this × max(1, abs(λ)) (scaled units):
#: tight, because a lightly damped zero (COMPleib EB3: ζ ≈ 1e-7) is a regular problem the
#: γ-iteration solves; nearer the axis its Hamiltonian Schur test refuses it anyway
AXIS_TOL = 1e-10


def shift_d22(AK, BK, CK, DK, D22):
    """K = K0·(I + D22·K0)⁻¹ in state space (module docstring), for u = K·y.

    Parameters
    ----------
    AK, BK, CK, DK : ndarray
        K0, designed for the plant with D22 = 0 (AK may be 0×0: a static gain).
    D22 : ndarray
        The plant's feedthrough from u to y (ny × nu).

    Returns
    -------
    (AK, BK, CK, DK) of K.
    """
    nu = DK.shape[0]
    M0 = np.eye(nu) + DK @ D22
    if np.linalg.cond(M0) > 1e12:
        raise DesignError("the loop with D22 is ill-posed: I + D_K·D22 is singular for the "
                          "controller designed without D22")
    M = np.linalg.inv(M0)
    CKn = M @ CK
    DKn = M @ DK
    AKn = AK - BK @ D22 @ CKn
    BKn = BK @ (np.eye(D22.shape[0]) - D22 @ DKn)
    return AKn, BKn, CKn, DKn


def _svd_rank(M):
    s = np.linalg.svd(M, compute_uv=False) if M.size else np.zeros(0)
    return int(np.sum(s > RANK_TOL * max(s.max(initial=0.0), 1e-300))) if s.size else 0


def _axis_zeros(A, C):
    """Eigenvalues of A on the imaginary axis that C does not observe (PBH). With D12 = [0; I]
    the zeros of (A, B2, C1, D12) are the unobservable modes of (A − B2·C1_I, C1_0); with
    D21 = [0, I] those of (A, B1, C2, D21) the uncontrollable modes of (A − B1_I·C2, B1_0)
    (pass the transposes)."""
    n = A.shape[0]
    lam = np.linalg.eigvals(A) if n else np.zeros(0)
    bad = []
    for x in lam:
        if abs(x.real) <= AXIS_TOL * max(1.0, abs(x)):
            M = np.vstack([A - x * np.eye(n), C])
            s = np.linalg.svd(M, compute_uv=False)
            if s[-1] <= 1e-7 * max(s[0], 1.0):
                bad.append(complex(x))
    return bad


class _Normalised:
    """The plant with D12 = [0; I] and D21 = [0, I], and the transforms back."""

    def __init__(self, A, B1, B2, C1, D11, D12, C2, D21):
        p1, m2 = D12.shape
        p2, m1 = D21.shape
        U, s, Vt = np.linalg.svd(D12)  # D12 = U[:, :m2]·diag(s)·Vt
        self.Tu = Vt.T / s[None, :]  # u = Tu·ũ
        Qz = np.hstack([U[:, m2:], U[:, :m2]])  # z̃ = Qzᵀ·z: D12 → [0; I]
        U2, s2, V2t = np.linalg.svd(D21)  # D21 = U2·diag(s2)·V2t[:p2]
        self.Ty = (U2 / s2[None, :]).T  # ỹ = Ty·y
        V2 = V2t.T
        Qw = np.hstack([V2[:, p2:], V2[:, :p2]])  # w = Qw·w̃: D21 → [0, I]
        self.A = A
        self.B1 = B1 @ Qw
        self.B2 = B2 @ self.Tu
        self.C1 = Qz.T @ C1
        self.C2 = self.Ty @ C2
        self.D11 = Qz.T @ D11 @ Qw
        self.D12 = Qz.T @ D12 @ self.Tu
        self.D21 = self.Ty @ D21 @ Qw
        # exact structure (the rotations leave ~1e-16 off the pattern)
        self.D12 = np.vstack([np.zeros((p1 - m2, m2)), np.eye(m2)])
        self.D21 = np.hstack([np.zeros((p2, m1 - p2)), np.eye(p2)])
        self.sizes = (p1, m1, m2, p2)

    def parrott(self) -> float:
        p1, m1, m2, p2 = self.sizes
        D = self.D11
        a = D[:p1 - m2, :]  # [D1111, D1112]
        b = D[:, :m1 - p2]  # [D1111; D1121]
        sa = np.linalg.norm(a, 2) if a.size else 0.0
        sb = np.linalg.norm(b, 2) if b.size else 0.0
        return float(max(sa, sb))


def _care(A, B, Q, R, S):
    """The stabilising solution of AᵀX + XA − (XB + S)R⁻¹(BᵀX + Sᵀ) + Q = 0 (R invertible,
    possibly indefinite) from the ordered real Schur form of the 2n Hamiltonian (balanced
    first); a string when it has no stabilising solution."""
    n = A.shape[0]
    RiSt = np.linalg.solve(R, S.T)
    RiBt = np.linalg.solve(R, B.T)
    Ar = A - B @ RiSt
    H = np.block([[Ar, -B @ RiBt], [-(Q - S @ RiSt), -Ar.T]])
    if not np.all(np.isfinite(H)):
        return "the Hamiltonian is not finite"
    Hb, (sca, _) = scipy.linalg.matrix_balance(H, permute=False, separate=True)
    try:
        T, U, sdim = scipy.linalg.schur(Hb, output="real", sort="lhp")
    except (np.linalg.LinAlgError, ValueError):  # the reordering failed next to the axis
        return "the Hamiltonian has eigenvalues on the imaginary axis"
    ev = np.diag(T)  # real parts of the eigenvalues (2×2 blocks share theirs)
    scale = max(1.0, float(np.abs(T).max()))
    if sdim != n or np.abs(ev).min() <= 1e-10 * scale:
        return "the Hamiltonian has eigenvalues on the imaginary axis"
    U = sca[:, None] * U[:, :n]  # the stable subspace of H (unbalanced)
    U11, U21 = U[:n], U[n:]
    if np.linalg.cond(U11) > 1e12:
        return "the stable subspace of the Hamiltonian is not a graph (X would be infinite)"
    X = np.linalg.solve(U11.T, U21.T).T
    return 0.5 * (X + X.T)


def _riccatis(nm: _Normalised, g: float):
    """(X∞, Y∞, F, L) at γ = g, or the reason the γ is not achievable (a string)."""
    A, B1, B2, C1, C2, D11 = nm.A, nm.B1, nm.B2, nm.C1, nm.C2, nm.D11
    p1, m1, m2, p2 = nm.sizes
    n = A.shape[0]
    B = np.hstack([B1, B2])
    C = np.vstack([C1, C2])
    D1d = np.hstack([D11, nm.D12])  # D1•
    Dd1 = np.vstack([D11, nm.D21])  # D•1
    R = D1d.T @ D1d
    R[:m1, :m1] -= g * g * np.eye(m1)
    X = _care(A, B, C1.T @ C1, R, C1.T @ D1d)
    if isinstance(X, str):
        return "X∞: " + X
    sx = max(1.0, float(np.abs(X).max()))
    if n and np.linalg.eigvalsh(X).min() < -1e-9 * sx:
        return "X∞ is not positive semidefinite"
    Rt = Dd1 @ Dd1.T
    Rt[:p1, :p1] -= g * g * np.eye(p1)
    Y = _care(A.T, C.T, B1 @ B1.T, Rt, B1 @ Dd1.T)
    if isinstance(Y, str):
        return "Y∞: " + Y
    sy = max(1.0, float(np.abs(Y).max()))
    if n and np.linalg.eigvalsh(Y).min() < -1e-9 * sy:
        return "Y∞ is not positive semidefinite"
    rho = float(np.abs(np.linalg.eigvals(X @ Y)).max()) if n else 0.0
    if rho >= g * g:
        return f"ρ(X∞Y∞) = {rho:.4g} >= γ²"
    F = -np.linalg.solve(R, D1d.T @ C1 + B.T @ X)
    L = -np.linalg.solve(Rt.T, (B1 @ Dd1.T + Y @ C.T).T).T
    return X, Y, F, L


def _central(nm: _Normalised, g, X, Y, F, L):
    """The central controller at γ = g (module docstring), in normalised signals."""
    p1, m1, m2, p2 = nm.sizes
    n = nm.A.shape[0]
    D = nm.D11
    r1, c1 = p1 - m2, m1 - p2
    D1111, D1112 = D[:r1, :c1], D[:r1, c1:]
    D1121, D1122 = D[r1:, :c1], D[r1:, c1:]
    G1 = g * g * np.eye(r1) - D1111 @ D1111.T
    G2 = g * g * np.eye(c1) - D1111.T @ D1111
    Dh11 = -D1121 @ D1111.T @ np.linalg.solve(G1, D1112) - D1122 if r1 else -D1122
    M12 = np.eye(m2) - (D1121 @ np.linalg.solve(G2, D1121.T) if c1 else 0.0)
    M21 = np.eye(p2) - (D1112.T @ np.linalg.solve(G1, D1112) if r1 else 0.0)
    Dh12 = np.linalg.cholesky(0.5 * (M12 + M12.T))
    Dh21 = np.linalg.cholesky(0.5 * (M21 + M21.T)).T
    F12, F2 = F[c1:m1], F[m1:]
    L12, L2 = L[:, r1:p1], L[:, p1:]
    Z = np.linalg.inv(np.eye(n) - (Y @ X) / (g * g))
    B = np.hstack([nm.B1, nm.B2])
    Bh2 = Z @ (nm.B2 + L12) @ Dh12
    Ch2 = -Dh21 @ (nm.C2 + F12)
    Bh1 = -Z @ L2 + Bh2 @ np.linalg.solve(Dh12, Dh11)
    Ch1 = F2 + Dh11 @ np.linalg.solve(Dh21, Ch2)
    Ah = nm.A + B @ F + Bh1 @ np.linalg.solve(Dh21, Ch2)
    return Ah, Bh1, Ch1, Dh11, float(np.linalg.cond(np.eye(n) - (Y @ X) / (g * g)))


def riccati_hinf(A, B1, B2, C1, D11, D12, C2, D21, *, conditioning: float = 2e-3,
                 rtol: float = 5e-4, gamma_max: float = 1e8, bracket=None):
    """H∞ output feedback by the γ-iteration of the module docstring (D22 = 0).

    Parameters
    ----------
    A, B1, B2, C1, D11, D12, C2, D21 : ndarray
        The plant, in any consistent units (the caller scales it).
    conditioning : float
        The controller is the central one at (1 + conditioning)·γ_feasible.
    rtol : float
        Relative width of the final bisection bracket.
    gamma_max : float
        Upper end of the search, relative to max(1, Parrott's bound).
    bracket : (float, float), optional
        (lower, upper) of a previous call on the same plant: no search, only the controller.

    Returns
    -------
    (AK, BK, CK, DK, gamma_controller, gamma_lower, diag) or a string naming why the route
    does not apply (the caller falls back to the LMIs).
    """
    p1, m2 = D12.shape
    p2, m1 = D21.shape
    if _svd_rank(D12) < m2:
        return "D12 does not have full column rank"
    if _svd_rank(D21) < p2:
        return "D21 does not have full row rank"
    nm = _Normalised(A, B1, B2, C1, D11, D12, C2, D21)
    # imaginary-axis zeros of the control and the measurement pencils
    C1_0, C1_I = nm.C1[:p1 - m2], nm.C1[p1 - m2:]
    bad = _axis_zeros(A - nm.B2 @ C1_I, C1_0)
    if bad:
        return (f"(A, B2, C1, D12) has a zero on the imaginary axis at "
                f"{bad[0].real:.3g}{bad[0].imag:+.3g}j")
    B1_0, B1_I = nm.B1[:, :m1 - p2], nm.B1[:, m1 - p2:]
    bad = _axis_zeros((A - B1_I @ nm.C2).T, B1_0.T)
    if bad:
        return (f"(A, B1, C2, D21) has a zero on the imaginary axis at "
                f"{bad[0].real:.3g}{bad[0].imag:+.3g}j")
    g0 = nm.parrott()
    lo = g0
    hi = max(2.0 * g0, 1.0)
    tests = 0
    top = gamma_max * max(1.0, g0)
    while bracket is None:
        tests += 1
        got = _riccatis(nm, hi)
        if not isinstance(got, str):
            break
        lo = hi
        hi *= 4.0
        if hi > top:
            return f"no γ <= {top:.3g} passes the Riccati tests (last: {got})"
    if bracket is not None:
        lo, hi = bracket
    # bisection (geometric once the lower end is positive)
    while bracket is None and hi - lo > rtol * hi:
        mid = math.sqrt(lo * hi) if lo > 0 else 0.5 * hi
        if lo == 0 and hi < 1e-12:
            break
        tests += 1
        r = _riccatis(nm, mid)
        if isinstance(r, str):
            lo = mid
        else:
            hi = mid
    gk = hi * (1 + conditioning)
    got = _riccatis(nm, gk)
    if isinstance(got, str):  # the bracket's upper end is feasible: use it
        gk = hi
        got = _riccatis(nm, gk)
        if isinstance(got, str):
            return f"the Riccati tests are not reproducible at γ = {gk:.6g} ({got})"
    X, Y, F, L = got
    Ah, Bh, Ch, Dh, condZ = _central(nm, gk, X, Y, F, L)
    # back to the signals of the caller: ũ = K̃·ỹ, u = Tu·ũ, ỹ = Ty·y
    AK, BK, CK, DK = Ah, Bh @ nm.Ty, nm.Tu @ Ch, nm.Tu @ Dh @ nm.Ty
    diag = {"riccati_tests": tests, "cond_I_minus_YX": condZ, "parrott_bound": g0,
            "bracket": (lo, hi)}
    return AK, BK, CK, DK, gk, lo, diag


def riccati_hinf_route(problem: Problem, conditioning, info, bracket=None):
    """:func:`riccati_hinf` on ``problem``'s plant in its initial scaling: the scaled
    controller, certificate and diagnostics (``info`` gets the family, the lower bound and
    the solve), or the reason the route does not apply."""
    sp = problem.scaled(limits=())[0]
    t = time.perf_counter()
    got = riccati_hinf(sp.A, sp.B1, sp.B2, sp.C1, sp.D11, sp.D12, sp.C2, sp.D21,
                       conditioning=conditioning, bracket=bracket)
    if isinstance(got, str):
        return got
    AK, BK, CK, DK, gk, lo, diag = got
    info.family = "riccati"
    info.lower_bound = lo
    info.solves.append({"step": "riccati", "solver": "scipy.linalg.solve_continuous_are",
                        "status": "solved", "time_s": time.perf_counter() - t,
                        "chosen": True, "evaluations": diag["riccati_tests"]})
    return AK, BK, CK, DK, gk, diag
