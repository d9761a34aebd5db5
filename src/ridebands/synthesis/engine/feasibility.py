"""The feasibility probe of the engine (layer 6): when an LMI design is infeasible, which
limits block it.

Each limit is removed alone (its rows dropped from every vertex) and the same LMIs — the
classic family's bounded-real or H2 LMIs with the nominal design's form, or the dilated
family's generalized-KYP LMIs at the scalars σ, δ of the search (:mod:`.lmis`) — are solved
for feasibility only; then each family of limits sharing a name before its last "_"
(stroke_f and stroke_r: "stroke_*"). The limits whose removal makes the problem feasible are
named in the message; with no limit and no margin the message names the plant itself
(stabilisability, detectability, scaling).
"""

from __future__ import annotations

import cvxpy as cp

from ...errors import DesignError
from ..lmi import solve
from .lmis import Vars, classic_constraints, dilated_constraints, limit_slacks
from .problem import Parts

__all__: list[str] = []  # internal, used by the engine's algorithms


def classic_feasible(parts, limits, alpha, sf, kind, form="gamma2") -> bool:
    """Whether the classic LMIs (H∞ in ``form``, or H2) have a feasible point."""
    p0 = parts[0]
    v = Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, False)
    if kind == "hinf":  # the form of the nominal design whose failure is being explained
        obj = cp.Variable(nonneg=True)
        cons = classic_constraints(v, parts, limits, alpha, Zlim=limit_slacks(limits),
                                   hinf=obj, form=form)
    else:
        Z = cp.Variable((p0.C1.shape[0],) * 2, symmetric=True)
        cons = classic_constraints(v, parts, limits, alpha, Zobj=Z, Zlim=limit_slacks(limits))
        obj = cp.trace(Z)
    try:
        solve(cp.Problem(cp.Minimize(obj), cons), "feasibility", "")
        return True
    except DesignError:
        return False


def dilated_feasible(parts, band_w, limits, alpha, sf, sigma, delta) -> bool:
    """Whether the dilated LMIs at σ, δ have a feasible point."""
    p0 = parts[0]
    v = Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, True)
    g2 = cp.Variable(nonneg=True)
    cons = dilated_constraints(v, parts, band_w, limits, alpha, g2, sigma, delta)
    try:
        solve(cp.Problem(cp.Minimize(g2), cons), "feasibility", "")
        return True
    except DesignError:
        return False


def _without(parts, drop):
    """The scaled parts without the limited outputs ``drop`` (their rows removed)."""
    keep = [j for j in range(parts[0].Cl.shape[0]) if j not in drop]
    return [Parts(p.A, p.B1, p.B2, p.C1, p.D11, p.D12, p.Cl[keep], p.Dl1[keep], p.Dl2[keep],
                  p.C2, p.D21, p.D22) for p in parts]


def blocking_limits(feasible, limits, parts) -> list[str]:
    """The limits whose removal makes the problem feasible: each limit alone, then each
    family of limits sharing a name before its last "_" (stroke_f and stroke_r: "stroke_*");
    ``feasible(parts, limits)`` tests a problem. Empty when no such removal helps."""
    if not limits:
        return []

    def ok(drop):
        return feasible(_without(parts, drop),
                        tuple(x for j, x in enumerate(limits) if j not in drop))

    alone = [lim.output for i, lim in enumerate(limits) if ok({i})]
    if alone:
        return alone
    families: dict = {}
    for i, lim in enumerate(limits):
        families.setdefault(lim.output.rsplit("_", 1)[0], set()).add(i)
    return [f"{name}_*" for name, idx in families.items() if len(idx) > 1 and ok(idx)]


def relax_message(culprits, other: str, limits=(1,), alpha=1.0) -> str:
    """What to relax: the blocking limits, else ``other``; the plant with no limit and no
    margin."""
    if not limits and not alpha and "band" not in other:
        return ("no limit and no margin were asked for, so the plant itself: check that it "
                "is stabilisable by the controls, detectable from the measurements and "
                "scaled sensibly")
    if culprits:
        return ("relax the limit on " + " or on ".join(culprits) +
                " (each alone makes it infeasible)")
    return f"relax the limits (the tightest first), {other}"

