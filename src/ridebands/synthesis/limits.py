"""The limit of performance of a generalized plant (layer 6; docs/control.md, "Limits of
performance"): the best any stabilising LTI controller can do on an H2 or (band) H∞
objective under the engine's hard limits, bracketed by an upper bound that a real, verified
controller achieves and a lower bound that holds for every stabilising controller.

The Youla parametrization and its Ritz approximation (the upper bound) are in
:mod:`~ridebands.synthesis.ritz`, the lower bounds in :mod:`~ridebands.synthesis.limit_bounds`;
this module runs them: :func:`performance_limit` raises the basis' order until the verified
value settles, reduces the controller, brackets it from below and reports
:class:`PerformanceLimit`.

Examples
--------
>>> import ridebands as rb
>>> from ridebands.synthesis import suspension_plant, performance_limit
>>> P = suspension_plant(rb.QuarterCar())
>>> lim = performance_limit(P, 0, 1, objective="hinf", outputs=["z_s_ddot"], orders=(1, 2))
>>> round(lim.limit_lower, 4), bool(lim.limit_upper < 1.01 * lim.limit_lower)
(3.4894, True)
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field

import control
import cvxpy as cp
import numpy as np

from ..checks import check_band, check_int, check_positive, check_real
from ..errors import DesignError, ParameterError, ParameterTypeError
from .limit_bounds import _axis_zeros, _lower_band_dual, _lower_h2, _lower_hinf
from .lmi import solve
from .norms import max_real_eig
from .ritz import (
    _affine,
    _basis_values,
    _central_q,
    _central_values,
    _controller,
    _default_poles,
    _form,
    _h2_central,
    _plant_for_loop,
    _quadrature,
    _soc_form,
    _split,
    _verify,
    laguerre_basis,
)

__all__ = ["PerformanceLimit", "performance_limit", "optimality", "laguerre_basis"]

_SETTLE = 5e-3  # default: the value has settled when an order moves it by less than 0.5 %
_HINF_AGREE = 2e-4  # sampled and exact H∞ norms agree within 0.02 % (then stop refining)
_LIMIT_SLIP = 1e-6  # a verified limit above bound·(1 + this) is tightened and re-solved


@dataclass(frozen=True)
class PerformanceLimit:
    """The limit of performance of a generalized plant (module docstring).

    Attributes
    ----------
    objective : str
        "h2" or "hinf".
    outputs : tuple of str
        The objective's outputs.
    band_hz : tuple or None
        Band of an H∞ objective (None: the whole axis).
    limit_upper : float
        The verified value of the best controller found (an upper bound of the limit).
    limit_lower : float
        A value no stabilising controller can beat.
    lower_kind : str
        How the lower bound was obtained ("frequency-wise", "trivial", "riccati",
        "lagrangian", "riccati, energy-to-peak limits dropped", "none: …").
    controller : control.StateSpace
        The controller of ``limit_upper`` (u = K·y; on the states for state feedback).
    closed_loop : control.StateSpace
    reduced : control.StateSpace or None
        The balanced truncation of ``controller`` (None if none was within 1 %).
    reduced_value : float
        Its verified value (nan if None).
    basis_size : int
        Scalar basis functions per entry of Q when the value settled.
    parameters : int
        Free parameters (entries of all Θ) at that size.
    history : tuple of dict
        Per size: order, basis_size, parameters, sampled (the optimiser's value), verified,
        time_s.
    settled : bool
        Whether the last order moved the value by less than ``settle``.
    limits : dict
        Limit output → {"kind", "bound", "verified", "ratio"} of the chosen controller.
    max_real_eig : float
        Of the chosen closed loop, 1/s.
    value : float or None
        The value of a design under the same objective, if given.
    time_s : float
        Wall time (upper and lower bounds).
    time_lower_s : float
        Wall time of the lower bound alone.
    diagnostics : tuple of str

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "y"])
    >>> lim = performance_limit(P, 1, 1, objective="h2", orders=(1,))
    >>> lim.lower_kind, sorted(lim.to_dict())[:3]
    ('riccati', ['band_hz', 'basis_size', 'controller_order'])
    """

    objective: str
    outputs: tuple
    band_hz: tuple | None
    limit_upper: float
    limit_lower: float
    lower_kind: str
    controller: control.StateSpace = field(repr=False)
    closed_loop: control.StateSpace = field(repr=False)
    reduced: control.StateSpace | None = field(repr=False)
    reduced_value: float
    basis_size: int
    parameters: int
    history: tuple
    settled: bool
    limits: dict
    max_real_eig: float
    value: float | None
    time_s: float
    time_lower_s: float
    diagnostics: tuple = ()

    @property
    def gap(self) -> float:
        """(upper − lower)/upper: how well the limit is known (1 for a trivial lower
        bound)."""
        if not (math.isfinite(self.limit_upper) and self.limit_upper > 0):
            return math.nan
        return (self.limit_upper - self.limit_lower) / self.limit_upper

    def to_dict(self) -> dict:
        """JSON-ready (the controllers by their order)."""
        d = {"objective": self.objective, "outputs": list(self.outputs),
             "band_hz": list(self.band_hz) if self.band_hz else None,
             "value": self.value, "limit_upper": self.limit_upper,
             "limit_lower": self.limit_lower, "lower_kind": self.lower_kind,
             "gap": self.gap, "basis_size": self.basis_size, "parameters": self.parameters,
             "settled": self.settled, "history": [dict(h) for h in self.history],
             "controller_order": self.controller.nstates,
             "reduced_order": None if self.reduced is None else self.reduced.nstates,
             "reduced_value": self.reduced_value, "limits": dict(self.limits),
             "max_real_eig": self.max_real_eig, "time_s": self.time_s,
             "time_lower_s": self.time_lower_s, "diagnostics": list(self.diagnostics)}
        if self.value is not None:
            d["optimality"] = optimality(self.value, self)
        return _json(d)


def _json(v):
    """Non-finite floats → None, numpy scalars → Python, recursively."""
    if isinstance(v, dict):
        return {str(k): _json(x) for k, x in v.items()}
    if isinstance(v, list | tuple):
        return [_json(x) for x in v]
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def optimality(design_value, limit: PerformanceLimit) -> dict:
    """How far a design is from the limit of performance of its own objective and limits.

    Parameters
    ----------
    design_value : float
        The design's verified value of ``limit``'s objective (same plant, outputs, band).
    limit : PerformanceLimit

    Returns
    -------
    dict
        ``objective``, ``value``, ``limit_upper``, ``limit_lower``, ``gap`` (value/upper − 1:
        above the best controller found; negative if the design beats it) and ``gap_lower``
        (value/lower − 1, the most it can be above the limit; None for a trivial bound).

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "y"])
    >>> lim = performance_limit(P, 1, 1, objective="h2", orders=(1,))
    >>> o = optimality(1.1 * lim.limit_upper, lim)
    >>> round(o["gap"], 6), o["gap_lower"] >= o["gap"]
    (0.1, True)
    """
    if not isinstance(limit, PerformanceLimit):
        raise ParameterTypeError("limit", limit, "a PerformanceLimit")
    v = check_positive("design_value", design_value, allow_zero=True)
    up, lo = limit.limit_upper, limit.limit_lower
    return {"objective": limit.objective, "value": v, "limit_upper": up, "limit_lower": lo,
            "gap": v / up - 1 if up > 0 else None,
            "gap_lower": v / lo - 1 if lo > 0 else None}


# -- the basis -------------------------------------------------------------------------------

def performance_limit(P: control.StateSpace, nmeas: int, ncon: int, *, objective: str = "h2",
                      outputs=None, constraints=(), band_hz=None,
                      state_feedback: bool | None = None, margin: float = 0.0,
                      poles=None, orders=(1, 2, 3, 4), settle: float = _SETTLE,
                      samples: int | None = None, central="auto", reduce: bool = True,
                      lower: bool = True,
                      value: float | None = None, name: str = "K_limit") -> PerformanceLimit:
    """The limit of performance of a stable generalized plant: upper and lower bounds of the
    best H2 or (band) H∞ value any stabilising LTI controller reaches under the limits
    (module docstring).

    Parameters
    ----------
    P : control.StateSpace
        Stable generalized plant (python-control's convention: last ``ncon`` inputs the
        controls, last ``nmeas`` outputs the measurements; u = K·y).
    nmeas, ncon : int
        Numbers of measurements (0: state feedback, y = x) and controls.
    objective : {"h2", "hinf"}
        H2 norm of w → ``outputs``, or their H∞ norm (on ``band_hz`` if given).
    outputs : list of str, optional
        Objective outputs (default: every performance output without a limit).
    constraints : sequence of OutputLimit
        The engine's hard limits ("peak": energy-to-peak, "h2": RMS), on performance outputs.
    band_hz : (float, float), optional
        Band of an H∞ objective, Hz (f1 = 0 and f2 = inf allowed).
    state_feedback : bool, optional
        Default: when ``nmeas`` is 0.
    margin : float
        Required stability margin of the loop, 1/s (P's own poles must meet it: they are
        poles of every loop of this parametrization).
    poles : sequence of float, optional
        Laguerre poles, rad/s (module docstring for the default).
    orders : sequence of int
        Increasing Laguerre orders tried until the value settles.
    settle : float
        Relative change of the verified value between two orders below which it has settled.
    samples : int, optional
        H∞ only: frequency samples on the band (log-spaced, plus the plant's modal
        frequencies and axis zeros; default 160).
    central : "auto", control.StateSpace or None
        A stabilising controller K0 (u = K0·y) whose Q0 = K0·(I − P22·K0)⁻¹ joins the basis
        with one scalar weight, so that the optimum is never worse than K0's loop (pass a
        design's controller to bracket it). "auto": the engine's Riccati H2 design
        (:func:`~ridebands.synthesis.h2syn`, the H2 limits) for an H2 objective, none for H∞.
    reduce : bool
        Also return a balanced truncation of the controller (verified).
    lower : bool
        Compute the lower bound.
    value : float, optional
        A design's verified value of the same objective (for :func:`optimality`).
    name : str
        Name of the controller.

    Returns
    -------
    PerformanceLimit

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0.0, 0.0], [0.0, 1.0], [1.0, 0.0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "y"])
    >>> lim = performance_limit(P, 1, 1, objective="h2", orders=(1, 2))
    >>> bool(lim.limit_lower <= lim.limit_upper <= lim.limit_lower * 1.001)
    True
    """
    t0 = time.perf_counter()
    if objective not in ("h2", "hinf"):
        raise ParameterError("objective", objective, "'h2' or 'hinf'")
    limits = tuple(constraints)
    pr, obj, limited, zn, nz, nw, sf, ynames = _split(P, nmeas, ncon, outputs, limits,
                                                      state_feedback)
    alpha = check_real("margin", margin, minimum=0.0)
    band = None
    if band_hz is not None:
        if objective != "hinf":
            raise ParameterError("band_hz", band_hz, "None for an H2 objective (the H2 norm "
                                 "is over the whole axis)")
        band = check_band("band_hz", band_hz, allow_edges=True)
    orders = [check_int("orders", o, minimum=1) for o in orders]
    if not orders or any(b <= a for a, b in zip(orders, orders[1:], strict=False)):
        raise ParameterError("orders", orders, "increasing positive integers")
    settle = check_positive("settle", settle)
    if samples is not None and objective != "hinf":
        raise ParameterError("samples", samples, "None for an H2 objective (its forms are "
                             "integrated, not sampled)")
    samples = 160 if samples is None else check_int("samples", samples, minimum=8)
    if max_real_eig(pr.A) >= -alpha:
        raise ParameterError("P", f"max Re λ = {max_real_eig(pr.A):.3g} 1/s",
                             f"a stable plant with every pole left of −margin = {-alpha:g} "
                             "(the Youla parametrization of this function needs it)")
    band_w = None if band is None else (2 * math.pi * band[0], 2 * math.pi * band[1])
    if poles is None:
        poles = _default_poles(pr.A, band_w, alpha)
    else:
        poles = [check_positive("poles", a) for a in poles]
        if min(poles) <= alpha:
            raise ParameterError("poles", poles, f"poles above the margin {alpha:g} rad/s")
    unames = list(P.input_labels[nw:])
    wnames = list(P.input_labels[:nw])
    diag: list[str] = []
    if isinstance(central, str):
        if central != "auto":
            raise ParameterError("central", central, "'auto', a control.StateSpace or None")
        K0 = None
        if objective == "h2":
            try:
                K0 = _h2_central(P, nmeas, ncon, obj, limits, sf, nz, nw, alpha)
            except (DesignError, ParameterError) as e:
                diag.append(f"no Riccati central controller ({e})")
    elif central is None or isinstance(central, control.StateSpace):
        K0 = central
    else:
        raise ParameterTypeError("central", central, "'auto', a control.StateSpace or None")
    if K0 is not None:
        if K0.ninputs != pr.C2.shape[0] or K0.noutputs != pr.B2.shape[1]:
            raise ParameterError("central", f"{K0.noutputs}×{K0.ninputs} controller",
                                 f"a {pr.B2.shape[1]}×{pr.C2.shape[0]} controller u = K0·y")
        central_ss = _central_q(K0, pr)
    else:
        central_ss = None
    m, p = pr.B2.shape[1], pr.C2.shape[0]
    # H2-type rows (the H2 objective, every limit) must be strictly proper: Θ0 = 0 where the
    # constant term would reach them (D12 ≠ 0 and D21 ≠ 0)
    h2rows_D12 = [pr.Dl2] + ([pr.D12] if objective == "h2" else [])
    if objective == "h2" and np.any(pr.D11):
        raise ParameterError("P", "D11 ≠ 0 on the objective", "a strictly proper w → z "
                             "for an H2 objective (its H2 norm is infinite otherwise)")
    if limits and np.any(pr.Dl1):
        raise ParameterError("constraints", "a limited output with a feedthrough of w",
                             "limited outputs without a direct feedthrough of the "
                             "disturbance (their energy-to-peak gain is infinite)")
    const = not (np.any(pr.D21) and any(np.any(d) for d in h2rows_D12))
    lam_scale = np.abs(np.linalg.eigvals(pr.A))
    lam_scale = lam_scale[lam_scale > 0]
    wlo = float(min(lam_scale.min(initial=1.0), min(poles)))
    whi = float(max(lam_scale.max(initial=1.0), max(poles)))
    qpoles = np.concatenate([np.linalg.eigvals(pr.A)] + (
        [np.linalg.eigvals(central_ss.A)] if central_ss is not None and central_ss.nstates
        else []))
    wq, ww = _quadrature(1e-3 * wlo, 1e3 * whi, poles=qpoles)
    Pq = pr.blocks(wq)
    Qc_q = None if central_ss is None else _central_values(central_ss, pr, wq)
    if objective == "hinf":
        if band is None:
            grid = np.geomspace(1e-2 * wlo, 1e2 * whi, samples)
        else:
            lo = band_w[0] if band_w[0] > 0 else 1e-2 * wlo
            hi = band_w[1] if math.isfinite(band_w[1]) else 1e2 * whi
            grid = np.geomspace(lo, hi, samples)
        modal = np.abs(np.linalg.eigvals(pr.A).imag)
        lo_g, hi_g = grid[0], grid[-1]
        zeros = np.concatenate([_axis_zeros(pr.A, pr.B2, pr.C1, pr.D12),
                                _axis_zeros(pr.A, pr.B1, pr.C2, pr.D21)])
        extra = np.concatenate([modal, zeros])
        grid = np.unique(np.concatenate([grid, extra[(extra >= lo_g) & (extra <= hi_g)]]))
    history = []
    best = None
    prev = math.inf
    settled = False
    Pc, ny = _plant_for_loop(P, nz, nw, sf)
    # the samples refined near each peak are kept for the next orders (nested problems)
    grid_k = grid.copy() if objective == "hinf" else None
    for order in orders:
        ts = time.perf_counter()
        try:
            bq = _basis_values(poles, order, wq)
            if const:
                bq = np.hstack([np.ones((len(wq), 1)), bq])
            nb_total = bq.shape[1]
            N = nb_total * m * p
            N += 1 if Qc_q is not None else 0
            lim_forms = [_form(Pq[2][:, i:i + 1], Pq[3][:, i:i + 1], Pq[4], bq, Qc_q, ww)
                         for i in range(len(limits))]
            if objective == "h2":
                obj_form = _form(Pq[0], Pq[1], Pq[4], bq, Qc_q, ww)
            bounds2 = [(lim.gain_bound) ** 2 for lim in limits]
            shrink = np.ones(len(limits))
            for attempt in range(8):  # noqa: B007 (reported after the loop)
                # reduced coordinates: the span every form (and every sample) sees
                Hs = sum((f[0] / max(np.trace(f[0]), 1e-300) for f in lim_forms),
                         np.zeros((N, N)))
                if objective == "h2":
                    Hs = Hs + obj_form[0] / max(np.trace(obj_form[0]), 1e-300)
                else:
                    bg = _basis_values(poles, order, grid_k)
                    if const:
                        bg = np.hstack([np.ones((len(grid_k), 1)), bg])
                    G = pr.blocks(grid_k)
                    ts_, Ms_ = _affine(G[0], G[1], G[4], bg)
                    if central_ss is not None:
                        Qg = _central_values(central_ss, pr, grid_k)
                        cg = np.transpose(np.einsum("fia,fab,fbj->fij", G[1], Qg, G[4]),
                                          (0, 2, 1)).reshape(len(grid_k), -1)
                        Ms_ = np.concatenate([Ms_, cg[:, :, None]], axis=2)
                    Hm = np.einsum("fri,frj->ij", Ms_.conj(), Ms_).real
                    Hs = Hs + Hm / max(np.trace(Hm), 1e-300)
                    if band is None or not math.isfinite(band[1]):
                        # ω = ∞: D11 + D12·Θ0·D21
                        if const:
                            Dinf = np.kron(pr.D21.T, pr.D12)  # (nw·r, p·m): vec(D12 Θ0 D21)
                            ts_ = np.concatenate([ts_, pr.D11.T.reshape(1, -1)])
                            Minf = np.zeros((1, Dinf.shape[0], N), complex)
                            Minf[0, :, :m * p] = Dinf
                            if central_ss is not None:
                                Minf[0, :, -1] = (pr.D12 @ np.asarray(central_ss.D) @ pr.D21
                                                  ).T.reshape(-1)
                            Ms_ = np.concatenate([Ms_, Minf])
                # θ scaled by the diagonal (the entries of Θ differ by orders of magnitude),
                # then the directions no form sees dropped
                dg = np.sqrt(np.clip(np.diag(Hs), 0.0, None))
                seen = dg > 1e-14 * max(dg.max(initial=0.0), 1e-300)
                Sd = np.zeros(N)
                Sd[seen] = 1.0 / dg[seen]
                Hn = Sd[:, None] * Hs * Sd[None, :]
                lam, U = np.linalg.eigh(0.5 * (Hn + Hn.T))
                V = Sd[:, None] * U[:, lam > 1e-12 * max(lam.max(initial=0.0), 1e-300)]
                phi = cp.Variable(V.shape[1])
                cons = []
                for (H, g, c), b2, sh, lim in zip(lim_forms, bounds2, shrink, limits,
                                                  strict=True):
                    R, r, c0 = _soc_form(H, g, c, V)
                    if c0 > b2 * sh**2:
                        raise DesignError(
                            f"the limit on {lim.output} cannot be met by any controller of "
                            f"this basis (its smallest gain over the basis is "
                            f"{math.sqrt(c0):.4g} > {math.sqrt(b2) * sh:.4g}): relax it, or "
                            "give a central controller that meets it")
                    cons.append(cp.norm(cp.hstack([R @ phi + r, [math.sqrt(c0)]])) <=
                                math.sqrt(b2) * sh)
                if objective == "h2":
                    R, r, c0 = _soc_form(*obj_form, V)
                    tvar = cp.Variable()
                    cons.append(cp.norm(cp.hstack([R @ phi + r, [math.sqrt(c0)]])) <= tvar)
                    prob = cp.Problem(cp.Minimize(tvar), cons)
                else:
                    gam = cp.Variable()
                    MV = Ms_ @ V  # (F, r·nw, k)
                    F_, rows, _ = MV.shape
                    nzo, nwo = pr.C1.shape[0], nw
                    if nzo == 1 or nwo == 1:
                        Z = np.concatenate([MV.real, MV.imag], axis=1)  # (F, 2rows, k)
                        z0 = np.concatenate([ts_.real, ts_.imag], axis=1)
                        big = Z.reshape(F_ * 2 * rows, -1)
                        expr = cp.reshape(big @ phi + z0.reshape(-1), (F_, 2 * rows), order="C")
                        cons.append(cp.norm(expr, 2, axis=1) <= gam)
                    else:
                        for k in range(F_):
                            Tr = cp.reshape(MV[k].real @ phi + ts_[k].real, (nzo, nwo), order="F")
                            Ti = cp.reshape(MV[k].imag @ phi + ts_[k].imag, (nzo, nwo), order="F")
                            Tb = cp.bmat([[Tr, -Ti], [Ti, Tr]])
                            cons.append(cp.bmat([[gam * np.eye(2 * nzo), Tb],
                                                 [Tb.T, gam * np.eye(2 * nwo)]]) >> 0)
                    prob = cp.Problem(cp.Minimize(gam), cons)
                res = solve(prob, "performance-limit Ritz problem",
                            "relax the limits or change the basis poles")
                if phi.value is None or not np.all(np.isfinite(phi.value)):
                    raise DesignError(f"the Ritz problem of order {order} returned no solution "
                                      f"({res.status})")
                theta = V @ np.asarray(phi.value)
                sampled = float(prob.value) if objective == "hinf" else \
                    float(tvar.value)
                K = _controller(pr, theta, poles, order, const, ynames, unames, name,
                                central_ss)
                cl, re, v, fpk, lims = _verify(Pc, K, ny, ncon, obj, limits, objective, band,
                                               wnames)
                slip = [i for i, lim in enumerate(limits)
                        if lims[lim.output]["ratio"] > 1 + _LIMIT_SLIP]
                refine = objective == "hinf" and v > sampled * (1 + _HINF_AGREE) and \
                    math.isfinite(fpk)
                if re >= -alpha * (1 - 1e-9) - 1e-12:
                    raise DesignError(f"the Ritz controller's loop is not stable with the margin "
                                      f"(max Re λ = {re:.3g}): the plant is not stable enough")
                if not slip and not refine:
                    break
                for i in slip:
                    shrink[i] /= lims[limits[i].output]["ratio"] * (1 + 10 * _LIMIT_SLIP)
                if refine:
                    wp = 2 * math.pi * fpk
                    grid_k = np.unique(np.concatenate([grid_k, wp * np.array([0.995, 1.0,
                                                                             1.005])]))
            else:
                diag.append(f"order {order}: the sampled and exact values did not agree after "
                            "8 solves")
            if slip:
                diag.append(f"order {order}: limits {[limits[i].output for i in slip]} still "
                            "above their bounds; this order is not used")
                v = math.inf
            history.append({"order": order, "basis_size": nb_total, "parameters": N,
                            "sampled": sampled, "verified": v, "solver": res.status,
                            "solves": attempt + 1, "time_s": time.perf_counter() - ts})
        except (DesignError, ValueError, np.linalg.LinAlgError) as e:
            if best is None:
                if isinstance(e, DesignError):
                    raise
                raise DesignError(f"the Ritz problem of order {order} failed ({e})") from None
            diag.append(f"order {order}: stopped ({e}); the best of the lower orders is kept")
            break
        if best is None or v < best[0]:
            best = (v, K, cl, re, lims, nb_total, N)
        if math.isfinite(prev) and abs(prev - v) <= settle * prev:
            settled = True
            break
        prev = v
    if best is None or not math.isfinite(best[0]):
        raise DesignError("no controller of the basis met the limits")
    v_up, K, cl, re, lims, nb_best, N_best = best
    reduced, red_v = None, math.nan
    if reduce:
        reduced, red_v, rd = _reduce(K, Pc, ny, ncon, obj, limits, objective, band, wnames,
                                     v_up, alpha)
        diag.append(rd)
    tl = time.perf_counter()
    if lower:
        lo, kind = (_lower_hinf(pr, band_w, wlo, whi) if objective == "hinf" else
                    _lower_h2(P, nmeas, ncon, obj, limits, sf, nz, nw))
        if objective == "hinf" and band_w is not None and limits:
            dual = _lower_band_dual(pr, band_w, limits, wlo, whi)
            if dual > lo:
                lo, kind = dual, "band dual (frequency-wise with the limits' multipliers)"
    else:
        lo, kind = math.nan, "not computed"
    time_lower = time.perf_counter() - tl
    if lo > v_up * (1 + 1e-6):
        raise DesignError(f"the lower bound {lo:.6g} exceeds the verified upper bound "
                          f"{v_up:.6g}: a numerical failure")
    return PerformanceLimit(objective, tuple(obj), band, float(v_up), float(lo), kind, K, cl,
                            reduced, float(red_v), nb_best, N_best, tuple(history), settled,
                            lims, float(re), None if value is None else float(value),
                            time.perf_counter() - t0, time_lower, tuple(diag))


def _reduce(K, Pc, ny, ncon, obj, limits, objective, band, wnames, v_full, alpha):
    """The lowest balanced-truncation order within 1 % of the full loop that meets every
    limit and the margin."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            Km = control.minreal(K, tol=1e-9, verbose=False)
        except Exception:  # noqa: BLE001 (minreal of a numerically odd system: keep K)
            Km = K
    cands = [Km, K] if Km.nstates < K.nstates else [K]
    n = Km.nstates
    if K.nstates == 0:
        return None, math.nan, "the controller is static: nothing to reduce"
    cand = sorted({r for r in (1, 2, 3, 4, 6, 8, 10, 12, 16, 20, 24, 32, 40, 48, 64, 80, 96,
                                128) if r < n}) + [n] * len(cands)
    last = ""
    for r in cand:
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                Kr = control.balred(Km, r, method="truncate") if r < n else cands.pop(0)
        except Exception as e:  # noqa: BLE001 (slycot refuses some orders: try the next)
            last = str(e)
            continue
        Kr = control.ss(Kr.A, Kr.B, Kr.C, Kr.D, states=[f"xr{i + 1}" for i in range(Kr.nstates)],
                        inputs=list(K.input_labels), outputs=list(K.output_labels),
                        name=f"{K.name}_r{Kr.nstates}")
        cl, re, v, _, lims = _verify(Pc, Kr, ny, ncon, obj, limits, objective, band, wnames)
        if re < -alpha and v <= 1.01 * v_full and all(x["ratio"] <= 1 + 1e-4
                                                       for x in lims.values()):
            return Kr, v, (f"balanced truncation: order {K.nstates} → {Kr.nstates} (minimal "
                           f"{n}), value {v:.6g} vs {v_full:.6g}")
    return None, math.nan, f"no balanced truncation within 1 % {last}".strip()
