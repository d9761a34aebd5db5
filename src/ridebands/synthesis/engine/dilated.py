"""The dilated LMI algorithm of the engine (layer 6): finite-frequency (and entire-band) H∞,
state or output feedback, with energy-to-peak limits and a margin, one plant or vertex
plants with state feedback.

The generalized KYP lemma of Iwasaki & Hara (IEEE TAC 50, 2005) in the dilated form of
:func:`~.lmis.dilated_constraints`: a Finsler slack XX (for output feedback the change of
variables of Scherer, Gahinet & Chilali with a general S) multiplied by a fixed scalar σ in
the band's inequality and δ in the inequality of stability with margin and energy-to-peak,
each vertex keeping its own P̂, Q̂ (a parameter-dependent certificate). For fixed σ, δ the
problem is convex (minimise γ²); σ and δ are searched: the start grid (``search["sigmas"]``,
``search["deltas"]``, default (1, 3) and (1,)), then a pattern search by factors of 2 from the
best point while it improves γ by 0.1 %, within ``search["budget"]`` solves (default 8).
Every solve is fast (no KKT refinement); an inaccurate point is re-solved only when it would
be the best so far.
"""

from __future__ import annotations

import math

import cvxpy as cp

from ...errors import DesignError
from ..lmi import FAST_OPTIONS, solve
from .feasibility import blocking_limits, dilated_feasible, relax_message
from .lmis import Vars, dilated_constraints, project_dd, reconstruct
from .problem import Problem

__all__: list[str] = []  # internal, called by the engine's dispatcher


def dilated_hinf(problem: Problem, info):
    """The σ, δ search of the module docstring on ``problem`` (its band, or the entire band):
    the scaled controller (A_K, B_K, C_K, D_K), the best γ and the diagnostics."""
    band, ws, sf, limits = problem.band_hz, problem.ws, problem.sf, problem.limits
    parts = problem.scaled()
    band_w = None if band is None else (2 * math.pi * band[0] / ws, 2 * math.pi * band[1] / ws)
    alpha = problem.alpha / ws
    search = problem.options.search or {}
    p0 = parts[0]
    v = Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, True)
    sigma = cp.Parameter(pos=True, value=1.0)
    delta = cp.Parameter(pos=True, value=1.0)
    g2 = cp.Variable(nonneg=True)
    cons = dilated_constraints(v, parts, band_w, limits, alpha, g2, sigma, delta)
    prob = cp.Problem(cp.Minimize(g2), cons)
    sigmas = tuple(search.get("sigmas", (1.0, 3.0)))
    deltas = tuple(search.get("deltas", (1.0,)))
    budget = int(search.get("budget", 8))
    best = None
    tried = []

    def attempt(s, d):
        nonlocal best
        sigma.value, delta.value = s, d
        try:
            # an inaccurate point is re-solved only when it would be the best so far
            res = solve(prob, f"H∞ LMI (σ = {s:.3g}, δ = {d:.3g})", "relax the limits",
                        FAST_OPTIONS, resolve_if=lambda _: best is None or math.sqrt(
                            max(float(g2.value), 0.0)) < best[0])
        except DesignError as e:
            tried.append({"sigma": s, "delta": d, "status": "failed", "error": str(e)})
            return math.inf
        gval = math.sqrt(max(float(g2.value), 0.0))
        entry = {"sigma": s, "delta": d, "gamma": gval, **res.to_dict()}
        tried.append(entry)
        if best is None or gval < best[0]:
            project_dd(v, parts, limits)
            best = (gval, s, d, reconstruct(v.bind(p0), p0), entry)
        return gval

    for s in sigmas:
        for d in deltas:
            attempt(s, d)
    step = 2.0
    while best is not None and len(tried) < budget:
        g0, s0, d0 = best[0], best[1], best[2]
        moved = False
        for cand in ((s0 * step, d0), (s0 / step, d0), (s0, d0 * step), (s0, d0 / step)):
            if len(tried) >= budget:
                break
            if any(abs(math.log(cand[0] / r["sigma"])) < 1e-9 and
                   abs(math.log(cand[1] / r["delta"])) < 1e-9 for r in tried):
                continue
            if attempt(*cand) < g0 * (1 - 1e-3):
                moved = True
                break
        if not moved:
            break
    info.solves.extend(tried)
    if best is None:
        culprits = blocking_limits(lambda pp, lims: any(
            dilated_feasible(pp, band_w, lims, alpha, sf, s_, d_)
            for s_ in sigmas for d_ in deltas), limits, parts)
        raise DesignError(f"the LMIs are infeasible for every scalar tried ({len(tried)}): "
                          + relax_message(culprits, "the band or the margin"))
    best[4]["chosen"] = True
    AK, BK, CK, DK, diag = best[3]
    diag = {**diag, "sigma": best[1], "delta": best[2]}
    return AK, BK, CK, DK, best[0], diag

