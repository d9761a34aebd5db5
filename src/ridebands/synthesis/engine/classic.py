"""The classic LMI algorithm of the engine (layer 6): H∞ and H2, state or output feedback,
with limits and a margin, one plant or vertex plants with state feedback.

**H∞** (:func:`classic_hinf`): the bounded-real lemma in the classic family's form
(:func:`~.lmis.classic_constraints`, one Lyapunov matrix shared with the limits; the form
``"gamma2"``, −I and −γ²I, by default), minimising γ² — for output feedback in the change of
variables of Scherer, Gahinet & Chilali (IEEE TAC 42, 1997), exact for a single H∞
objective. **H2** (:func:`classic_h2`): the H2 LMIs with D_K = 0, minimising tr Z.

Each solve is followed by a re-scaling from its solution (the states so that the
certificate's diagonal is balanced, the objective by the γ found, :func:`~.lmis.rescale`),
until γ (the H2 norm) moves by less than the problem's ``settled`` (H∞; 2e-5 for H2) or six
solves are made; the scaling of the last solve is the one the controller uses. Output
feedback then takes the most interior certificate (XX ⪰ t·I maximised, X and Y capped) at
γ = (1 + conditioning)·γ_opt, which keeps S − Y·X away from singular and the reconstructed
controller well conditioned. An infeasible problem is explained by the feasibility probe
(:mod:`.feasibility`).
"""

from __future__ import annotations

import math

import cvxpy as cp
import numpy as np

from ...errors import DesignError
from ..lmi import solve
from .feasibility import blocking_limits, classic_feasible, relax_message
from .lmis import Vars, classic_constraints, limit_slacks, project_dd, reconstruct, rescale
from .problem import Problem

__all__: list[str] = []  # internal, called by the engine's dispatcher

RESCALES = 6  # at most this many solves while the scaling is refined
#: the H2 re-scaling has settled when tr Z·g² moves by less than this between two solves
H2_SETTLED = 2e-5


def classic_hinf(problem: Problem, info, conditioning: float):
    """Minimise γ² (γ in the symmetric form), re-scaling from each solution until γ settles
    (module docstring), then the most interior certificate at (1 + conditioning)·γ_opt for
    output feedback. Returns the scaled controller (A_K, B_K, C_K, D_K), the certificate,
    the diagnostics and the scaling of the last solve."""
    sf, limits = problem.sf, problem.limits
    alpha = problem.alpha / problem.ws
    form, settled = problem.options.hinf_form, problem.options.settled
    squared = form == "gamma2"
    sc = problem.scale
    previous = math.inf
    for it in range(RESCALES):
        sparts = problem.scaled(sc)
        p0 = sparts[0]
        v = Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, False)
        obj = cp.Variable(nonneg=True)  # γ² (or γ in the symmetric form)
        cons = classic_constraints(v, sparts, limits, alpha, Zlim=limit_slacks(limits),
                                   hinf=obj, form=form)
        prob = cp.Problem(cp.Minimize(obj), cons)
        try:
            res = solve(prob, "H∞ LMI", "no feasible point")
        except DesignError as e:
            culprits = blocking_limits(lambda pp, lims: classic_feasible(
                pp, lims, alpha, sf, "hinf", form), limits, sparts)
            raise DesignError(f"{e}; {relax_message(culprits, 'or the margin', limits, alpha)}"
                              ) from None
        g_s = math.sqrt(max(float(obj.value), 0.0)) if squared else float(obj.value)
        info.solves.append({**res.to_dict(), "step": "scaling", "iteration": it,
                            "gamma": g_s * sc.g})
        if (math.isfinite(previous) and abs(g_s * sc.g - previous) <= settled * previous) \
                or it == RESCALES - 1:
            break  # the scaling of this last solve is the one the controller uses
        previous = g_s * sc.g
        sc = rescale(sc, v, g_s)
    cert = g_s
    if not sf and conditioning > 0:
        # the most interior certificate at γ = (1 + c)·γ_opt, with X and Y capped: keeps
        # S − Y·X away from singular, hence a well-conditioned controller
        R = 10.0 * max(1.0, float(np.linalg.eigvalsh(v.X.value).max()),
                       float(np.linalg.eigvalsh(v.Y.value).max()))
        t = cp.Variable()
        XX = v.XX()
        n = v.n
        cons2 = list(cons) + [obj == ((1 + conditioning) * g_s) ** (2 if squared else 1),
                              XX >> t * np.eye(2 * n), v.X << R * np.eye(n),
                              v.Y << R * np.eye(n)]
        try:
            res2 = solve(cp.Problem(cp.Maximize(t), cons2), "H∞ LMI (conditioning)",
                         "relax the limits")
            info.solves.append({**res2.to_dict(), "step": "conditioning", "chosen": True})
            cert = (1 + conditioning) * g_s
        except DesignError as e:
            info.diagnostics.append(f"conditioning re-solve failed ({e}); the optimal "
                                    "certificate is used")
            solve(prob, "H∞ LMI", "relax the limits or the margin")
            info.solves[-1]["chosen"] = True
    else:
        info.solves[-1]["chosen"] = True
    project_dd(v, sparts, limits)
    AK, BK, CK, DK, diag = reconstruct(v.bind(p0), p0)
    return AK, BK, CK, DK, cert, diag, sc


def classic_h2(problem: Problem, info, conditioning: float):
    """Minimise tr Z, re-scaling from each solution until it settles, then the most interior
    certificate with tr Z <= (1 + conditioning)²·optimum for output feedback. Returns the
    scaled controller, the certificate (the scaled H2 norm²·g²), the diagnostics and the
    scaling of the last solve."""
    sf, limits, parts = problem.sf, problem.limits, problem.parts
    alpha, ws = problem.alpha, problem.ws
    sc = problem.scale
    previous = math.inf
    for it in range(RESCALES):  # re-scale from each solution until the optimum settles
        sparts = problem.scaled(sc)
        v = Vars(parts[0].A.shape[0], parts[0].B2.shape[1], parts[0].C2.shape[0], sf,
                 False)
        nzo = parts[0].C1.shape[0]
        Z = cp.Variable((nzo, nzo), symmetric=True)
        cons = classic_constraints(v, sparts, limits, alpha / ws, Zobj=Z,
                                   Zlim=limit_slacks(limits))
        prob = cp.Problem(cp.Minimize(cp.trace(Z)), cons)
        try:
            res = solve(prob, "H2 LMI", "no feasible point")
        except DesignError as e:
            culprits = blocking_limits(lambda pp, lims: classic_feasible(
                pp, lims, alpha / ws, sf, "h2"), limits, sparts)
            msg = relax_message(culprits, "or the margin", limits, alpha)
            raise DesignError(f"{e}; {msg}") from None
        tr = max(float(prob.value), 1e-300)
        info.solves.append({**res.to_dict(), "step": "scaling", "iteration": it})
        value = tr * sc.g**2
        if (math.isfinite(previous) and abs(value - previous) <= H2_SETTLED * previous) \
                or it == RESCALES - 1:
            break  # the scaling of this last solve is the one the controller uses
        previous = value
        sc = rescale(sc, v, math.sqrt(tr))
    cert2 = tr * sc.g**2
    if not sf and conditioning > 0:
        # the most interior certificate with tr Z <= (1 + c)²·optimum: the H2 optimum of
        # output feedback also sits where S − Y·X is singular
        R = 10.0 * max(1.0, float(np.linalg.eigvalsh(v.X.value).max()),
                       float(np.linalg.eigvalsh(v.Y.value).max()))
        t = cp.Variable()
        n = v.n
        cons2 = list(cons) + [cp.trace(Z) <= (1 + conditioning) ** 2 * tr,
                              v.XX() >> t * np.eye(2 * n), v.X << R * np.eye(n),
                              v.Y << R * np.eye(n)]
        try:
            res2 = solve(cp.Problem(cp.Maximize(t), cons2), "H2 LMI (conditioning)",
                         "relax the limits")
            info.solves.append({**res2.to_dict(), "step": "conditioning"})
            cert2 = (1 + conditioning) ** 2 * tr * sc.g**2
        except DesignError as e:
            info.diagnostics.append(f"conditioning re-solve failed ({e})")
            solve(prob, "H2 LMI", "relax the limits")
    info.solves[-1]["chosen"] = True
    if not sf:
        v.Dh.value = np.zeros(v.Dh.shape)
    AK, BK, CK, DK, diag = reconstruct(v.bind(sparts[0]), sparts[0])
    return AK, BK, CK, DK, cert2, diag, sc
