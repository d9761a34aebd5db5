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
"""

from __future__ import annotations

import copy
import math

import cvxpy as cp
import numpy as np
import scipy.linalg

from ...errors import DesignError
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


def elimination_gamma(A, B1, B2, C1, D11, D12, C2, D21):
    """The infimum γ of the elimination LMIs (module docstring), D22 = 0, scaled data.

    Returns
    -------
    (gamma_inf, cond, solves): the infimum, the condition number of [[R, I], [I, S]] there
    (large: the infimum is not attained by a controller of bounded gain), the solves.
    """
    n = A.shape[0]
    solves = []
    k = 1.0  # z is divided by k: γ of order one, the scaling the LMIs are conditioned for
    for _ in range(3):
        R = cp.Variable((n, n), symmetric=True)
        S = cp.Variable((n, n), symmetric=True)
        gam = cp.Variable(nonneg=True)
        cons, XX = _lmis(A, B1, B2, C1 / k, D11 / k, D12 / k, C2, D21, R, S, gam)
        cons.append(XX >> 0)
        prob = cp.Problem(cp.Minimize(gam), cons)
        res = solve(prob, "H∞ elimination LMI", "check that the plant is stabilisable and "
                    "detectable")
        solves.append({**res.to_dict(), "step": "elimination", "z_scale": k})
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
    g_inf, cond, solves = elimination_gamma(*m)
    info.solves.extend(solves)
    best, errors, base = None, [], list(info.diagnostics)
    for eps in (1e-2, 1e-3, 1e-4, 1e-5, 1e-6):
        info.diagnostics = list(base)
        got = riccati_hinf(*regularised(*m, eps), conditioning=conditioning)
        if isinstance(got, str):
            errors.append(f"ε = {eps:g}: {got}")
            continue
        AK, BK, CK, DK, gk, lo, diag = got
        info.family, info.lower_bound = "elimination", g_inf * (1 - 1e-6)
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
