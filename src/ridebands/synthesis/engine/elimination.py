"""The elimination-LMI algorithm of the engine (layer 6): H∞ output feedback of singular
problems.

**γ** (Gahinet & Apkarian, Int. J. Robust Nonlinear Control 4, 1994): with N_R a basis of
ker [B2ᵀ, D12ᵀ] and N_S one of ker [C2, D21], γ is achievable by a full-order controller
iff there are R = Rᵀ, S = Sᵀ with

    diag(N_R, I)ᵀ [[AR + RAᵀ, RC1ᵀ, B1], [C1R, −γI, D11], [B1ᵀ, D11ᵀ, −γI]] diag(N_R, I) ≺ 0,
    diag(N_S, I)ᵀ [[AᵀS + SA, SB1, C1ᵀ], [B1ᵀS, −γI, D11ᵀ], [C1, D11, −γI]] diag(N_S, I) ≺ 0,
    [[R, I], [I, S]] ⪰ 0.

No rank assumption on D12 or D21, no condition on imaginary-axis zeros: the singular problems
the Riccati route refuses. Only R and S are variables (n(n + 1) of them, against the
3n² + … of the change of variables).

**Controller** (:func:`regularised`): the plant with z_ε = [z; ε·x; ε·u] and
w_ε = [w; ε·w_x; ε·v] (a disturbance ε·w_x on ẋ, a noise ε·v on y) has D12, D21 of full rank
and no imaginary-axis zero, so the two-Riccati central controller of
:mod:`ridebands.synthesis.engine.hinf_riccati` exists for it; its norm under any controller is at
least the original's (outputs and inputs are only added), so the controller's verified γ on
the original plant lies between γ_inf and the regularised optimum. The engine tries
ε = 1e-2, 1e-3, … in its scaled units (entries of order one) and keeps the first controller
within 1 % of γ_inf (else the best), reporting ε and the γ it costs. When the infimum is not
attained (a singular problem), [[R, I], [I, S]] becomes singular as γ → γ_inf: its condition
number at γ_inf is reported.

**Solver** (:func:`_ipm`): the SDP in R, S, γ is solved by a primal-dual interior-point
method of its own (Nesterov–Todd scaling, Mehrotra's predictor-corrector, an infeasible
start), whose Schur complement Σ A*(V·A(·)·V) is formed in closed form from the structure of
the LMIs — each block is F0 + PᵀXQ + QᵀXP in a symmetric X, whose Schur block is a sum of
Kronecker products (:meth:`_Block.schur`) — in O(n⁴), then one dense Cholesky of order
n(n + 1) + 1 per iteration. Clarabel, on the same SDP, factorises the KKT system of the
dense projected LMIs (its cost grows as n⁶: 12 s at n = 20, 164 s at n = 40, against 1.6 s
and 12 s here, in one run on the loaded 2-core machine: benchmarks/bench_elimination.py).
tr R + tr S <= ρ (1e8, in the scaled units) keeps the certificate bounded where the infimum
is not attained. z is divided by the γ of the ε = 1e-2 regularised controller first, so that
γ is at most one in the SDP. The lower bound reported is γ_inf less twice the method's
accuracy (the larger of the complementarity gap and primal − dual objective, relative; at
least 1e-6) — on singular problems whose certificate diverges that accuracy is ~1e-4 for
any solver — and none at all when a verified controller achieves less than it (the solver
stopped above the infimum: said in ``info.diagnostics``). Where the method does not
converge, the Clarabel formulation (:func:`_lmis`) is solved instead, as before.
"""

from __future__ import annotations

import copy
import math
import time
from types import SimpleNamespace

import cvxpy as cp
import numpy as np
import scipy.linalg

from ...errors import DesignError, ParameterError
from ..lmi import solve
from .hinf_riccati import riccati_hinf
from .problem import Problem

__all__: list[str] = []  # internal, called by the engine's dispatcher

EPS = 1e-7  # strictness of the LMIs (scaled units)


def _outer(N, k):
    return scipy.linalg.block_diag(N, np.eye(k))


def _lmis(A, B1, B2, C1, D11, D12, C2, D21, R, S, gam, margin=EPS):
    n = A.shape[0]
    nw, nz = B1.shape[1], C1.shape[0]
    NR = scipy.linalg.null_space(np.hstack([B2.T, D12.T]))
    NS = scipy.linalg.null_space(np.hstack([C2, D21]))
    cons = []
    MR = cp.bmat([[A @ R + R @ A.T, R @ C1.T, B1],
                  [C1 @ R, -gam * np.eye(nz), D11],
                  [B1.T, D11.T, -gam * np.eye(nw)]])
    WR = _outer(NR, nw)
    cons.append(WR.T @ MR @ WR << -margin * np.eye(WR.shape[1]))
    MS = cp.bmat([[A.T @ S + S @ A, S @ B1, C1.T],
                  [B1.T @ S, -gam * np.eye(nw), D11.T],
                  [C1, D11, -gam * np.eye(nz)]])
    WS = _outer(NS, nz)
    cons.append(WS.T @ MS @ WS << -margin * np.eye(WS.shape[1]))
    XX = cp.bmat([[R, np.eye(n)], [np.eye(n), S]])
    return cons, XX


RHO = 1e8  # tr R + tr S <= RHO (scaled units): a bounded certificate where γ_inf is not attained
TOL = 1e-7  # the interior-point method's relative gap and residuals


class _Sym:
    """Symmetric n×n variables by their upper triangles (row <= column), E_p the basis."""

    def __init__(self, n):
        self.n = n
        self.I, self.J = np.triu_indices(n)
        diag = self.I == self.J
        self.d = np.where(diag, 1.0, 2.0)  # tr(E_p·Y) = d_p·Y_ij
        self.e = np.where(diag, 0.5, 1.0)  # a diagonal entry is counted twice in reduce
        self.m = len(self.I)
        self.tr = diag.astype(float)
        self.a, self.b = self.I * n + self.J, self.J * n + self.I

    def mat(self, v):
        X = np.zeros((self.n, self.n))
        X[self.I, self.J] = v
        X[self.J, self.I] = v
        return X

    def dual(self, Y):
        """(tr(E_p·Y))_p for a symmetric Y."""
        return self.d * Y[self.I, self.J]

    def reduce(self, K):
        """(Σ_{(i,j)∈p} Σ_{(k,l)∈q} K[i·n + j, k·n + l])_pq, the symmetric part of K."""
        Kc = K[:, self.a] + K[:, self.b]
        return (Kc[self.a] + Kc[self.b]) * self.e[:, None] * self.e[None, :]


class _Block:
    """An LMI F(x) = F0 + Σ_v (P_vᵀ·X_v·Q_v + Q_vᵀ·X_v·P_v) + Σ_s x_s·G_s ⪰ 0 in symmetric
    matrices X_v and scalars x_s."""

    def __init__(self, F0, maps, consts):
        self.F0, self.maps, self.consts = F0, maps, consts

    def value(self, Xs, sc):
        F = self.F0.copy()
        for v, (P, Q) in self.maps.items():
            T = P.T @ Xs[v] @ Q
            F += T + T.T
        for s, G in self.consts.items():
            F += sc[s] * G
        return F

    def adjoint(self, Y, sym, out, nm):
        """out += A*(Y), the coefficients tr(Y·∂F/∂x)."""
        for v, (P, Q) in self.maps.items():
            T = Q @ Y @ P.T
            out[v * sym.m:(v + 1) * sym.m] += sym.dual(T + T.T)
        for s, G in self.consts.items():
            out[nm + s] += np.sum(Y * G)

    def schur(self, V, sym, H, K, nm):
        """H += A*(V·A(·)·V): tr(V·L_a(X)·V·L_b(Y)) of L(X) = PᵀXQ + QᵀXP is a sum of terms
        tr(X·B·Y·C), i.e. of kron(Cᵀ, B) in vec(X), vec(Y); the matrix-variable parts go to
        K (n²×n², reduced to the symmetric basis by the caller)."""
        m = sym.m
        maps = list(self.maps.items())
        for v, (P, Q) in maps:
            PV, QV = P @ V, Q @ V
            for u, (Pu, Qu) in maps:
                if u < v:
                    continue
                if P is Q and Pu is Qu:
                    k4 = 4 * np.kron(PV @ Pu.T, PV @ Pu.T)
                else:  # kron(B, C) and kron(C, B) have the same symmetric part
                    k4 = 2 * (np.kron(PV @ Qu.T, QV @ Pu.T) + np.kron(PV @ Pu.T, QV @ Qu.T))
                K[v, u] = K[v, u] + k4 if (v, u) in K else k4
            for s, G in self.consts.items():
                T = QV @ G @ V @ P.T
                col = sym.dual(T + T.T)
                H[v * m:(v + 1) * m, nm + s] += col
                H[nm + s, v * m:(v + 1) * m] += col
        for s, G in self.consts.items():
            VG = V @ G
            for r, G2 in self.consts.items():
                H[nm + s, nm + r] += np.sum(VG * (V @ G2).T)


def _cholesky(H):
    """cho_factor of the unit-diagonal Schur complement H, with the smallest of
    1e-14 … 1e-8 added to its diagonal where rounding makes it indefinite."""
    for reg in (0.0, 1e-14, 1e-12, 1e-10, 1e-8):
        try:
            return scipy.linalg.cho_factor(H + reg * np.eye(len(H)) if reg else H)
        except np.linalg.LinAlgError:
            continue
    raise np.linalg.LinAlgError("the Schur complement is not positive definite")


def _maxstep(M, D):
    """The largest α with M + α·D ⪰ 0 (inf if every α >= 0)."""
    L = np.linalg.cholesky(M)
    Li = scipy.linalg.solve_triangular(L, np.eye(L.shape[0]), lower=True)
    lam = np.linalg.eigvalsh(Li @ D @ Li.T).min()
    return math.inf if lam >= 0 else -1.0 / lam


def _direction(it, Rc, Rl):
    """The NT direction of :func:`_ipm` for the complementarity right-hand side Rc (Rl):
    ΔS = A·Δx − rp, ΔZ = Rc − V·ΔS·V, A*(ΔZ) = −rd."""
    rhs = it.rd + it.al * (Rl + it.lz / it.ls * it.rpl)
    for b, Ri, Vi, rpi in zip(it.blocks, Rc, it.Vs, it.rp, strict=True):
        b.adjoint(Ri + Vi @ rpi @ Vi, it.sym, rhs, it.nm)
    dx = it.dsc * scipy.linalg.cho_solve(it.cf, it.dsc * rhs)
    Xd, scd = it.split(dx)
    dS = [b.value(Xd, scd) - b.F0 - rpi for b, rpi in zip(it.blocks, it.rp, strict=True)]
    dZ = [Ri - Vi @ dSi @ Vi for Ri, Vi, dSi in zip(Rc, it.Vs, dS, strict=True)]
    dls = it.al @ dx - it.rpl
    return dx, dS, [(d + d.T) / 2 for d in dZ], dls, Rl - it.lz / it.ls * dls


def _steps(it, dS, dZ, dls, dlz):
    """The primal and dual step lengths to the boundary, at most 1."""
    ap = min([_maxstep(Si, d) for Si, d in zip(it.S, dS, strict=True)]
             + [-it.ls / dls if dls < 0 else math.inf])
    ad = min([_maxstep(Zi, d) for Zi, d in zip(it.Z, dZ, strict=True)]
             + [-it.lz / dlz if dlz < 0 else math.inf])
    return min(1.0, ap), min(1.0, ad)


def _ipm(blocks, lin, sym, nmat, c, x, max_iter=250):
    """min cᵀx s.t. F_b(x) ⪰ 0 (blocks) and a0 + aᵀx >= 0 (``lin``, one (a0, a)): the
    infeasible primal-dual method of the module docstring; the dual is A*(Z) = c, Z ⪰ 0.
    Returns (x, stats) or (None, stats)."""
    m, nm, N = sym.m, nmat * sym.m, len(x)
    a0, al = lin

    def split(x):
        return [sym.mat(x[v * m:(v + 1) * m]) for v in range(nmat)], x[nm:]

    Xs, sc = split(x)
    S, Z = [], []
    for b in blocks:
        F = b.value(Xs, sc)
        sh = -np.linalg.eigvalsh(F).min()
        S.append(F + (sh + 1.0) * np.eye(len(F)) if sh > -1.0 else F)
        Z.append(np.eye(len(F)))
    ls = max(a0 + al @ x, 1.0)
    lz = 1.0 / ls
    nu = sum(len(b.F0) for b in blocks) + 1
    scale_p = 1.0 + max(np.abs(b.F0).max() for b in blocks)
    stats = {"status": "iteration limit", "iterations": max_iter}
    loose = (None, stats)
    for it in range(max_iter):
        Xs, sc = split(x)
        rp = [Si - b.value(Xs, sc) for Si, b in zip(S, blocks, strict=True)]
        rpl = ls - (a0 + al @ x)
        rd = al * lz - c
        for b, Zi in zip(blocks, Z, strict=True):
            b.adjoint(Zi, sym, rd, nm)
        gap = sum(np.sum(Si * Zi) for Si, Zi in zip(S, Z, strict=True)) + ls * lz
        pobj = float(c @ x)
        pinf = max(max(np.abs(r).max() for r in rp), abs(rpl)) / scale_p
        dinf = np.abs(rd).max()
        dobj = -sum(np.sum(b.F0 * Zi) for b, Zi in zip(blocks, Z, strict=True)) - a0 * lz
        stats = {"status": "iteration limit", "iterations": it,
                 "gap": float(gap / max(1, abs(pobj))), "primal_residual": float(pinf),
                 "dual_residual": float(dinf)}
        # the accuracy of γ: complementarity and primal − dual objective
        stats["accuracy"] = float(max(gap, abs(pobj - dobj)) / max(1.0, abs(pobj)))
        if gap <= TOL * max(1.0, abs(pobj)) and pinf <= 0.1 * TOL and dinf <= TOL:
            return x, {**stats, "status": "optimal"}
        if gap <= 1e4 * TOL * max(1.0, abs(pobj)) and pinf <= 0.1 * TOL and dinf <= 1e3 * TOL:
            loose = (x, {**stats, "status": "optimal_inaccurate"})  # if it goes no further
        try:  # the NT scaling V = W⁻¹ (W·Z·W = S) of every block
            Vs, Sinv = [], []
            for Si, Zi in zip(S, Z, strict=True):
                L = np.linalg.cholesky(Si)
                lam, U = np.linalg.eigh(L.T @ Zi @ L)
                Li = scipy.linalg.solve_triangular(L, np.eye(len(L)), lower=True)
                Vi = Li.T @ (U * np.sqrt(np.maximum(lam, 0.0))) @ U.T @ Li
                Vs.append((Vi + Vi.T) / 2)
                Sinv.append(Li.T @ Li)
            H, K = np.zeros((N, N)), {}
            for b, Vi in zip(blocks, Vs, strict=True):
                b.schur(Vi, sym, H, K, nm)
            for (v, u), Kvu in K.items():
                Hb = sym.reduce(Kvu)
                H[v * m:(v + 1) * m, u * m:(u + 1) * m] += Hb
                if u != v:
                    H[u * m:(u + 1) * m, v * m:(v + 1) * m] += Hb.T
            H += np.outer(al, al) * (lz / ls)
            dsc = 1.0 / np.sqrt(np.maximum(np.diag(H), 1e-300))
            cf = _cholesky(H * dsc[:, None] * dsc[None, :])
        except (np.linalg.LinAlgError, ValueError):
            return loose if loose[0] is not None else (None, {**stats, "status":
                                                              "numerical failure"})

        it_ = SimpleNamespace(blocks=blocks, sym=sym, nm=nm, split=split, al=al, rd=rd,
                              rp=rp, rpl=rpl, Vs=Vs, cf=cf, dsc=dsc, S=S, Z=Z, ls=ls, lz=lz)
        try:
            mu = gap / nu  # Mehrotra: the affine step, then the centred and corrected one
            dx, dS, dZ, dls, dlz = _direction(it_, [-Zi for Zi in Z], -lz)
            ap, ad = _steps(it_, dS, dZ, dls, dlz)
            gap_a = (sum(np.sum((Si + ap * a) * (Zi + ad * b)) for Si, Zi, a, b
                         in zip(S, Z, dS, dZ, strict=True)) + (ls + ap * dls) * (lz + ad * dlz))
            sigma = min(1.0, (gap_a / gap) ** 3)
            Rc = []
            for Zi, Sii, a, b in zip(Z, Sinv, dS, dZ, strict=True):
                T = Sii @ a @ b
                Rc.append(sigma * mu * Sii - Zi - (T + T.T) / 2)
            dx, dS, dZ, dls, dlz = _direction(it_, Rc, sigma * mu / ls - lz - dls * dlz / ls)
            ap, ad = _steps(it_, dS, dZ, dls, dlz)
        except np.linalg.LinAlgError:
            return loose if loose[0] is not None else (None, {**stats, "status":
                                                              "numerical failure"})
        ap, ad = 0.9 * ap, 0.9 * ad
        x = x + ap * dx
        S = [Si + ap * d for Si, d in zip(S, dS, strict=True)]
        ls += ap * dls
        Z = [Zi + ad * d for Zi, d in zip(Z, dZ, strict=True)]
        lz += ad * dlz
    return loose if loose[0] is not None else (None, stats)


def _blocks(A, B1, B2, C1, D11, D12, C2, D21):
    """The three LMIs of the module docstring as :class:`_Block` s in R (0), S (1), γ (0),
    each ⪰ 0."""
    n = A.shape[0]
    nw, nz = B1.shape[1], C1.shape[0]
    WR = _outer(scipy.linalg.null_space(np.hstack([B2.T, D12.T])), nw)
    WS = _outer(scipy.linalg.null_space(np.hstack([C2, D21])), nz)
    Z, Id = np.zeros, np.eye
    U = np.hstack([Id(n), Z((n, nz + nw))])
    G = scipy.linalg.block_diag(Z((n, n)), Id(nz + nw))
    M0 = np.block([[Z((n, n + nz)), B1], [Z((nz, n + nz)), D11], [B1.T, D11.T, Z((nw, nw))]])
    out = [_Block(-WR.T @ M0 @ WR, {0: (-U @ WR, np.hstack([A.T, C1.T, Z((n, nw))]) @ WR)},
                  {0: WR.T @ G @ WR})]
    M0 = np.block([[Z((n, n + nw)), C1.T], [Z((nw, n + nw)), D11.T], [C1, D11, Z((nz, nz))]])
    out.append(_Block(-WS.T @ M0 @ WS, {1: (-U @ WS, np.hstack([A, B1, Z((n, nz))]) @ WS)},
                      {0: WS.T @ G @ WS}))
    E1 = np.hstack([Id(n), Z((n, n))]) / math.sqrt(2)
    E2 = np.hstack([Z((n, n)), Id(n)]) / math.sqrt(2)
    out.append(_Block(np.block([[Z((n, n)), Id(n)], [Id(n), Z((n, n))]]),
                      {0: (E1, E1), 1: (E2, E2)}, {}))
    return [b for b in out if len(b.F0)]


def _ipm_gamma(A, B1, B2, C1, D11, D12, C2, D21):
    """min γ over the elimination LMIs by :func:`_ipm`, from R = S = I, γ = 1: ((γ, R, S),
    stats), or (None, stats) where it did not converge."""
    n = A.shape[0]
    sym = _Sym(n)
    m = sym.m
    c = np.zeros(2 * m + 1)
    c[-1] = 1.0
    x0 = np.concatenate([sym.tr, sym.tr, [1.0]])
    lin = (RHO, -np.concatenate([sym.tr, sym.tr, [0.0]]))
    x, stats = _ipm(_blocks(A, B1, B2, C1, D11, D12, C2, D21), lin, sym, 2, c, x0)
    if x is None:
        return None, stats
    return (float(x[-1]), sym.mat(x[:m]), sym.mat(x[m:2 * m])), stats


def elimination_gamma(A, B1, B2, C1, D11, D12, C2, D21, k0=1.0, solver="auto"):
    """The infimum γ of the elimination LMIs (module docstring), D22 = 0, scaled data; z is
    divided by ``k0`` (an upper bound of γ, so that γ is of order one in the SDP).
    ``solver``: "auto" (:func:`_ipm`, Clarabel where it does not converge) or "clarabel"
    (the cvxpy formulation only: tests and benchmarks/bench_elimination.py compare them).

    Returns
    -------
    (gamma_inf, cond, solves): the infimum, the condition number of [[R, I], [I, S]] there
    (large: the infimum is not attained by a controller of bounded gain), the solves.
    """
    if solver not in ("auto", "clarabel"):
        raise ParameterError("solver", solver, "'auto' or 'clarabel'")
    n = A.shape[0]
    k = k0 if math.isfinite(k0) and k0 > 1e-9 else 1.0
    solves = []
    if solver == "auto":
        t0 = time.perf_counter()
        got = _ipm_gamma(A, B1, B2, C1 / k, D11 / k, D12 / k, C2, D21)
        solves.append({"step": "elimination", "solver": "interior point (ridebands)",
                       "z_scale": k, "time_s": time.perf_counter() - t0, **got[1]})
        if got[0] is not None:
            g_s, R, S = got[0]
            cond = float(np.linalg.cond(np.block([[R, np.eye(n)], [np.eye(n), S]])))
            return g_s * k, cond, solves
    for it in range(3):  # the Clarabel formulation, re-scaled until γ is of order one
        R = cp.Variable((n, n), symmetric=True)
        S = cp.Variable((n, n), symmetric=True)
        gam = cp.Variable(nonneg=True)
        cons, XX = _lmis(A, B1, B2, C1 / k, D11 / k, D12 / k, C2, D21, R, S, gam)
        cons.append(XX >> 0)
        prob = cp.Problem(cp.Minimize(gam), cons)
        try:
            res = solve(prob, "H∞ elimination LMI", "check that the plant is stabilisable "
                        "and detectable")
        except DesignError:
            if it > 0 or k == 1.0:
                raise
            k = 1.0  # Clarabel can fail in the scaling of k0: once more in the plant's own
            continue
        solves.append({**res.to_dict(), "step": "elimination", "solver": "Clarabel",
                       "z_scale": k})
        g_s = float(gam.value)
        if not (math.isfinite(g_s) and g_s >= 0):
            raise DesignError(f"H∞ elimination LMI: γ = {g_s}")
        if g_s * k < 1e-9 or abs(math.log(g_s)) < math.log(2.0):
            break
        k *= g_s
    cond = float(np.linalg.cond(np.block([[R.value, np.eye(n)], [np.eye(n), S.value]])))
    return g_s * k, cond, solves


def regularised(A, B1, B2, C1, D11, D12, C2, D21, eps):
    """The plant with z_ε = [z; ε·x; ε·u] and w_ε = [w; ε·w_x; ε·v] (ẋ gains ε·w_x, y gains
    ε·v): D12 and D21 of full rank and no imaginary-axis zeros, its H∞ norm under any
    controller at least that of the original (outputs and inputs are only added)."""
    n, nu, ny = A.shape[0], B2.shape[1], C2.shape[0]
    nw = B1.shape[1]
    B1e = np.hstack([B1, eps * np.eye(n), np.zeros((n, ny))])
    C1e = np.vstack([C1, eps * np.eye(n), np.zeros((nu, n))])
    D11e = scipy.linalg.block_diag(D11, np.zeros((n + nu, n + ny)))
    assert B1e.shape[1] == nw + n + ny
    D12e = np.vstack([D12, np.zeros((n, nu)), eps * np.eye(nu)])
    D21e = np.hstack([D21, np.zeros((ny, n)), eps * np.eye(ny)])
    return A, B1e, B2, C1e, D11e, D12e, C2, D21e


def singular_route(m, conditioning, info, finish, g):
    """Singular problems (module docstring): the elimination LMIs' infimum γ_inf, then
    the Riccati route on the plant regularised by ε (z += ε·x, ε·u; w += ε on ẋ and on y),
    ε from 1e-2 down in the scaled units (where the plant's entries are of order one),
    each controller verified on the original plant; the first within 1 % of γ_inf, else the
    best, is returned and ε with the γ it costs reported."""
    first = riccati_hinf(*regularised(*m, 1e-2), conditioning=conditioning)
    # its certificate bounds γ_inf from above: the SDP's z scale
    g_inf, cond, solves = elimination_gamma(
        *m, k0=1.0 if isinstance(first, str) else first[4])
    info.solves.extend(solves)
    # the lower bound: γ_inf less twice the solver's accuracy (at least 1e-6)
    margin = max(1e-6, 2 * float(solves[-1].get("accuracy", 0.0)))
    best, errors, base = None, [], list(info.diagnostics)
    for eps in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
        info.diagnostics = list(base)
        got = first if eps == 1e-2 else riccati_hinf(*regularised(*m, eps),
                                                     conditioning=conditioning)
        if isinstance(got, str):
            errors.append(f"ε = {eps:g}: {got}")
            continue
        AK, BK, CK, DK, gk, lo, diag = got
        info.family, info.lower_bound = "elimination", g_inf * (1 - margin)
        try:
            out = finish(AK, BK, CK, DK, gk, {"epsilon": eps}, g)
        except DesignError as e:
            errors.append(f"ε = {eps:g}: {e}")
            continue
        if best is None or out[2] < best[0][2]:
            best = (out[:3], eps, copy.deepcopy(info.__dict__))
        if out[2] <= 1.01 * g_inf * g:
            break
    if best is None:
        raise DesignError("the elimination LMIs give γ_inf = "
                          f"{g_inf * g:.6g}, but no regularised controller passed the "
                          "verification (" + "; ".join(errors[:3]) + ")")
    out, eps, state = best
    info.__dict__.update(state)
    out = (*out, info)
    if out[2] < info.lower_bound:  # the SDP did not reach its infimum: no claim
        info.diagnostics = [d for d in info.diagnostics if not d.startswith("optimality:")]
        info.diagnostics.append(
            f"optimality: not claimed — the elimination SDP's estimate of the infimum, "
            f"{g_inf * g:.6g}, is above the verified γ {out[2]:.6g} (the solver did not "
            f"reach the infimum of this singular problem)")
        info.lower_bound = math.nan
        return out
    info.diagnostics.append(
        f"singular problem: the infimum γ_inf = {g_inf * g:.6g} (elimination LMIs); the "
        f"controller is the Riccati central controller of the plant regularised by ε = "
        f"{eps:g} (scaled units), verified on the original plant: γ = {out[2]:.6g}, "
        f"{100 * (out[2] / (g_inf * g) - 1):.3g} % above the infimum"
        + (f"; the infimum is not attained (the certificate at it has condition number "
           f"{cond:.2g})" if cond > 1e8 else ""))
    return out


def elimination_route(problem: Problem, conditioning, info, finish, g):
    """:func:`singular_route` on ``problem``'s plant in its initial scaling."""
    sp = problem.scaled(limits=())[0]
    return singular_route((sp.A, sp.B1, sp.B2, sp.C1, sp.D11, sp.D12, sp.C2, sp.D21),
                          conditioning, info, finish, g)
