"""Lower bounds on the limit of performance (layer 6), valid for every stabilising
controller; used by :func:`~ridebands.synthesis.performance_limit` and the study's
optimality entry.

**Lower bounds** (valid for every stabilising controller):

* H∞ / band H∞: the frequency-wise relaxation max_ω min_X σ̄(P11 + P12·X·P21)(jω) over X ∈
  C^{m×p}, by Parrott's theorem max(‖(I − P12·P12⁺)·P11‖, ‖P11·(I − P21⁺·P21)‖), on a dense
  grid of the band and at the imaginary-axis transmission zeros of P12 and P21 (where it
  binds: the invariant points of the quarter car). It ignores the limits (they only shrink the
  feasible set), and it is 0 when P12 has full row rank on the band (the two-actuator half
  car): reported as ``lower_kind = "trivial"``.
* Band H∞ with limits: a bound *through* the limits (weak duality of the same relaxation):
  γ² >= ∫ρ·‖T_z‖²/κ dω + Σλ_i·(‖T_li‖₂² − β_i) for a uniform density ρ on the band, minimised
  over X(jω) frequency by frequency (a weighted least squares) and maximised over λ >= 0
  (:func:`_lower_band_dual`); the larger of the two bounds is reported. It is positive on the
  half car (the body cannot be held still in the band without stroke, tire load and force)
  but weak: it bounds the band RMS of z̈, not its peak.
* H2: the Riccati optimum (:func:`~ridebands.synthesis.h2syn`'s LQR/LQG without the margin);
  with H2 limits the Lagrangian (weak duality) J_LQG(λ) − Σλ_i·b_i² at the engine's
  multipliers λ, each J evaluated by a separate Riccati design of the weighted plant; an
  energy-to-peak limit is dropped from the bound (still valid, looser), and said so.
"""


from __future__ import annotations

import math
import warnings

import control
import numpy as np

from ..errors import DesignError, ParameterError
from .engine import h2syn
from .ritz import _affine, _Problem, _quadrature

__all__ = []

def _parrott(P11, P12, P21, r12, r21):
    """min_X σ̄(P11 + P12·X·P21) at each frequency (Parrott's theorem) with the given ranks
    of P12 and P21 there."""
    out = np.zeros(P11.shape[0])
    for k in range(P11.shape[0]):
        A, B, C = P11[k], P12[k], P21[k]
        U = np.linalg.svd(B)[0]
        Ub = U[:, int(r12[k]):]
        Vh = np.linalg.svd(C)[2]
        Vc = Vh[int(r21[k]):].conj().T
        a = np.linalg.norm(Ub.conj().T @ A, 2) if Ub.shape[1] else 0.0
        b = np.linalg.norm(A @ Vc, 2) if Vc.shape[1] else 0.0
        out[k] = max(a, b)
    return out


def _axis_zeros(A, B, C, D):
    """Frequencies ω >= 0 of the transmission zeros of (A, B, C, D) on the imaginary axis."""
    if B.shape[1] == 0 or C.shape[0] == 0:
        return np.zeros(0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            z = control.ss(A, B, C, D).zeros()
    except Exception:  # noqa: BLE001 (no zeros computable: the grid alone)
        return np.zeros(0)
    z = np.asarray(z)
    z = z[np.isfinite(z)]
    on = np.abs(z.real) <= 1e-7 * np.maximum(np.abs(z), 1.0)
    return np.unique(np.abs(z[on].imag))


def _lower_hinf(pr: _Problem, band_w, wlo, whi):
    lo = 0.0 if band_w is None else band_w[0]
    hi = math.inf if band_w is None else band_w[1]
    a = lo if lo > 0 else 1e-3 * wlo
    b = hi if math.isfinite(hi) else 1e3 * whi
    grid = np.unique(np.concatenate([np.geomspace(a, b, 2000),
                                     [x for x in (lo, hi) if 0 < x < math.inf]]))
    zeros = []
    for A_, B_, C_, D_ in ((pr.A, pr.B2, pr.C1, pr.D12), (pr.A, pr.B1, pr.C2, pr.D21)):
        zeros += [w for w in _axis_zeros(A_, B_, C_, D_) if lo <= w <= hi and w > 0]
    zeros = np.unique(np.array(zeros, dtype=float))
    G = pr.blocks(grid)
    s12 = np.linalg.svd(G[1], compute_uv=False)
    s21 = np.linalg.svd(G[4], compute_uv=False)
    r12 = np.max(np.sum(s12 > 1e-8 * s12[:, :1], axis=1)) if s12.shape[1] else 0
    r21 = np.max(np.sum(s21 > 1e-8 * s21[:, :1], axis=1)) if s21.shape[1] else 0
    vals = _parrott(G[0], G[1], G[4], np.full(len(grid), r12), np.full(len(grid), r21))
    best = float(vals.max(initial=0.0))
    at = None
    if zeros.size:
        Gz = pr.blocks(zeros)
        Gn = [pr.blocks(zeros * f) for f in (0.99, 1.01)]
        def rank_at(i):  # singular values below 1e-6 of the neighbours' σ̄ count as 0
            sv = np.linalg.svd(Gz[i], compute_uv=False)
            ref = np.maximum(np.linalg.svd(Gn[0][i], compute_uv=False)[:, :1],
                             np.linalg.svd(Gn[1][i], compute_uv=False)[:, :1])
            return np.sum(sv > 1e-6 * ref, axis=1)

        rz12 = np.minimum(rank_at(1), r12)
        rz21 = np.minimum(rank_at(4), r21)
        vz = _parrott(Gz[0], Gz[1], Gz[4], rz12, rz21)
        if vz.max(initial=0.0) > best:
            best = float(vz.max())
            at = float(zeros[int(np.argmax(vz))])
    if not math.isfinite(hi):
        Dn = [x[None].astype(complex) for x in (pr.D11, pr.D12, pr.D21)]
        rd12 = np.linalg.matrix_rank(pr.D12) if pr.D12.size else 0
        rd21 = np.linalg.matrix_rank(pr.D21) if pr.D21.size else 0
        best = max(best, float(_parrott(*Dn, [rd12], [rd21])[0]))
    scale = float(np.abs(G[0]).max(initial=0.0))
    if best <= 1e-9 * max(scale, 1e-300):
        return 0.0, "trivial"
    where = f" (binding at the axis zero {at / (2 * math.pi):.4g} Hz)" if at else ""
    return best, "frequency-wise" + where


def _lower_band_dual(pr: _Problem, band_w, limits, wlo, whi):
    """A lower bound of the band H∞ objective under the limits, for every stabilising
    controller (weak duality of the frequency-wise relaxation): for a density ρ = 1/(ω2 − ω1)
    on the band, κ = min(objective rows, w), and λ >= 0,

        γ² >= ∫ρ·σ̄(T_z)² dω >= ∫ρ·‖T_z‖_F²/κ dω + Σ λ_i·((1/π)∫‖T_li‖_F² dω − β_i)
           >= ∫ min_X [ρ·‖T_z(X)‖²/κ + (1/π)·Σ λ_i·‖T_li(X)‖²] dω − Σ λ_i·β_i,

    with T(X) = P11 + P12·X·P21 and X ∈ C^{m×p} free at each ω (a weighted least-squares
    residual), β_i the squared gain bound of limit i (b²/E or b²). The dual function is
    concave in λ; it is maximised by L-BFGS-B with its exact gradient (any λ >= 0 gives a
    valid bound, so an early stop only loosens it). Returns the bound (0 without limits or
    a finite band)."""
    import scipy.optimize

    lo, hi = band_w
    if not limits or not (lo >= 0 and math.isfinite(hi)):
        return 0.0
    lam_all = np.linalg.eigvals(pr.A)
    wq, ww = _quadrature(1e-3 * wlo, 1e3 * whi, poles=lam_all, breaks=(lo, hi))
    inband = (wq >= lo) & (wq <= hi)
    rho = np.where(inband, 1.0 / (hi - lo), 0.0)
    G = pr.blocks(wq)
    F = len(wq)
    nzo, nw = G[0].shape[1], G[0].shape[2]
    kappa = min(nzo, nw)
    # X·P21 = (X·U·S)·V_rᴴ with P21 = U·S·Vᴴ: the same set with Z = X·U·S free, so P21 is
    # replaced by V_rᴴ (r = its normal rank, at most nw) — a far smaller least squares
    _, s21, Vh21 = np.linalg.svd(G[4], full_matrices=False)
    r21 = int(np.max(np.sum(s21 > 1e-8 * np.maximum(s21[:, :1], 1e-300), axis=1)))
    P21r = Vh21[:, :r21, :]
    # T rows in vec form: t (F, r·nw), M (F, r·nw, m·r21) for the objective and each limit
    ones = np.ones((F, 1))
    tz, Mz = _affine(G[0], G[1], P21r, ones)
    tl, Ml = [], []
    for i in range(len(limits)):
        t, M = _affine(G[2][:, i:i + 1], G[3][:, i:i + 1], P21r, ones)
        tl.append(t)
        Ml.append(M)
    beta = np.array([lim.gain_bound ** 2 for lim in limits])
    J0 = float(np.sum(ww * rho * np.sum(np.abs(tz) ** 2, axis=1)) / kappa)
    if J0 <= 0:
        return 0.0
    scale = J0 / beta

    def dual(mu):
        lam = mu * scale
        wz = np.sqrt(rho / kappa)[:, None]
        rows_t = [wz * tz] + [np.sqrt(li / math.pi) * t for li, t in zip(lam, tl,
                                                                        strict=True)]
        rows_M = [wz[:, :, None] * Mz] + [np.sqrt(li / math.pi) * M for li, M in
                                          zip(lam, Ml, strict=True)]
        t = np.concatenate(rows_t, axis=1)
        M = np.concatenate(rows_M, axis=1)
        U, sv, Vh = np.linalg.svd(M, full_matrices=False)
        keep = sv > 1e-10 * np.maximum(sv[:, :1], 1e-300)
        c = np.einsum("fri,fr->fi", U.conj(), t) * keep
        x = -np.einsum("fij,fi->fj", Vh.conj(), np.where(keep, c / np.where(keep, sv, 1.0),
                                                          0.0))
        resid = np.sum(np.abs(t) ** 2, axis=1) - np.sum(np.abs(c) ** 2, axis=1)
        val = float(np.sum(ww * np.maximum(resid, 0.0))) - float(lam @ beta)
        # gradient: (1/π)∫‖T_li(X*)‖² − β_i (envelope theorem), in μ units
        grad = np.array([float(np.sum(ww * np.sum(np.abs(t_ + np.einsum("frj,fj->fr", M_, x))
                                                  ** 2, axis=1)) / math.pi) - b
                         for t_, M_, b in zip(tl, Ml, beta, strict=True)]) * scale
        return -val / J0, -grad / J0

    res = scipy.optimize.minimize(dual, np.full(len(limits), 1.0), jac=True,
                                  method="L-BFGS-B", bounds=[(0.0, None)] * len(limits),
                                  options={"maxiter": 60, "ftol": 1e-9, "gtol": 1e-7})
    # any λ >= 0 gives a valid bound: the value at the last iterate is the one reported
    v = -float(dual(res.x)[0]) * J0
    return math.sqrt(max(v, 0.0))


def _lower_h2(P, nmeas, ncon, obj, limits, sf, nz, nw):
    """The Riccati optimum (with H2 limits: the Lagrangian at the engine's multipliers)."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (P.A, P.B, P.C, P.D))
    if not sf and np.any(D[nz:, nw:]):  # the controller knows its command: y − D22·u
        D = D.copy()
        D[nz:, nw:] = 0.0
    Pn = control.ss(A, B, C, D, states=P.state_labels, inputs=P.input_labels,
                    outputs=P.output_labels)
    h2lims = [lim for lim in limits if lim.kind == "h2"]
    dropped = len(h2lims) < len(limits)
    zn = list(P.output_labels[:nz])
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, _, norm, info = h2syn(Pn, nmeas, ncon, objective=obj, constraints=h2lims,
                                     state_feedback=sf or None, riccati="only")
    except (DesignError, ParameterError) as e:
        return 0.0, f"none: {e}"
    if not h2lims or not info.multipliers:
        kind = "riccati" + (", energy-to-peak limits dropped" if dropped else "")
        return float(norm), kind
    lam = info.multipliers
    # J_LQG(λ): the objective rows and √λ_i·l_i as one objective, no limits
    rows = [zn.index(z) for z in obj]
    extra, names = [], []
    for lim in h2lims:
        li = lam.get(lim.output, 0.0)
        if li > 0:
            extra.append((zn.index(lim.output), math.sqrt(li)))
            names.append(f"lagrange_{lim.output}")
    Cz = np.vstack([C[rows]] + [g * C[i:i + 1] for i, g in extra])
    Dz = np.vstack([D[rows]] + [g * D[i:i + 1] for i, g in extra])
    Pw = control.ss(A, B, np.vstack([Cz, C[nz:]]), np.vstack([Dz, D[nz:]]),
                    states=P.state_labels, inputs=P.input_labels,
                    outputs=list(obj) + names + list(P.output_labels[nz:]))
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, _, nl, _ = h2syn(Pw, nmeas, ncon, state_feedback=sf or None, riccati="only")
    except (DesignError, ParameterError) as e:
        return 0.0, f"none: the Lagrangian's Riccati design failed ({e})"
    dual = nl**2 - sum(lam.get(lim.output, 0.0) * lim.bound**2 for lim in h2lims)
    kind = "lagrangian" + (", energy-to-peak limits dropped" if dropped else "")
    return math.sqrt(max(dual, 0.0)), kind
