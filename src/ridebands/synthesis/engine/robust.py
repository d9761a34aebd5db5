"""The robust algorithms of the engine (layer 6): vertex plants P_1 … P_N (same signals).

**State feedback** shares W and Y over every vertex (a common quadratic certificate; in the
dilated family each vertex keeps its own P̂, Q̂ — a parameter-dependent certificate): one
convex problem, valid on the whole polytope; it is solved by the classic or dilated
algorithm with every vertex's LMIs (:mod:`.classic`, :mod:`.dilated`).

**Output feedback** (:func:`robust_of_design`) alternates two convex steps (a V–K
iteration): with the Lyapunov matrix fixed, the controller matrices
(A_K, B_K, C_K, D_K) enter every vertex's analysis LMI affinely; with the controller fixed, the
common Lyapunov matrix and γ (or tr Z) are an analysis LMI (the bounded-real lemma
``[[PA + AᵀP + 2αP, PB, Cᵀ], [*, −γI, Dᵀ], [*, *, −γI]] ≺ 0`` in the symmetric form, the H2
and energy-to-peak LMIs with the same P), solved in balanced closed-loop coordinates. It starts
from the classic design on the vertex mean (symmetric form, a tenth of the slowest mode as
extra margin, the most interior certificate 5 % above its optimum) and stops when the
certificate improves by less than 0.01 %. What it guarantees: the returned controller has
one quadratic Lyapunov certificate for every vertex, so γ and the limits hold on the whole
polytope; the iteration is local.
"""

from __future__ import annotations

import cvxpy as cp
import numpy as np

from ...errors import DesignError
from ..lmi import solve
from .lmis import EPS, Vars, classic_constraints, limit_slacks, mat, reconstruct
from .problem import Parts, Problem, balance

__all__: list[str] = []  # internal, called by the engine's dispatcher


def robust_of(problem: Problem, info, iterations: int = 6):
    """The V–K iteration on ``problem``'s vertices in the initial scaling: the scaled
    controller (A_K, B_K, C_K, D_K), the certificate and the diagnostics."""
    return robust_of_design(problem.scaled(), problem.limits, problem.alpha / problem.ws, info,
                            problem.kind, iterations)


def robust_of_design(parts, limits, alpha, info, kind, iterations: int = 6):
    """Output feedback robust over vertices (module docstring). Scaled units throughout."""
    p0 = parts[0]
    # a nominal start: the design on the vertex mean, with a small extra stability margin
    # (a tenth of the slowest plant mode) so that no closed-loop mode sits next to the
    # imaginary axis, where one certificate for every vertex cannot exist
    mean = Parts(*[np.mean([getattr(p, f) for p in parts], axis=0)
                   for f in Parts.__annotations__])
    lam = np.abs(np.linalg.eigvals(mean.A))
    alpha0 = alpha + 0.1 * float(lam[lam > 0].min(initial=1.0))
    v = Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], False, False)
    if kind == "hinf":
        gam = cp.Variable(nonneg=True)
        # the symmetric form: with the −I, −γ²I form here the two-vertex quarter car failed
        cons = classic_constraints(v, [mean], limits, alpha0, hinf=gam, form="symmetric",
                                   Zlim=limit_slacks(limits))
        objective = gam
    else:
        nzo = p0.C1.shape[0]
        Zo = cp.Variable((nzo, nzo), symmetric=True)
        cons = classic_constraints(v, [mean], limits, alpha0, Zobj=Zo,
                                   Zlim=limit_slacks(limits))
        objective = cp.trace(Zo)
    res = solve(cp.Problem(cp.Minimize(objective), cons), "robust start (vertex mean)",
                "relax the limits")
    info.solves.append({**res.to_dict(), "step": "start"})
    # an interior certificate 5 % above the optimum: a well-conditioned start
    best0 = float(objective.value)
    t = cp.Variable()
    n = v.n
    R = 10.0 * max(1.0, float(np.linalg.eigvalsh(v.X.value).max()),
                   float(np.linalg.eigvalsh(v.Y.value).max()))
    res = solve(cp.Problem(cp.Maximize(t), cons + [objective <= 1.05 * best0,
                                                   v.XX() >> t * np.eye(2 * n),
                                                   v.X << R * np.eye(n), v.Y << R * np.eye(n)]),
                "robust start (conditioning)", "relax the limits")
    info.solves.append({**res.to_dict(), "step": "start"})
    if kind == "h2":
        v.Dh.value = np.zeros(v.Dh.shape)
    ctrl = reconstruct(v.bind(mean), mean)[:4]
    best = None
    for it in range(iterations):
        # analysis: common P for every vertex with the controller fixed
        try:
            P_cl, cert = _robust_analysis(parts, ctrl, limits, alpha, kind, info, it)
        except DesignError as e:
            if best is None:
                raise DesignError(f"robust output feedback: the nominal controller does not "
                                  f"hold every vertex with one certificate ({e}); narrow "
                                  "the vertices or relax the limits") from None
            break
        if best is None or cert < best[1] * (1 - 1e-4):
            best = (ctrl, cert, len(info.solves) - 1)
        else:
            break
        # synthesis: controller matrices with the Lyapunov matrix fixed
        try:
            ctrl = _robust_controller_step(parts, P_cl, limits, alpha, kind, info, it)
        except DesignError:
            break
    ctrl, cert, chosen = best
    info.solves[chosen]["chosen"] = True
    AK, BK, CK, DK = ctrl
    return AK, BK, CK, DK, cert, {"iterations": sum(1 for s in info.solves
                                                     if s.get("step") == "analysis")}


def _cl_matrices(p: Parts, ctrl):
    AK, BK, CK, DK = ctrl
    A = np.block([[p.A + p.B2 @ DK @ p.C2, p.B2 @ CK], [BK @ p.C2, AK]])
    B = np.vstack([p.B1 + p.B2 @ DK @ p.D21, BK @ p.D21])
    C1 = np.hstack([p.C1 + p.D12 @ DK @ p.C2, p.D12 @ CK])
    D1 = p.D11 + p.D12 @ DK @ p.D21
    Cl = np.hstack([p.Cl + p.Dl2 @ DK @ p.C2, p.Dl2 @ CK])
    Dl = p.Dl1 + p.Dl2 @ DK @ p.D21
    return A, B, C1, D1, Cl, Dl


def _robust_lmis(P, Acl, Bcl, C1, D1, Cl, Dl, limits, alpha, kind, gam, Zo):
    """Analysis LMIs of one vertex in the primal form with Lyapunov matrix P (a variable or a
    constant) and the closed loop (constants, or expressions affine in the controller)."""
    N = Acl.shape[0]
    nw, nz = Bcl.shape[1], C1.shape[0]
    cons = []
    PA = P @ Acl
    PB = P @ Bcl
    if kind == "hinf":
        M = cp.bmat([[PA + PA.T + 2 * alpha * P, PB, C1.T], [PB.T, -gam * np.eye(nw), D1.T],
                     [C1, D1, -gam * np.eye(nz)]])
        cons.append(M << -EPS * np.eye(N + nw + nz))
    if kind == "h2" or limits:
        L = cp.bmat([[PA + PA.T + 2 * alpha * P, PB], [PB.T, -np.eye(nw)]])
        cons.append(L << -EPS * np.eye(N + nw))
    if kind == "h2":
        cons.append(cp.bmat([[P, C1.T], [C1, Zo]]) >> 0)
        if isinstance(D1, cp.Expression):
            cons.append(D1 == 0)
    for i, _lim in enumerate(limits):
        ci = Cl[i:i + 1]
        cons.append(cp.bmat([[P, ci.T], [ci, np.ones((1, 1))]]) >> 0)
        if isinstance(Dl, cp.Expression):
            cons.append(Dl[i:i + 1] == 0)
    return cons


def _robust_analysis(parts, ctrl, limits, alpha, kind, info, it):
    """Common certificate of a fixed controller at every vertex, computed in balanced
    closed-loop coordinates (x = T·x_b; the controller's states can span decades) and
    returned in the original ones, P = T⁻ᵀ·P_b·T⁻¹."""
    N = parts[0].A.shape[0] * 2
    mats = [_cl_matrices(p, ctrl) for p in parts]
    A0, B0, C0 = mats[0][0], mats[0][1], np.vstack([mats[0][2], mats[0][4]])
    T = balance(A0, B0, C0)
    Ti = 1.0 / T
    P = cp.Variable((N, N), symmetric=True)
    gam = cp.Variable(nonneg=True) if kind == "hinf" else None
    nzo = parts[0].C1.shape[0]
    Zo = cp.Variable((nzo, nzo), symmetric=True) if kind == "h2" else None
    cons = [P >> EPS * np.eye(N)]
    for A, B, C1, D1, Cl, Dl in mats:
        if kind == "h2" and np.any(np.abs(D1) > 1e-9):
            raise DesignError("H2 objective with feedthrough")
        cons += _robust_lmis(P, A * T[None, :] * Ti[:, None], B * Ti[:, None], C1 * T[None, :],
                             D1, Cl * T[None, :], Dl, limits, alpha, kind, gam, Zo)
    obj = gam if kind == "hinf" else cp.trace(Zo)
    res = solve(cp.Problem(cp.Minimize(obj), cons), "robust analysis (common certificate)",
                "narrow the vertices")
    info.solves.append({**res.to_dict(), "step": "analysis", "iteration": it})
    Pb = P.value
    return Pb * Ti[:, None] * Ti[None, :], float(obj.value)


def _robust_controller_step(parts, P_cl, limits, alpha, kind, info, it):
    n = parts[0].A.shape[0]
    nu, ny = parts[0].B2.shape[1], parts[0].C2.shape[0]
    AK = cp.Variable((n, n))
    BK = cp.Variable((n, ny))
    CK = cp.Variable((nu, n))
    DK = cp.Variable((nu, ny))
    gam = cp.Variable(nonneg=True) if kind == "hinf" else None
    nzo = parts[0].C1.shape[0]
    Zo = cp.Variable((nzo, nzo), symmetric=True) if kind == "h2" else None
    P = 0.5 * (P_cl + P_cl.T)
    cons = []
    for p in parts:
        A = cp.bmat([[p.A + p.B2 @ DK @ p.C2, p.B2 @ CK], [BK @ p.C2, AK]])
        B = cp.vstack([p.B1 + p.B2 @ DK @ p.D21, BK @ p.D21])
        C1 = cp.hstack([p.C1 + p.D12 @ DK @ p.C2, p.D12 @ CK])
        D1 = p.D11 + p.D12 @ DK @ p.D21
        Cl = cp.hstack([p.Cl + p.Dl2 @ DK @ p.C2, p.Dl2 @ CK]) if limits else p.Cl
        Dl = p.Dl1 + p.Dl2 @ DK @ p.D21 if limits else p.Dl1
        cons += _robust_lmis(P, A, B, C1, mat(D1), Cl, Dl, limits, alpha, kind, gam, Zo)
    obj = gam if kind == "hinf" else cp.trace(Zo)
    res = solve(cp.Problem(cp.Minimize(obj), cons), "robust controller step",
                "narrow the vertices")
    info.solves.append({**res.to_dict(), "step": "controller", "iteration": it})
    return AK.value, BK.value, CK.value, DK.value

