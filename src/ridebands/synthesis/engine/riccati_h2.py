"""The Riccati H2 algorithm of the engine (layer 6): the LQR (state feedback) or the LQG
(output feedback, two Riccati equations) of one plant, with H2 limits by Lagrange multipliers
and the margin by shifted equations; and the H2 feedthrough test.

The control and filter algebraic Riccati equations of the H2 (LQG) problem (Doyle, Glover,
Khargonekar & Francis, IEEE TAC 34, 1989; Zhou, Doyle & Glover 1996, ch. 14), solved by
``scipy.linalg.solve_continuous_are``; the limits by the Lagrangian dual (below, in
:func:`riccati_h2`); a margin α by the same equations on A + α·I. Every result is verified
on the closed loop (:func:`~.closed_loop.verify`); where this algorithm does not apply the
dispatcher solves the LMIs (:mod:`.classic`).
"""

from __future__ import annotations

import math
import time
import warnings

import numpy as np
import scipy.linalg

from ...errors import DesignError
from .closed_loop import controller_system, verify
from .problem import Parts, Problem, SynthesisInfo

__all__: list[str] = []  # internal, called by the engine's dispatcher


def h2_feedthrough(p: Parts, obj, names) -> None:
    """An H2 objective with D11 ≠ 0: infinite for every controller unless some D_K cancels
    it (D11 + D12·D_K·D21 = 0); the outputs that no D_K can clear are named."""
    if not np.any(p.D11):
        return
    M = np.kron(p.D21.T, p.D12)  # vec(D12·D_K·D21) = (D21ᵀ ⊗ D12)·vec(D_K)
    b = -p.D11.ravel(order="F")
    x = np.linalg.lstsq(M, b, rcond=None)[0] if M.size else np.zeros(0)
    r = (M @ x - b if M.size else -b).reshape(p.D11.shape, order="F")
    scale = max(float(np.abs(p.D11).max()), 1e-300)
    bad = [obj[i] for i in range(r.shape[0]) if np.abs(r[i]).max() > 1e-9 * scale]
    if bad:
        raise DesignError("the H2 norm is infinite for every controller: the feedthrough D11 "
                          "from the disturbances to " + ", ".join(bad) + " cannot be "
                          "cancelled by any controller feedthrough D_K (D11 + D12·D_K·D21 = "
                          "0 has no solution); weight those outputs by a strictly proper "
                          "filter or remove the direct path")
    raise DesignError("the H2 objective has a feedthrough D11 from the disturbances to "
                      + ", ".join(obj[i] for i in range(p.D11.shape[0])
                                  if np.any(p.D11[i])) + ": only a controller with the "
                      "feedthrough D_K that cancels it has a finite H2 norm, and h2syn's "
                      "controllers are strictly proper; remove the direct path")


def _care(a, b, q, r, s=None):
    """``scipy.linalg.solve_continuous_are``, again without its balancing where the balanced
    pencil's Schur reordering fails ("too far from generalized Schur form": a compact car's
    α-shifted LQR with a 60 rad/s actuator did, and the LMIs then took 270 s for what this
    solves in milliseconds); the controller is verified on its closed loop either way."""
    try:
        return scipy.linalg.solve_continuous_are(a, b, q, r, s=s)
    except (ValueError, np.linalg.LinAlgError, scipy.linalg.LinAlgError):
        return scipy.linalg.solve_continuous_are(a, b, q, r, s=s, balanced=False)


#: relative tolerance of the H2 limits on ‖T_l‖² at the multipliers' optimum (5e-7 on the
#: norm; the closed-loop verification accepts 1e-4): the dual's solution meets its active
#: limits only to the accuracy of the L-BFGS-B search
_FEAS = 1e-6


def _feasible_multipliers(solve_lam, lam, n2, bounds2, scale, iters=12):
    """Newton's method on the active limits: the λ at which every active ‖T_li‖² equals its
    bound less a hair (the dual optimum's gradient is zero there), from the dual search's λ.
    The dual's Hessian ∂‖T_l‖²/∂λ is taken by finite differences (one Riccati evaluation per
    active limit); steps are halved until the worst violation shrinks, so that coupled limits
    do not drive each other up (a one-limit-at-a-time rule blew the multipliers up ×14 and
    ended 40 % above the optimum on a compact car). Returns (λ, solve_lam(λ), evaluations), or
    (None, None, evaluations) when no feasible λ was found."""
    target = bounds2 * (1 - 0.5 * _FEAS)
    res, evals = None, 0
    viol = float(np.max(n2 / bounds2 - 1))
    for _ in range(iters):
        active = np.flatnonzero((lam > 0) | (n2 > bounds2))
        r = n2[active] - target[active]
        Jac = np.empty((active.size, active.size))
        for j, i in enumerate(active):
            h = 1e-4 * max(lam[i], 1e-3 * scale[i])
            lp = lam.copy()
            lp[i] += h
            Jac[:, j] = (solve_lam(lp)[2][active] - n2[active]) / h
            evals += 1
        step = np.zeros_like(lam)
        step[active] = np.linalg.lstsq(Jac, -r, rcond=None)[0]
        t = 1.0
        for _ in range(20):  # backtracking: λ >= 0 and a smaller worst violation
            trial = np.maximum(lam + t * step, 0.0)
            try:
                cand = solve_lam(trial)
            except (np.linalg.LinAlgError, ValueError):
                cand = None
            evals += 1
            if cand is not None and float(np.max(cand[2] / bounds2 - 1)) < viol:
                break
            t /= 2
        else:
            return None, None, evals
        lam, res = trial, cand
        n2 = res[2]
        viol = float(np.max(n2 / bounds2 - 1))
        if viol <= _FEAS:
            return lam, res, evals
    return None, None, evals


def riccati_h2(problem: Problem, t0: float):
    """The H2 optimum from Riccati equations — LQR for state feedback, LQG (two equations)
    for output feedback — with the H2 limits by their Lagrange multipliers.

    Over all stabilising controllers (Youla), each H2 norm² is a convex quadratic of the
    parameter, so the limited problem min ‖T_z‖² s.t. ‖T_li‖² <= b_i² has no duality gap
    (Slater), and for fixed multipliers λ the Lagrangian ‖T_z‖² + Σ λ_i·‖T_li‖² is minimised
    by the LQG of the plant with the rows √λ_i·l_i appended to z. The dual
    g(λ) = J_LQG(λ) − Σ λ_i·b_i² is concave with gradient ‖T_li‖² − b_i²: it is maximised by
    L-BFGS-B over λ >= 0 (the Kalman gain does not depend on λ: one filter Riccati equation,
    one control equation per evaluation). The active limits are then met by Newton's method on
    the multipliers (to 1e-6 in ‖T_l‖²) and the objective is within 1e-3 of the dual bound,
    both reported; this is the optimum the multi-objective LMIs approach from above (they
    share one Lyapunov matrix between the objective and the limits, which is conservative).
    None where the plant is outside the Riccati assumptions, a limit is energy-to-peak, or the
    margin is not met (the LMIs decide), with the reason as a string."""
    import scipy.optimize

    p = problem.parts[0]
    nmeas, ncon, limits, alpha = problem.nmeas, problem.ncon, problem.limits, problem.alpha
    names, name, sf = problem.names, problem.options.name, problem.sf

    if np.any(p.D11) or (not sf and np.any(p.D22)):
        return "the plant has D11 or D22"
    if any(lim.kind != "h2" for lim in limits) or (limits and np.any(p.Dl1)):
        return "an energy-to-peak limit (or a limited output with feedthrough)"
    R = p.D12.T @ p.D12
    if np.linalg.matrix_rank(R) < R.shape[0]:
        return "D12 has no full column rank"
    bounds2 = np.array([lim.bound**2 for lim in limits])
    def attempt(shift):
        """The multiplier search with both Riccati equations on A + shift·I (shift > 0:
        every closed-loop eigenvalue left of −shift)."""
        As = p.A + shift * np.eye(p.A.shape[0])
        try:
            if sf:
                L = None
            else:
                # the measurements in units of their noise (a filter Riccati equation with
                # noise intensities of 1e-11 beside road terms of 1 is beyond the Schur
                # reordering; the gain is the same in any units of y)
                Sy = 1.0 / np.sqrt(np.clip(np.diag(p.D21 @ p.D21.T), 1e-300, None))
                C2s, D21s = Sy[:, None] * p.C2, Sy[:, None] * p.D21
                Rt = D21s @ D21s.T
                Y = _care(As.T, C2s.T, p.B1 @ p.B1.T, Rt,
                                                      s=p.B1 @ D21s.T)
                L = (-(Y @ C2s.T + p.B1 @ D21s.T) @ np.linalg.inv(Rt)) * Sy[None, :]

            def solve_lam(lam):
                C1 = np.vstack([p.C1] + [math.sqrt(li) * p.Cl[i:i + 1]
                                         for i, li in enumerate(lam) if li > 0])
                D12 = np.vstack([p.D12] + [math.sqrt(li) * p.Dl2[i:i + 1]
                                           for i, li in enumerate(lam) if li > 0])
                # z in units of its largest entry: the gain does not depend on z's units,
                # and the Riccati solver's tolerances are absolute (outputs × 1e-8 gave a
                # gain 1 % off the optimum)
                sz = max(float(np.abs(C1).max(initial=0.0)), float(np.abs(D12).max()), 1e-300)
                C1, D12 = C1 / sz, D12 / sz
                Rl = D12.T @ D12
                X = _care(As, p.B2, C1.T @ C1, Rl, s=C1.T @ D12)
                F = -np.linalg.solve(Rl, p.B2.T @ X + D12.T @ C1)
                if sf:
                    Acl, Bcl = p.A + p.B2 @ F, p.B1
                    Cz, Cl = p.C1 + p.D12 @ F, p.Cl + p.Dl2 @ F
                else:
                    n = p.A.shape[0]
                    Acl = np.block([[p.A, p.B2 @ F], [-L @ p.C2, p.A + p.B2 @ F + L @ p.C2]])
                    Bcl = np.vstack([p.B1, -L @ p.D21])
                    Cz = np.hstack([p.C1, p.D12 @ F])
                    Cl = np.hstack([p.Cl, p.Dl2 @ F]) if limits else np.zeros((0, 2 * n))
                ev = np.linalg.eigvals(Acl)
                if ev.real.max() >= -1e-9 * max(float(np.abs(ev).max()), 1.0):
                    raise np.linalg.LinAlgError("the loop is unstable or marginal")
                with warnings.catch_warnings():
                    warnings.simplefilter("error", RuntimeWarning)
                    try:
                        G = scipy.linalg.solve_continuous_lyapunov(Acl, -Bcl @ Bcl.T)
                    except RuntimeWarning as w:
                        raise np.linalg.LinAlgError(str(w)) from None
                G = 0.5 * (G + G.T)
                J = float(np.trace(Cz @ G @ Cz.T))
                n2 = np.einsum("ij,jk,ik->i", Cl, G, Cl) if limits else np.zeros(0)
                return F, J, n2, Acl

            F, J, n2, Acl = solve_lam(np.zeros(len(limits)))
            lam, gap, evals = np.zeros(len(limits)), 0.0, 1
            if limits and np.any(n2 > bounds2):
                J0 = J
                scale = J0 / bounds2  # λ in units of the objective per bound²
                cache = {}

                def neg_dual(mu):
                    key = tuple(np.round(mu, 15))
                    if key not in cache:
                        try:
                            _, Jm, nm, _ = solve_lam(mu * scale)
                        except (np.linalg.LinAlgError, ValueError):
                            # a multiplier so large that the loop is marginal: far beyond
                            # the dual optimum, so a value the line search backs off from
                            return 1e12, np.zeros_like(mu)
                        cache[key] = (Jm, nm)
                    Jm, nm = cache[key]
                    Jaug = Jm + float(np.dot(mu * scale, nm))
                    g = (Jaug - float(np.dot(mu * scale, bounds2))) / J0
                    grad = (nm - bounds2) * scale / J0
                    return -g, -grad

                res = scipy.optimize.minimize(neg_dual, np.where(n2 > bounds2, 1.0, 0.0),
                                              jac=True, method="L-BFGS-B",
                                              bounds=[(0.0, None)] * len(limits),
                                              options={"ftol": 1e-12, "gtol": 1e-10,
                                                       "maxiter": 200})
                lam = res.x * scale
                evals = len(cache) + 1
                F, J, n2, Acl = solve_lam(lam)
                evals += 1
                if np.any(n2 > bounds2 * (1 + _FEAS)):
                    lam, got, k = _feasible_multipliers(solve_lam, lam, n2, bounds2, scale)
                    evals += k
                    if lam is None:
                        return "the multipliers did not reach a feasible controller"
                    F, J, n2, Acl = got
                dual = J + float(np.dot(lam, n2 - bounds2))
                gap = (J - dual) / J
                if gap > 1e-3:
                    return f"the multipliers' dual gap {gap:.1e} > 1e-3"
        except (DesignError, ValueError, np.linalg.LinAlgError, scipy.linalg.LinAlgError) as e:
            return f"a Riccati equation failed ({e})"
        return F, J, n2, Acl, L, lam, gap, evals

    res = attempt(0.0)
    if isinstance(res, str):
        return res
    shifted = None
    if np.linalg.eigvals(res[3]).real.max() > -alpha:
        # the α-shifted Riccati equations place every pole left of −α; the unshifted
        # optimum (which misses the margin) bounds the cost from below
        J_free = res[1]
        shift = alpha * (1 + 1e-3)
        res = attempt(shift)
        if isinstance(res, str):
            return res
        if np.linalg.eigvals(res[3]).real.max() > -alpha:
            return "the margin is not met by the shifted Riccati equations"
        if res[1] > J_free * (1 + 1e-2):
            return (f"the margin costs {100 * (res[1] / J_free - 1):.1f} % of the H2 "
                    "objective by the shifted Riccati equations (> 1 %)")
        shifted = (shift, math.sqrt(res[1] / J_free) - 1)
    F, J, n2, Acl, L, lam, gap, evals = res
    norm = math.sqrt(max(J, 0.0))
    if sf:
        K = controller_system(None, None, None, F, names, True, name)
    else:
        K = controller_system(p.A + p.B2 @ F + L @ p.C2, -L, F, np.zeros((ncon, nmeas)),
                              names, False, name)
    info = SynthesisInfo("h2", norm, math.nan, None, sf, "riccati", vertices=1)
    info.solves.append({"step": "riccati", "solver": "scipy.linalg.solve_continuous_are",
                        "status": "solved", "time_s": time.perf_counter() - t0,
                        "chosen": True, "evaluations": evals})
    try:
        cls, verified = verify(problem, K, norm, info)
    except DesignError as e:
        return f"the verification refused it ({e})"
    kind = "LQR" if sf else "LQG (two Riccati equations)"
    if np.any(lam > 0):
        active = ", ".join(lim.output for lim, li in zip(limits, lam, strict=True) if li > 0)
        info.diagnostics.append(f"{kind} with Lagrange multipliers on the active H2 limits "
                                f"({active}): dual gap {gap:.1e}, {evals} Riccati "
                                "evaluations, no LMI needed")
        info.multipliers = {lim.output: float(li) for lim, li in zip(limits, lam, strict=True)}
    else:
        info.diagnostics.append(f"{kind}: the H2 optimum, every limit and the margin met, so "
                                "no LMI was needed")
    if shifted is not None:
        info.diagnostics.append(f"the margin by Riccati equations on A + {shifted[0]:.4g}·I: "
                                f"the norm is at most {100 * shifted[1]:.2g} % above the "
                                "optimum without the margin (a lower bound of the optimum "
                                "with it)")
    info.time_s = time.perf_counter() - t0
    return K, cls[0], verified, info

