"""Switches inside a step of :func:`ridebands.simulate_nonlinear` (layer 4): where a bump
stop engages or a wheel leaves (or meets) the road between two samples, the instant θ and the
state's correction for the element force's kink there.

Each switching element's force is g·max(s, 0) of its switching function s (the contact's
L − F_static, the stops' d − rebound and −d − compression).

* Order 2 (:func:`_events`): the force was taken linear over the step; θ from the linear
  interpolation of s, and the difference to the force's two pieces meeting at zero at θ is a
  hat of height h: Δx = h·(Δt/θ)·(G1 − R(Δt − θ))·e, with R(τ) = (1/τ)∫₀^τ e^{A(τ−σ)}B·σ dσ
  by its series (:func:`_ramp_series`); the end value then refreshed once.
* Order 4 (:func:`_kink4`): θ where the cubic Hermite interpolant of s (its values and rates
  dt·ṡ at both ends) crosses zero (Newton in the bracket); the force's Hermite cubic replaced
  beyond θ by g·max(s(σ), 0) integrated exactly (the augmented exponential of the step's
  remainder, :func:`ridebands.ptim.expm_2n`).
"""

from __future__ import annotations

import math

import numpy as np

from . import ptim
from .errors import SimulationError


def _ramp_series(A, B, dt):
    """Coefficients R_j (J, n, m) with R(τ) = Σ_j R_j·τ^(j+1) = (1/τ)∫_0^τ e^{A(τ−s)}B·s ds."""
    x = float(np.max(np.sum(np.abs(A), axis=0))) * dt
    if x > 20:
        raise SimulationError("dt", dt, f"a step with ‖A·dt‖₁ <= 20 for the event kernels "
                              f"(here {x:.3g})")
    J = int(30 + 4 * x)
    out = np.empty((J,) + B.shape)
    P = B.copy()
    fact = 2.0
    for j in range(J):
        out[j] = P / fact
        P = A @ P
        fact *= j + 3
    return out


def _ramp(Rj, tau):
    """R(τ) for taus (k,) → (k, n, m)."""
    powers = tau[:, None] ** np.arange(1, Rj.shape[0] + 1)[None, :]
    return np.einsum("kj,jnm->knm", powers, Rj)


def _kink4(kern, dt, a0, d0, a1, d1, cols, gain, on0):
    """For switches inside a step (arrays (k,) of the switching function's values a and
    rates d = dt·ṡ at both ends): the instant θ (in steps) where its cubic Hermite interpolant
    crosses zero, and the state's correction (k, n) that replaces the element force's Hermite
    cubic (built from g·max(s, 0) at the ends) by g·max(s(σ), 0) integrated exactly."""
    m0, m1 = a0, d0
    m2 = -3 * a0 - 2 * d0 + 3 * a1 - d1
    m3 = 2 * a0 + d0 - 2 * a1 + d1
    lo, hi = np.zeros_like(a0), np.ones_like(a0)
    th = np.clip(a0 / (a0 - a1), 0.0, 1.0)
    for _ in range(12):  # Newton in the bracket, bisection where it leaves it
        val = m0 + th * (m1 + th * (m2 + th * m3))
        der = m1 + th * (2 * m2 + 3 * th * m3)
        same = (val > 0) == on0
        lo, hi = np.where(same, th, lo), np.where(same, hi, th)
        with np.errstate(divide="ignore", invalid="ignore"):
            nt = th - val / der
        bad = ~((nt > lo) & (nt < hi))
        th = np.where(bad, 0.5 * (lo + hi), nt)
    th = np.clip(th, 1e-12, 1 - 1e-12)
    be = 1.0 - th
    q = [m0 + th * (m1 + th * (m2 + th * m3)), be * (m1 + th * (2 * m2 + 3 * th * m3)),
         be ** 2 * (m2 + 3 * th * m3), be ** 3 * m3]  # the cubic in λ on σ = θ + (1 − θ)·λ
    n = kern.A.shape[0]
    k = a0.size
    Mx = np.zeros((k, n + 4, n + 4))
    tau = (be * dt)[:, None, None]
    Mx[:, :n, :n] = kern.A[None] * tau
    Mx[:, :n, n] = kern.Bf[:, cols].T * tau[:, :, 0]
    for j in range(3):
        Mx[:, n + j, n + j + 1] = 1.0
    E = ptim.expm_2n(Mx, 1.0)
    part = sum(q[j][:, None] * (math.factorial(j) * E[:, :n, n + j]) for j in range(4))
    KH = kern.KH
    bulk = KH[2][:, cols].T * a1[:, None] + KH[3][:, cols].T * d1[:, None]
    sgn = np.where(on0, -1.0, 1.0) * gain
    return th, sgn[:, None] * (part - bulk)


def _events(kern, dt, flip, s0, s1, sp, cols, gain, xn, switches, ev, tk, c, contact):
    """Correct the runs whose bump-stop or contact state switched inside the step.

    The element's force g·max(s, 0) was taken linear over the step between its values at the
    start (s0) and at the predicted end (sp); it is replaced by its two pieces meeting at zero
    at the located instant θ (linear interpolation of s between s0 and the corrected end s1).
    The difference is a hat of height h at θ: Δx = h·(Δt/θ)·(G1 − R(Δt − θ))·e_col; then the
    end value is refreshed once at the corrected state (Δx = R(Δt − θ)·Δb·e_col)."""
    r_idx, j_idx = np.nonzero(flip)
    a0, a1 = s0[r_idx, j_idx], s1[r_idx, j_idx]
    theta = np.clip(dt * a0 / (a0 - a1), 1e-9 * dt, (1 - 1e-9) * dt)
    col = cols[j_idx]
    g = gain[j_idx]
    kk = np.arange(col.size)
    Rcol = _ramp(kern.Rj, dt - theta)[kk, :, col]  # (k, n)
    G1col = kern.G1[:, col].T  # (k, n)
    on0 = a0 > 0
    a = np.where(on0, g * a0, 0.0)
    b = np.where(on0, 0.0, g * np.maximum(sp[r_idx, j_idx], 0.0))
    h = -(a + (b - a) * theta / dt)
    out = xn.copy()
    np.add.at(out, r_idx, (h * dt / theta)[:, None] * (G1col - Rcol))
    s2 = switches(out)
    b2 = np.where(on0, 0.0, g * np.maximum(s2[r_idx, j_idx], 0.0))
    np.add.at(out, r_idx, (b2 - b)[:, None] * Rcol)
    if contact:
        lift = (~on0) & (col >= c)
        if lift.any():
            rr, cc = r_idx[lift], col[lift] - c
            cur = ev["lift_off_time"][rr, cc]
            ev["lift_off_time"][rr, cc] = np.where(np.isnan(cur), tk + theta[lift], cur)
    return out
