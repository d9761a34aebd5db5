"""The decision variables, the LMI builders and the controller reconstruction of the engine's
LMI algorithms (layer 6).

**One set of variables, two LMI families.** With the closed loop A_cl, B_cl, C_cl, D_cl and a
Lyapunov (or slack) matrix, every LMI is written in the linearised blocks

* state feedback (variables W, Y; K = Y·W⁻¹): AA = A·W + B2·Y, BB = B1, CC = C1·W + D12·Y,
  DD = D11, XX = W;
* output feedback, full order (the change of variables of Scherer, Gahinet & Chilali,
  IEEE TAC 42, 1997; variables X, Y, Â, B̂, Ĉ, D̂ and, in the dilated family, S):
  AA = [[A·X + B2·Ĉ, A + B2·D̂·C2], [Â, Y·A + B̂·C2]], BB = [[B1 + B2·D̂·D21], [Y·B1 + B̂·D21]],
  CC = [C1·X + D12·Ĉ, C1 + D12·D̂·C2], DD = D11 + D12·D̂·D21, XX = [[X, I], [S, Y]]
  (S = I and X, Y symmetric in the classic family).

**Classic** (:func:`classic_constraints`; one symmetric Lyapunov matrix shared by every
objective, the bounded-real and H2 lemmas): H∞ in the form ``form="gamma2"``
``[[He(AA + αXX), BB, CCᵀ], [*, −I, DDᵀ], [*, *, −γ²I]] ≺ 0, XX ≻ 0`` (minimise γ²) or
``form="symmetric"`` ``[[He(AA + αXX), BB, CCᵀ], [*, −γI, DDᵀ], [*, *, −γI]] ≺ 0`` (minimise
γ); H2 ``[[He(AA + αXX), BB], [*, −I]] ≺ 0, [[XX, CCᵀ], [*, Z]] ⪰ 0, DD = 0, min tr Z``. With
−I on the disturbances the H∞ storage function V has dV/dt <= wᵀw − zᵀz/γ², the very V the
limits' energy-to-peak bound needs (dV/dt <= wᵀw), whatever the objective's normalisation;
the symmetric form shares γ·V instead, so its optimum depends on the normalisation (the
classic algorithm's re-scaling moves it to γ_s = 1, where the two agree).

**Dilated** (:func:`dilated_constraints`; a Finsler slack with a fixed scalar σ, required by
the finite-frequency bound): the generalized KYP lemma (Iwasaki & Hara, IEEE TAC 50, 2005)
for ω in a band with Ψ = [[−1, jω_c], [−jω_c, −ω1ω2]] (low band abs(ω) <= ω_l:
[[−1, 0], [0, ω_l²]]; high band abs(ω) >= ω_h: [[1, 0], [0, −ω_h²]])::

    [[Ψ11·Q̂ − He(XX),  P̂ + Ψ12·Q̂ + AA − σ·XXᵀ,  BB,    0  ],
     [ *,              Ψ22·Q̂ + σ·He(AA),        σ·BB,  CCᵀ],
     [ *,               *,                      −γ²I,  DDᵀ],
     [ *,               *,                       *,    −I ]]  ≺ 0,   Q̂ ⪰ 0

(Q̂ = 0: the entire-frequency bound in the same structure), and, sharing the slack, stability
with margin α and energy-to-peak with a second scalar δ:
``[[−He(XX), P̂s + AA_α − δ·XXᵀ, BB], [*, δ·He(AA_α), δ·BB], [*, *, −I]] ≺ 0``, P̂s ≻ 0.

**Limits** (:class:`~ridebands.synthesis.OutputLimit`): a peak limit abs(z_i(t)) <= b for
every disturbance of energy ∫wᵀw <= E is ``[[XX, CC_iᵀ], [*, b²/E]] ⪰ 0`` (classic, with the
H2-type Lyapunov inequality) or ``[[b²/E, CC_i], [*, P̂s]] ⪰ 0`` (dilated), with DD_i = 0; an
H2 limit bounds the RMS of z_i for unit white noise by b.

**Controller reconstruction** (:func:`reconstruct`): factor S − Y·X = N·U by an SVD split
(N = U_σΣ^½, U = Σ^½V_σᵀ, both as well conditioned as the product allows), then D_K = D̂,
C_K = (Ĉ − D_K·C2·X)·U⁻¹, B_K = N⁻¹·(B̂ − Y·B2·D_K),
A_K = N⁻¹·(Â − Y·(A + B2·D_K·C2)·X − N·B_K·C2·X − Y·B2·C_K·U)·U⁻¹.
"""

from __future__ import annotations

import dataclasses
import math

import cvxpy as cp
import numpy as np

from ...errors import DesignError, ParameterError
from ..lmi import He
from .problem import Parts, Scale

__all__: list[str] = []  # internal, used by the engine's algorithms

EPS = 1e-7  # strictness of the LMIs in scaled units

# -- variables and the linearised blocks ----------------------------------------------------

class Vars:
    """Decision variables of state feedback (W, Y) or full-order output feedback
    (X, Y, S, Â, B̂, Ĉ, D̂), symmetric (classic) or general (dilated)."""

    def __init__(self, n, nu, ny, sf: bool, dilated: bool):
        self.n, self.nu, self.ny, self.sf, self.dilated = n, nu, ny, sf, dilated
        if sf:
            self.W = cp.Variable((n, n), symmetric=not dilated)
            self.Yk = cp.Variable((nu, n))
        else:
            self.X = cp.Variable((n, n), symmetric=not dilated)
            self.Y = cp.Variable((n, n), symmetric=not dilated)
            self.S = cp.Variable((n, n)) if dilated else None
            self.Ah = cp.Variable((n, n))
            self.Bh = cp.Variable((n, ny))
            self.Ch = cp.Variable((nu, n))
            self.Dh = cp.Variable((nu, ny))

    @property
    def size(self) -> int:
        return self.n if self.sf else 2 * self.n

    def XX(self):
        if self.sf:
            return self.W
        n = self.n
        S = self.S if self.dilated else np.eye(n)
        return cp.bmat([[self.X, np.eye(n)], [S, self.Y]])

    def AA(self, p: Parts):
        if self.sf:
            return p.A @ self.W + p.B2 @ self.Yk
        return cp.bmat([[p.A @ self.X + p.B2 @ self.Ch, p.A + p.B2 @ self.Dh @ p.C2],
                        [self.Ah, self.Y @ p.A + self.Bh @ p.C2]])

    def BB(self, p: Parts):
        if self.sf:
            return p.B1
        return cp.vstack([p.B1 + p.B2 @ self.Dh @ p.D21, self.Y @ p.B1 + self.Bh @ p.D21])

    def CC(self, C, D12):
        if self.sf:
            return C @ self.W + D12 @ self.Yk
        return cp.hstack([C @ self.X + D12 @ self.Ch, C + D12 @ self.Dh @ self._C2])

    def DD(self, D11, D12):
        if self.sf:
            return D11
        return D11 + D12 @ self.Dh @ self._D21

    def bind(self, p: Parts):
        self._C2, self._D21 = p.C2, p.D21
        return self


def mat(x):
    return x if isinstance(x, cp.Expression) else cp.Constant(np.asarray(x))


def zeros(r, c):
    return np.zeros((r, c))


# -- the LMIs -------------------------------------------------------------------------------

def classic_constraints(v: Vars, parts, limits, alpha, *, hinf=None, form="gamma2",
                        Zobj=None, Zlim=None):
    """LMIs of the classic family (module docstring): an H∞ objective ``hinf`` in the form
    ``form`` ("gamma2": ``hinf`` is γ², with −I, −γ²I; "symmetric": ``hinf`` is γ, with −γI,
    −γI), an H2 objective (``Zobj``), and the limits (peak; H2 with the slacks ``Zlim``), all
    with one Lyapunov matrix."""
    if form not in ("gamma2", "symmetric"):
        raise ParameterError("form", form, "'gamma2' or 'symmetric'")
    cons = []
    N = v.size
    XX = v.XX()
    cons.append(XX >> EPS * np.eye(N))
    for p in parts:
        v.bind(p)
        AA = v.AA(p) + alpha * XX
        BB = mat(v.BB(p))
        nw = p.B1.shape[1]
        if hinf is not None:
            CC = v.CC(p.C1, p.D12)
            DD = mat(v.DD(p.D11, p.D12))
            nz = p.C1.shape[0]
            a, b = (1.0, hinf) if form == "gamma2" else (hinf, hinf)
            M = cp.bmat([[He(AA), BB, CC.T],
                         [BB.T, -a * np.eye(nw), DD.T],
                         [CC, DD, -b * np.eye(nz)]])
            cons.append(M << -EPS * np.eye(N + nw + nz))
        if Zobj is not None or limits:
            L = cp.bmat([[He(AA), BB], [BB.T, -np.eye(nw)]])
            cons.append(L << -EPS * np.eye(N + nw))
        if Zobj is not None:
            CC = v.CC(p.C1, p.D12)
            cons.append(cp.bmat([[XX, CC.T], [CC, Zobj]]) >> 0)
            if not v.sf:  # D11 = 0 is required; the H2-optimal controller is strictly proper
                cons.append(v.Dh == 0)
        for i, lim in enumerate(limits):
            ci = v.CC(p.Cl[i:i + 1], p.Dl2[i:i + 1])
            zi = np.ones((1, 1)) if lim.kind == "peak" else Zlim[i]
            cons.append(cp.bmat([[XX, ci.T], [ci, zi]]) >> 0)
            if not v.sf:
                cons.append(v.DD(p.Dl1[i:i + 1], p.Dl2[i:i + 1]) == 0)
    if Zlim is not None:
        cons += [z << np.ones((1, 1)) for z, lim in zip(Zlim, limits, strict=True)
                 if lim.kind == "h2"]
    return cons


def limit_slacks(limits):
    return [cp.Variable((1, 1), symmetric=True) for _ in limits]


def psi(band_w):
    """Ψ of the generalized KYP lemma for a band (scaled rad/s): (ψ11, ψ12, ψ22)."""
    w1, w2 = band_w
    if w1 == 0:
        return (-1.0, 0.0, w2 * w2)
    if math.isinf(w2):
        return (1.0, 0.0, -w1 * w1)
    return (-1.0, 0.5j * (w1 + w2), -w1 * w2)


def dilated_constraints(v: Vars, parts, band_w, limits, alpha, g2, sigma, delta):
    cons = []
    N = v.size
    XX = v.XX()
    for p in parts:
        v.bind(p)
        AA = v.AA(p)
        BB = mat(v.BB(p))
        CC = v.CC(p.C1, p.D12)
        DD = mat(v.DD(p.D11, p.D12))
        nw, nz = p.B1.shape[1], p.C1.shape[0]
        Z = zeros
        if band_w is None:
            Pt = cp.Variable((N, N), symmetric=True)
            M11 = -He(XX)
            M12 = Pt + AA - sigma * XX.T
            M22 = sigma * He(AA)
            M = cp.bmat([[M11, M12, BB, Z(N, nz)],
                         [M12.T, M22, sigma * BB, CC.T],
                         [BB.T, sigma * BB.T, -g2 * np.eye(nw), DD.T],
                         [Z(nz, N), CC, DD, -np.eye(nz)]])
            cons.append(M << -EPS * np.eye(2 * N + nw + nz))
        else:
            p11, p12, p22 = psi(band_w)
            herm = isinstance(p12, complex) and p12 != 0
            Pt = cp.Variable((N, N), hermitian=True) if herm else cp.Variable((N, N),
                                                                               symmetric=True)
            Qt = cp.Variable((N, N), hermitian=True) if herm else cp.Variable((N, N),
                                                                               symmetric=True)
            M11 = p11 * Qt - He(XX)
            M12 = Pt + p12 * Qt + AA - sigma * XX.T if herm else Pt + AA - sigma * XX.T
            M22 = p22 * Qt + sigma * He(AA)
            M21 = M12.H if herm else M12.T
            M = cp.bmat([[M11, M12, BB, Z(N, nz)],
                         [M21, M22, sigma * BB, CC.T],
                         [BB.T, sigma * BB.T, -g2 * np.eye(nw), DD.T],
                         [Z(nz, N), CC, DD, -np.eye(nz)]])
            cons += [M << -EPS * np.eye(2 * N + nw + nz), Qt >> 0]
        # stability with margin and energy-to-peak, sharing the slack
        Ps = cp.Variable((N, N), symmetric=True)
        AAa = AA + alpha * XX
        L12 = Ps + AAa - delta * XX.T
        L = cp.bmat([[-He(XX), L12, BB],
                     [L12.T, delta * He(AAa), delta * BB],
                     [BB.T, delta * BB.T, -np.eye(nw)]])
        cons += [L << -EPS * np.eye(2 * N + nw), Ps >> EPS * np.eye(N)]
        for i, lim in enumerate(limits):
            if lim.kind != "peak":
                raise ParameterError("constraints", lim.output, "peak limits with a "
                                     "finite-frequency objective (the dilated family)")
            ci = v.CC(p.Cl[i:i + 1], p.Dl2[i:i + 1])
            cons.append(cp.bmat([[np.ones((1, 1)), ci], [ci.T, Ps]]) >> 0)
            if not v.sf:
                cons.append(v.DD(p.Dl1[i:i + 1], p.Dl2[i:i + 1]) == 0)
    return cons


# -- reconstruction -------------------------------------------------------------------------

def reconstruct(v: Vars, p: Parts):
    """Scaled controller matrices (A_K, B_K, C_K, D_K) (state feedback: D_K = K)."""
    if v.sf:
        W = v.W.value
        return None, None, None, v.Yk.value @ np.linalg.inv(W), {"cond_W": float(
            np.linalg.cond(W))}
    X, Y, Ah, Bh, Ch, Dh = (m.value for m in (v.X, v.Y, v.Ah, v.Bh, v.Ch, v.Dh))
    S = v.S.value if v.dilated else np.eye(v.n)
    Ur, s, Vt = np.linalg.svd(S - Y @ X)
    if s[-1] <= 1e-12 * max(s[0], 1e-300):
        raise DesignError("output-feedback reconstruction failed: S − Y·X is singular "
                          "(the certificate sits on the boundary); relax the bound slightly")
    N = Ur * np.sqrt(s)
    U = np.sqrt(s)[:, None] * Vt
    Ni, Ui = np.linalg.inv(N), np.linalg.inv(U)
    DK = Dh
    CK = (Ch - DK @ p.C2 @ X) @ Ui
    BK = Ni @ (Bh - Y @ p.B2 @ DK)
    AK = Ni @ (Ah - Y @ (p.A + p.B2 @ DK @ p.C2) @ X - N @ BK @ p.C2 @ X
               - Y @ p.B2 @ CK @ U) @ Ui
    return AK, BK, CK, DK, {"cond_N": float(np.linalg.cond(N)),
                            "cond_U": float(np.linalg.cond(U))}


def unscale_controller(AK, BK, CK, DK, sc: Scale, sf: bool):
    Su = np.diag(sc.Su)
    if sf:
        return None, None, None, Su @ DK @ np.diag(1 / sc.T)
    Syi = np.diag(1 / sc.Sy)
    return sc.ws * AK, sc.ws * BK @ Syi, Su @ CK, Su @ DK @ Syi

def project_dd(v: Vars, parts, limits) -> None:
    """Make the limited outputs' feedthrough exactly zero: the LMIs impose
    Dl1 + Dl2·D̂·D21 = 0 to the solver's tolerance, but an energy-to-peak (or H2) gain is
    infinite for any feedthrough at all, so D̂ is projected (least change, Frobenius) onto
    that affine set for every vertex."""
    if v.sf or not limits or v.Dh.value is None:
        return
    D0 = np.asarray(v.Dh.value, dtype=float)
    rows, rhs = [], []
    for p in parts:
        for i in range(len(limits)):
            # vec(Dl2_i·D̂·D21) = (D21ᵀ ⊗ Dl2_i)·vec(D̂) (column-major vec)
            rows.append(np.kron(p.D21.T, p.Dl2[i:i + 1]))
            rhs.append(-p.Dl1[i])
    M, b = np.vstack(rows), np.concatenate(rhs)
    x0 = D0.ravel(order="F")
    x = x0 - np.linalg.pinv(M) @ (M @ x0 - b)
    v.Dh.value = x.reshape(D0.shape, order="F")


def rescale(sc: Scale, v: Vars, gamma_s: float | None) -> Scale:
    """Refine the scaling from a solution: states so that the certificate's diagonal is
    balanced (output feedback: diag X = diag Y, as X ~ P⁻¹ and Y ~ P transform oppositely;
    state feedback: diag W = 1), the objective by the γ found (γ_s -> 1): the new scaling."""
    if v.sf:
        d = np.sqrt(np.clip(np.diag(v.W.value), 1e-300, None))
        t = d / np.exp(np.mean(np.log(d)))
    else:
        t = (np.clip(np.diag(v.X.value), 1e-300, None) /
             np.clip(np.diag(v.Y.value), 1e-300, None)) ** 0.25
    T = sc.T * 2.0 ** np.round(np.log2(t))
    g = sc.g * gamma_s if gamma_s is not None and gamma_s > 0 else sc.g
    return dataclasses.replace(sc, T=T, g=g)

