"""Entire-frequency and finite-frequency H∞ state feedback with hard constraints (one LMI
family, REFERENCE.md §7; docs/control.md).

Primal (Finsler) form with a real slack W = V⁻ᵀ and Y = K·W, for fixed scalars σ, δ > 0:

band (generalized KYP, Iwasaki & Hara 2005), ω ∈ [ω1, ω2], ω_c = (ω1 + ω2)/2:

    [[−Q̃ − He(W),  P̃ + jω_c·Q̃ + (AW + B2Y) − σWᵀ,  B1,   0          ],
     [ *,           −ω1ω2·Q̃ + σ·He(AW + B2Y),        σB1,  (C1W + D12Y)ᵀ],
     [ *,            *,                               −γ²I, 0          ],
     [ *,            *,                               *,    −I         ]]  ≺ 0,   Q̃ ⪰ 0

(Q̃ = 0 gives the entire-frequency bound with the same structure), and, sharing W and Y,
stability and energy-to-peak (V = xᵀPx with dV/dt <= wᵀw, P̂ = WᵀPW ≻ 0):

    [[−He(W),  P̂ + (A + αI)W + B2Y − δWᵀ,  B1 ],
     [ *,      δ·He((A + αI)W + B2Y),       δB1],
     [ *,       *,                          −I ]]  ≺ 0

so that with ∫wᵀw <= E every constrained state output satisfies |c·x|² <= E·c·W·P̂⁻¹·Wᵀ·cᵀ
and every force |K_j·x|² <= E·Y_j·P̂⁻¹·Y_jᵀ — both Schur complements, linear. α is the
required stability margin. K = Y·W⁻¹ is real by construction.
"""

from __future__ import annotations

import dataclasses
import math
import time

import cvxpy as cp
import numpy as np

from ..errors import DesignError
from ..vehicle import HalfCar
from .lmi import SEARCH_OPTIONS, Design, check_band, closed_loop, scale_plant, solve, verify
from .plant import Constraints, plant

__all__ = ["design_hinf", "design_ffhinf", "finsler_lmi"]

_EPS = 1e-7


def _he(X):
    return X + X.T


def finsler_lmi(S, band_w, margin_s: float):
    """Build the LMI problem (scaled units) with σ and δ as cvxpy Parameters, so that the
    scalar search re-solves without recompiling. ``band_w`` = (ω1, ω2) in scaled rad/s or
    None for the entire frequency range. Returns (problem, variables)."""
    n, m = S.A.shape[0], S.B2.shape[1]
    sigma = cp.Parameter(pos=True, value=1.0)
    delta = cp.Parameter(pos=True, value=1.0)
    p = S.C1.shape[0]
    W = cp.Variable((n, n))
    Y = cp.Variable((m, n))
    g2 = cp.Variable(nonneg=True)
    Ph = cp.Variable((n, n), symmetric=True)
    AW = S.A @ W + S.B2 @ Y
    CW = S.C1 @ W + S.D12 @ Y
    cons = []
    if band_w is None:
        Pt = cp.Variable((n, n), symmetric=True)
        M11 = -_he(W)
        M12 = Pt + AW - sigma * W.T
        M22 = sigma * _he(AW)
        M = cp.bmat([[M11, M12, S.B1, np.zeros((n, p))],
                     [M12.T, M22, sigma * S.B1, CW.T],
                     [S.B1.T, sigma * S.B1.T, -g2 * np.eye(m), np.zeros((m, p))],
                     [np.zeros((p, n)), CW, np.zeros((p, m)), -np.eye(p)]])
        cons.append(M << -_EPS * np.eye(M.shape[0]))
    else:
        w1, w2 = band_w
        wc = 0.5 * (w1 + w2)
        Pt = cp.Variable((n, n), hermitian=True)
        Qt = cp.Variable((n, n), hermitian=True)
        M11 = -Qt - _he(W)
        M12 = Pt + 1j * wc * Qt + AW - sigma * W.T
        M22 = -w1 * w2 * Qt + sigma * _he(AW)
        Z = np.zeros
        M = cp.bmat([[M11, M12, S.B1, Z((n, p))],
                     [M12.H, M22, sigma * S.B1, CW.T],
                     [S.B1.T, sigma * S.B1.T, -g2 * np.eye(m), Z((m, p))],
                     [Z((p, n)), CW, Z((p, m)), -np.eye(p)]])
        cons += [M << -_EPS * np.eye(M.shape[0]), Qt >> 0]
    # stability with margin and energy-to-peak, sharing W and Y
    AWa = AW + margin_s * W
    L12 = Ph + AWa - delta * W.T
    L = cp.bmat([[-_he(W), L12, S.B1],
                 [L12.T, delta * _he(AWa), delta * S.B1],
                 [S.B1.T, delta * S.B1.T, -np.eye(m)]])
    cons += [L << -_EPS * np.eye(L.shape[0]), Ph >> _EPS * np.eye(n)]
    E = S.energy
    for c in S.Cc:  # normalised constrained outputs: |c·x| <= 1
        cW = cp.reshape(c @ W, (1, n), order="C")
        cons.append(cp.bmat([[np.array([[1.0 / E]]), cW], [cW.T, Ph]]) >> 0)
    for j in range(m):
        yj = Y[j:j + 1, :]
        cons.append(cp.bmat([[np.array([[S.force_limit**2 / E]]), yj], [yj.T, Ph]]) >> 0)
    prob = cp.Problem(cp.Minimize(g2), cons)
    return prob, {"W": W, "Y": Y, "g2": g2, "Ph": Ph, "sigma": sigma, "delta": delta}


def _synthesise(car, constraints, band_hz, method, sigmas, deltas, performance, report_band,
                budget):
    """Search, solve and verify; if the time-domain check breaks a limit, tighten the energy
    bound of the synthesis (×0.6, at most twice) and design again — the worst-case bound is a
    proxy for the road, the time-domain run is the judge."""
    car = HalfCar() if car is None else car
    constraints = Constraints() if constraints is None else constraints
    energy = constraints.energy
    for attempt_no in range(3):
        c = dataclasses.replace(constraints, energy=energy)
        try:
            d = _synthesise_once(car, c, band_hz, method, sigmas, deltas, performance,
                                 report_band, budget)
        except DesignError as e:
            if "time-domain" not in str(e) or attempt_no == 2:
                raise
            energy *= 0.6
            continue
        d.solver["energy"] = energy
        d.solver["energy_tightened"] = attempt_no
        return d
    raise AssertionError("unreachable")  # pragma: no cover


def _synthesise_once(car, constraints, band_hz, method, sigmas, deltas, performance,
                     report_band, budget):
    P = plant(car, constraints)
    if band_hz is not None:
        f1, f2 = check_band(band_hz)
        w_s = 2 * math.pi * 0.5 * (f1 + f2)
        band_w = (2 * math.pi * f1 / w_s, 2 * math.pi * f2 / w_s)
    else:
        w_s = 2 * math.pi * 5.0
        band_w = None
    S = scale_plant(P, performance, constraints, w_s)
    # normalise the performance output by the passive car's peak (over the band, or the whole
    # axis for EF) so that γ is of order one: the band LMI (unit output weight) and the
    # energy-to-peak LMI (unit disturbance weight) share W, and a scale mismatch between them
    # makes the pair infeasible
    from ..vehicle import half_car_model
    from .lmi import band_peak, hinf_norm

    passive = half_car_model(car, road_input="velocity")
    g_ref = band_peak(passive, band_hz, performance)[0] if band_hz else \
        hinf_norm(passive, performance)
    S.C1, S.D12 = S.C1 / g_ref, S.D12 / g_ref
    t0 = time.perf_counter()
    prob, var = finsler_lmi(S, band_w, constraints.margin / w_s)
    best = None
    tried = []

    def attempt(sigma, delta):
        nonlocal best
        var["sigma"].value, var["delta"].value = sigma, delta
        try:
            status = solve(prob, f"{method} LMI (σ = {sigma:.3g}, δ = {delta:.3g})", "",
                           SEARCH_OPTIONS)
        except DesignError as e:
            tried.append((sigma, delta, None, str(e)))
            return math.inf
        g = g_ref * math.sqrt(max(var["g2"].value, 0.0))
        tried.append((sigma, delta, g, status))
        if best is None or g < best[0]:
            Ks = var["Y"].value @ np.linalg.inv(var["W"].value)
            best = (g, sigma, delta, S.unscale_gain(Ks))
        return g

    # pattern search on (log σ, log δ): start at the grid's best point, try ×/÷ 2 on each
    # scalar, move on improvement; at most `budget` solves (docs/control.md)
    for sigma in sigmas:
        for delta in deltas:
            attempt(sigma, delta)
    step = 2.0
    while best is not None and len(tried) < budget:
        g0, s0, d0, _ = best
        moved = False
        for cand in ((s0 * step, d0), (s0 / step, d0), (s0, d0 * step), (s0, d0 / step)):
            if len(tried) >= budget:
                break
            if any(abs(math.log(cand[0] / r[0])) < 1e-9 and abs(math.log(cand[1] / r[1])) < 1e-9
                   for r in tried):
                continue
            if attempt(*cand) < g0 * (1 - 1e-3):
                moved = True
                break
        if not moved:
            break
    elapsed = time.perf_counter() - t0
    if best is None:
        raise DesignError(f"{method}: the LMIs are infeasible for every scalar tried "
                          f"({len(tried)}); relax the constraints (stroke, tire-load ratio, "
                          "force) or lower the energy bound. Last: " + str(tried[-1][2]))
    g, sigma, delta, K = best
    cl = closed_loop(car, K, name=method)
    fig = verify(car, K, constraints, report_band, g, "band" if band_hz else "hinf", cl)
    solver = {"name": "CLARABEL", "status": [r[3] for r in tried if r[0] == sigma
                                             and r[1] == delta][0],
              "time_s": elapsed, "sigma": sigma, "delta": delta,
              "tried": [(s_, d_, g_) for s_, d_, g_, _ in tried]}
    return Design(K, cl, g, method, tuple(report_band) if report_band else None, solver, fig)


_SIGMAS = (1.0, 3.0)
_DELTAS = (1.0,)


def design_hinf(car: HalfCar | None = None, constraints: Constraints | None = None,
                report_band=(4.0, 7.0), performance=("z_c_ddot",), sigmas=(0.3, 1.0, 3.0),
                deltas=(0.3, 1.0, 3.0), budget: int = 14) -> Design:
    """Entire-frequency H∞ state feedback (road velocity → z̈_c) with the hard constraints.

    ``report_band`` (Hz) is where the verification measures the in-band peak. The scalar
    search is wider than FF-H∞'s (its real LMI is cheaper), so that comparisons with it are
    not flattered by a poorly tuned EF design.
    """
    return _synthesise(car, constraints, None, "hinf", sigmas, deltas, performance,
                       check_band(report_band), budget)


def design_ffhinf(car: HalfCar | None = None, constraints: Constraints | None = None,
                  band_hz=(4.0, 7.0), performance=("z_c_ddot",), sigmas=_SIGMAS,
                  deltas=_DELTAS, budget: int = 8) -> Design:
    """Finite-frequency H∞ state feedback on ``band_hz`` (generalized KYP, real gain) with the
    hard constraints; σ and δ searched from a small grid by a pattern search with at most
    ``budget`` solves (docs/control.md)."""
    band = check_band(band_hz)
    return _synthesise(car, constraints, band, "ffhinf", sigmas, deltas, performance, band,
                       budget)
