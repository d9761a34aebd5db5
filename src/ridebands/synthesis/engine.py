"""The plant-agnostic LMI synthesis engine (layer 6): H∞ (entire band or finite frequency) and
H2 state or output feedback with hard limits on named outputs, robust over vertex plants,
every result verified on the closed loop independently of its certificate.

Conventions (python-control's ``hinfsyn``): the generalized plant ``P`` is a named
``control.StateSpace`` whose last ``ncon`` inputs are the controls u (the others the
disturbances w) and whose last ``nmeas`` outputs are the measurements y (the others the
performance outputs z). The controller closes ``u = K·y`` (positive feedback, as
``control.hinfsyn`` and MATLAB's ``lft``). State feedback (``state_feedback=True``, or
measurements equal to the states without noise) returns a static gain on the states.

**Routes of a plain H∞ problem** (one plant, output feedback, the entire band, no limit, no
margin; ``family="auto"``): the two-Riccati γ-iteration with general D-terms
(:mod:`~ridebands.synthesis.hinf_riccati`, ``info.family == "riccati"``) when D12 and D21
have full rank and no imaginary-axis zero; otherwise (a singular problem) the elimination
LMIs' infimum and a Riccati controller of the ε-regularised plant
(:mod:`~ridebands.synthesis.elimination`, ``"elimination"``); the classic LMIs below when
both fail. ``info.lower_bound`` is the γ no controller reaches (the γ-iteration's infeasible
end, or the LMI infimum). A plant with D22 ≠ 0 is designed for the measurement y − D22·u and
the controller returned is K = K0·(I + D22·K0)⁻¹, verified on the original plant, on every
route and in :func:`h2syn`.

**One set of variables, two LMI families.** With the closed loop A_cl, B_cl, C_cl, D_cl and a
Lyapunov (or slack) matrix, every LMI below is written in the linearised blocks

* state feedback (variables W, Y; K = Y·W⁻¹): AA = A·W + B2·Y, BB = B1, CC = C1·W + D12·Y,
  DD = D11, XX = W;
* output feedback, full order (Scherer, Gahinet & Chilali 1997 change of variables;
  variables X, Y, Â, B̂, Ĉ, D̂ and, in the dilated family, S):
  AA = [[A·X + B2·Ĉ, A + B2·D̂·C2], [Â, Y·A + B̂·C2]], BB = [[B1 + B2·D̂·D21], [Y·B1 + B̂·D21]],
  CC = [C1·X + D12·Ĉ, C1 + D12·D̂·C2], DD = D11 + D12·D̂·D21, XX = [[X, I], [S, Y]]
  (S = I and X, Y symmetric in the classic family).

*Classic* (one symmetric Lyapunov matrix shared by every objective; exact for a single H∞ or
H2 objective): H∞ ``[[He(AA + αXX), BB, CCᵀ], [*, −I, DDᵀ], [*, *, −γ²I]] ≺ 0, XX ≻ 0``,
min γ²; H2 ``[[He(AA + αXX), BB], [*, −I]] ≺ 0, [[XX, CCᵀ], [*, Z]] ⪰ 0, DD = 0, min tr Z``.
With −I on the disturbances the H∞ storage function V has dV/dt <= wᵀw − zᵀz/γ², so the very
V the limits' energy-to-peak bound needs (dV/dt <= wᵀw), whatever the objective's
normalisation (z/g and γ/g are the same set by a congruence). The symmetric −γI, −γI shares
γ·V instead, which makes the optimum depend on the normalisation; the re-scaling loop moved
the normalisation to γ_s = 1, where the two forms agree, and did not always get there (the
quarter car's ``hinf-of``: γ 14.1 → 3.77 in six solves, still moving 2.7 % a solve, and 0.5 %
apart across solver tolerances; in this form 4.09 → 3.60, 0.09 % apart; docs/control.md).
Robust output feedback (its start and the V–K steps) keeps the symmetric form: with this one
there, the two-vertex quarter car of the tests failed (docs/control.md).

*Dilated* (Finsler slack, required by the finite-frequency bound; a fixed scalar σ per
solve, searched): the generalized KYP lemma (Iwasaki & Hara 2005) for ω in a band with
Ψ = [[−1, jω_c], [−jω_c, −ω1ω2]] (low band abs(ω) ≤ ω_l: [[−1, 0], [0, ω_l²]]; high band
abs(ω) ≥ ω_h: [[1, 0], [0, −ω_h²]])::

    [[Ψ11·Q̂ − He(XX),  P̂ + Ψ12·Q̂ + AA − σ·XXᵀ,  BB,    0  ],
     [ *,              Ψ22·Q̂ + σ·He(AA),        σ·BB,  CCᵀ],
     [ *,               *,                      −γ²I,  DDᵀ],
     [ *,               *,                       *,    −I ]]  ≺ 0,   Q̂ ⪰ 0

(Q̂ = 0: the entire-frequency bound in the same structure), and, sharing the slack, stability
with margin α and energy-to-peak with a second scalar δ:
``[[−He(XX), P̂s + AA_α − δ·XXᵀ, BB], [*, δ·He(AA_α), δ·BB], [*, *, −I]] ≺ 0``, P̂s ≻ 0.

**Limits** (:class:`OutputLimit`): a peak limit abs(z_i(t)) <= b for every disturbance of energy
∫wᵀw <= E is ``[[XX, CC_iᵀ], [*, b²/E]] ⪰ 0`` (classic, with the H2-type Lyapunov inequality)
or ``[[b²/E, CC_i], [*, P̂s]] ⪰ 0`` (dilated), with DD_i = 0; an H2 limit bounds the RMS of
z_i for unit white noise by b.

**Controller reconstruction**: factor S − Y·X = N·U by an SVD split (N = U_σΣ^½,
U = Σ^½V_σᵀ, both as well conditioned as the product allows), then D_K = D̂,
C_K = (Ĉ − D_K·C2·X)·U⁻¹, B_K = N⁻¹·(B̂ − Y·B2·D_K),
A_K = N⁻¹·(Â − Y·(A + B2·D_K·C2)·X − N·B_K·C2·X − Y·B2·C_K·U)·U⁻¹.

**Robust** over vertex plants P_1 … P_N (same signals): state feedback shares W and Y (a
common quadratic certificate; in the dilated family each vertex keeps its own P̂, Q̂ —
a parameter-dependent certificate), convex and valid on the whole polytope. Output feedback
alternates two convex steps (a V–K iteration): with the Lyapunov matrix fixed, the controller
matrices (A_K, B_K, C_K, D_K) enter every vertex's LMI affinely; with the controller fixed,
the common Lyapunov matrix and γ are an analysis LMI. What it guarantees: the returned
controller has one quadratic Lyapunov certificate for every vertex, so γ and the limits hold
on the whole polytope; the iteration is local (it starts from the nominal design).

**Scaling** (automatic): time by ω_s (the band centre, or the geometric mean of the plant's
mode frequencies), states by a diagonal balancing of [A, B; C], controls and measurements
channel by channel, the objective outputs by the open-loop (u = 0) norm on the band so that γ
is of order one, each limited output by its bound. Norms, bands, energies and margins are
mapped accordingly; the verification is done on the unscaled closed loop.

**Verification** (independent of the certificate): closed-loop eigenvalues (margin), the
objective norm on its band (:func:`ridebands.synthesis.norms.hinf_norm`, an exact Hamiltonian
test) or the H2 norm (Gramian), every limit from the Gramian. A verified value above the
certificate raises :class:`ridebands.DesignError`. The returned ``gamma`` (``norm``) *is* the
verified value; the certificate is ``info.certificate``.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Literal

import control
import cvxpy as cp
import numpy as np

from ..checks import check_band, check_int, check_positive, check_real
from ..errors import DesignError, ParameterError, ParameterTypeError
from .elimination import singular_route
from .hinf_riccati import riccati_hinf, shift_d22
from .lmi import FAST_OPTIONS, He, solve
from .norms import h2_norm, hinf_norm, max_real_eig, peak_gains

__all__ = ["OutputLimit", "SynthesisInfo", "hinfsyn", "h2syn", "closed_loop_of", "lft"]

_EPS = 1e-7  # strictness of the LMIs in scaled units
_RESCALES = 6  # at most this many solves while the scaling is refined
# the H∞ re-scaling has settled when γ moves by less than this between two solves: above
# Clarabel's own scatter at one scaling (1e-5 relative, seen as γ moving up and down once
# settled) and five times below the 0.5 % to which a certified bound must be reproducible
_HINF_SETTLED = 1e-3
# the classic family's nominal H∞ LMI: "gamma2" (−I, −γ²I, module docstring) or "symmetric"
# (−γI, −γI: the previous form, which robust output feedback keeps; the benchmark times both)
_CLASSIC_HINF = "gamma2"


@dataclass(frozen=True)
class OutputLimit:
    """A hard limit on a performance output of the generalized plant.

    Parameters
    ----------
    output : str
        Name of a performance output of P.
    bound : float
        The limit b (in the output's units; 1 for an output already normalised by its limit).
    kind : {"peak", "h2"}
        ``"peak"``: abs(z(t)) <= b for every disturbance of energy ∫wᵀw dt <= ``energy``
        (energy-to-peak, the generalized H2 norm); ``"h2"``: the RMS of z for unit-intensity
        white noise on every w is <= b.
    energy : float
        Disturbance energy E of a peak limit (units of w²·s).

    Examples
    --------
    >>> OutputLimit("stroke_f", 1.0, energy=0.01)
    OutputLimit(output='stroke_f', bound=1.0, kind='peak', energy=0.01)
    """

    output: str
    bound: float = 1.0
    kind: Literal["peak", "h2"] = "peak"
    energy: float = 1.0

    def __post_init__(self):
        if not isinstance(self.output, str):
            raise ParameterTypeError("OutputLimit.output", self.output, "an output name")
        object.__setattr__(self, "bound", check_positive("OutputLimit.bound", self.bound))
        if self.kind not in ("peak", "h2"):
            raise ParameterError("OutputLimit.kind", self.kind, "'peak' or 'h2'")
        object.__setattr__(self, "energy", check_positive("OutputLimit.energy", self.energy))

    @property
    def gain_bound(self) -> float:
        """The bound on the gain the LMI certifies: b/sqrt(E) (peak) or b (h2)."""
        return self.bound / math.sqrt(self.energy) if self.kind == "peak" else self.bound


@dataclass
class SynthesisInfo:
    """What a synthesis did: the certificate, the verified figures, the solver's statuses and
    times, the scaling and the diagnostics.

    Attributes
    ----------
    objective : str
        "hinf", "h2" or "ffhinf".
    certificate : float
        The bound the LMIs certify (γ, or the H2 norm).
    verified : float
        The closed-loop norm computed independently (the value returned as gamma/norm).
    band_hz : tuple or None
    state_feedback : bool
    family : str
        "classic" or "dilated".
    limits : dict
        Limit output → {"kind", "bound", "verified", "ratio"} (ratio = verified/bound <= 1).
    max_real_eig : float
        Of the closed loop, 1/s.
    solves : list of dict
        Every solve: status, time, iterations, captured warnings, and σ, δ where searched.
    scaling : dict
        Time scale (rad/s), objective normalisation and channel scales.
    time_s : float
        Wall time of the synthesis.
    diagnostics : list of str
    vertices : int
        Number of vertex plants (1 for a nominal design).
    vertex_norms : list of float
        The verified norm of each vertex's closed loop (robust designs).
    multipliers : dict
        The Riccati family's Lagrange multipliers of the active H2 limits (limit output →
        λ, in the objective's units per bound²).
    lower_bound : float
        The Riccati route of :func:`hinfsyn`: the largest γ its γ-iteration found not
        achievable (every controller has a norm above it), the optimality check of the
        verified γ; NaN for the LMI routes.

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
    ...                inputs=["w", "n", "u"], outputs=["z", "z_u", "y"])
    >>> K, CL, gamma, info = hinfsyn(P, 1, 1)
    >>> info.objective, abs(info.verified - gamma) < 1e-9
    ('hinf', True)
    """

    objective: str
    certificate: float
    verified: float
    band_hz: tuple | None
    state_feedback: bool
    family: str
    limits: dict = field(default_factory=dict)
    max_real_eig: float = math.nan
    solves: list = field(default_factory=list)
    scaling: dict = field(default_factory=dict)
    time_s: float = 0.0
    diagnostics: list = field(default_factory=list)
    vertices: int = 1
    vertex_norms: list = field(default_factory=list)
    multipliers: dict = field(default_factory=dict)
    lower_bound: float = math.nan

    @property
    def status(self) -> str:
        """Clarabel's status of the solve that gave the controller."""
        best = [s for s in self.solves if s.get("chosen")]
        return (best or self.solves or [{"status": "none"}])[-1]["status"]

    def to_dict(self) -> dict:
        """JSON-ready."""
        return {"objective": self.objective, "certificate": self.certificate,
                "verified": self.verified, "band_hz": list(self.band_hz) if self.band_hz
                else None, "state_feedback": self.state_feedback, "family": self.family,
                "limits": self.limits, "max_real_eig": self.max_real_eig,
                "status": self.status, "solves": self.solves, "scaling": self.scaling,
                "time_s": self.time_s, "diagnostics": list(self.diagnostics),
                "vertices": self.vertices, "vertex_norms": list(self.vertex_norms),
                "multipliers": dict(self.multipliers), "lower_bound": self.lower_bound}


# -- the plant ------------------------------------------------------------------------------

@dataclass
class _Parts:
    """Matrices of one vertex, partitioned; rows of C1/D1x are the objective outputs, rows of
    Cl/Dlx the limited outputs (unscaled)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    Cl: np.ndarray
    Dl1: np.ndarray
    Dl2: np.ndarray
    C2: np.ndarray
    D21: np.ndarray
    D22: np.ndarray


def _as_vertices(P) -> list[control.StateSpace]:
    plants = list(P) if isinstance(P, list | tuple) else [P]
    if not plants:
        raise ParameterError("P", P, "a generalized plant or a non-empty list of vertex plants")
    for i, p in enumerate(plants):
        if not isinstance(p, control.StateSpace) or not p.isctime():
            raise ParameterTypeError(f"P[{i}]" if len(plants) > 1 else "P", p,
                                     "a continuous control.StateSpace")
        for m, what in ((p.A, "A"), (p.B, "B"), (p.C, "C"), (p.D, "D")):
            if not np.all(np.isfinite(np.asarray(m, dtype=float))):
                raise ParameterError(f"P[{i}].{what}" if len(plants) > 1 else f"P.{what}",
                                     "NaN or inf entries", "a plant with finite matrices")
    first = plants[0]
    for i, p in enumerate(plants[1:], 1):
        if (list(p.input_labels) != list(first.input_labels)
                or list(p.output_labels) != list(first.output_labels)
                or p.nstates != first.nstates):
            raise ParameterError(f"P[{i}]", p.name, "vertex plants with the same inputs, "
                                 "outputs and number of states as P[0]")
    return plants


def _partition(P: control.StateSpace, nmeas: int, ncon: int, objective, limits):
    nz = P.noutputs - nmeas
    nw = P.ninputs - ncon
    if nz < 1 or nw < 1:
        raise ParameterError("nmeas, ncon", (nmeas, ncon), f"at most {P.noutputs - 1} "
                             f"measurements and {P.ninputs - 1} controls (P needs a "
                             "performance output and a disturbance)")
    zn = list(P.output_labels[:nz])
    for lim in limits:
        if lim.output not in zn:
            raise ParameterError("constraints", lim.output, "performance outputs of P: "
                                 + ", ".join(zn))
    limited = [lim.output for lim in limits]
    obj = [z for z in zn if z not in limited] if objective is None else list(objective)
    for z in obj:
        if z not in zn:
            raise ParameterError("objective", z, "performance outputs of P: " + ", ".join(zn))
    if not obj:
        raise ParameterError("objective", objective, "at least one performance output")
    return zn, obj, nz, nw


def _parts(P, nz, nw, obj, limited) -> _Parts:
    A, B, C, D = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    out = list(P.output_labels)
    io = [out.index(z) for z in obj]
    il = [out.index(z) for z in limited]
    return _Parts(A, B[:, :nw], B[:, nw:], C[io], D[io, :nw], D[io, nw:], C[il], D[il, :nw],
                  D[il, nw:], C[nz:], D[nz:, :nw], D[nz:, nw:])


def _uncontrollable(A, B, alpha):
    """Eigenvalues with Re λ >= −alpha that B cannot reach (PBH test)."""
    lam = np.linalg.eigvals(A)
    bad = []
    n = A.shape[0]
    for x in lam:
        if x.real >= -alpha:
            M = np.hstack([A - x * np.eye(n), B])
            s = np.linalg.svd(M, compute_uv=False)
            if s[-1] <= 1e-9 * max(s[0], 1.0):
                bad.append(complex(x))
    return bad


def _check_plant(p: _Parts, sf: bool, alpha: float, names, objective_kind: str,
                 singular_ok: bool = False):
    bad = _uncontrollable(p.A, p.B2, alpha)
    if bad:
        raise DesignError(f"(A, B2) is not stabilisable: the mode(s) {_fmt_eigs(bad)} cannot be "
                          "moved by the controls u" + (f" with the margin {alpha:g} 1/s" if
                                                      alpha > 0 else ""))
    if not sf:
        bad = _uncontrollable(p.A.T, p.C2.T, alpha)
        if bad:
            raise DesignError(f"(C2, A) is not detectable: the mode(s) {_fmt_eigs(bad)} are "
                              "not seen by the measurements y; measure more signals")
        if p.D21.size and np.linalg.matrix_rank(p.D21) < p.D21.shape[0] and not singular_ok:
            raise DesignError("D21 does not have full row rank: a measurement is free of "
                              "noise; add a noise input on every measurement (or use state "
                              "feedback)")
    D12 = np.vstack([p.D12, p.Dl2])
    if np.linalg.matrix_rank(D12) < D12.shape[1] and not (singular_ok and not sf):
        raise DesignError("D12 does not have full column rank: a control has no cost in "
                          "the performance or limited outputs; add a weight or a limit on "
                          + ", ".join(names["u"]))
    if objective_kind == "h2" and sf and np.any(p.D11 != 0):
        raise DesignError("the H2 objective has feedthrough D11 from w: its H2 norm is "
                          "infinite")


def _fmt_eigs(lams):
    return ", ".join(f"{x.real:.3g}{x.imag:+.3g}j" for x in lams[:4])


def _is_state_feedback(p: _Parts) -> bool:
    n = p.A.shape[0]
    return (p.C2.shape == (n, n) and np.allclose(p.C2, np.eye(n)) and not np.any(p.D21)
            and not np.any(p.D22))


# -- scaling --------------------------------------------------------------------------------

@dataclass
class _Scale:
    ws: float  # time scale, rad/s
    T: np.ndarray  # x = T·x_s (diagonal entries)
    Su: np.ndarray  # u = Su·u_s
    Sy: np.ndarray  # y = Sy·y_s
    g: float  # objective outputs divided by g

    def to_dict(self) -> dict:
        return {"time_scale_rad_s": self.ws, "objective_normalisation": self.g,
                "state_scale": self.T.tolist(), "control_scale": self.Su.tolist(),
                "measurement_scale": self.Sy.tolist()}


def _balance(A, B, C, iters: int = 8) -> np.ndarray:
    """Diagonal state scaling T equalising row norms of [A, B] and column norms of [A; C]
    (Osborne-type iteration, powers of two so that it is exact in floating point)."""
    n = A.shape[0]
    T = np.ones(n)
    for _ in range(iters):
        As = A * T[None, :] / T[:, None]
        Bs = B / T[:, None]
        Cs = C * T[None, :]
        r = np.sqrt(np.sum(As**2, axis=1) - np.diag(As) ** 2 + np.sum(Bs**2, axis=1) + 1e-300)
        c = np.sqrt(np.sum(As**2, axis=0) - np.diag(As) ** 2 + np.sum(Cs**2, axis=0) + 1e-300)
        f = np.sqrt(r / c)
        f = 2.0 ** np.round(np.log2(np.clip(f, 1e-12, 1e12)))
        if np.all(f == 1):
            break
        T = T * f
    return T


def _choose_scale(parts: list[_Parts], ws, g, limits, sf) -> _Scale:
    p = parts[0]
    Call = np.vstack([p.C1, p.Cl] + ([] if sf else [p.C2]))
    T = _balance(p.A / ws, np.hstack([p.B1, p.B2]) / ws, Call)
    Su = np.array([1.0 / max(np.linalg.norm(np.concatenate([p.B2[:, j] * (1 / T) / ws,
                                                               p.D12[:, j], p.Dl2[:, j]])),
                             1e-300) for j in range(p.B2.shape[1])])
    Su = 2.0 ** np.round(np.log2(Su))
    if sf:
        Sy = np.ones(0)
    else:
        Sy = np.array([max(np.linalg.norm(np.concatenate([p.C2[i] * T, p.D21[i]])), 1e-300)
                       for i in range(p.C2.shape[0])])
        Sy = 2.0 ** np.round(np.log2(Sy))
    return _Scale(ws, T, Su, Sy, g)


def _scaled(p: _Parts, sc: _Scale, limits) -> _Parts:
    T, Ti = np.diag(sc.T), np.diag(1 / sc.T)
    Su = np.diag(sc.Su)
    Syi = np.diag(1 / sc.Sy) if sc.Sy.size else np.zeros((0, 0))
    ws = sc.ws
    lim_scale = np.array([_limit_scale(lim, ws) for lim in limits]) if limits else np.zeros(0)
    Li = np.diag(1 / lim_scale) if limits else np.zeros((0, 0))
    return _Parts(
        A=Ti @ p.A @ T / ws, B1=Ti @ p.B1 / ws, B2=Ti @ p.B2 @ Su / ws,
        C1=p.C1 @ T / sc.g, D11=p.D11 / sc.g, D12=p.D12 @ Su / sc.g,
        Cl=Li @ p.Cl @ T if limits else p.Cl, Dl1=Li @ p.Dl1 if limits else p.Dl1,
        Dl2=Li @ p.Dl2 @ Su if limits else p.Dl2,
        C2=Syi @ p.C2 @ T if sc.Sy.size else p.C2, D21=Syi @ p.D21 if sc.Sy.size else p.D21,
        D22=Syi @ p.D22 @ Su if sc.Sy.size else p.D22)


def _limit_scale(lim: OutputLimit, ws: float) -> float:
    """Divide a limited output by this so that its scaled LMI bound is 1: for a peak limit
    the gain bound b/sqrt(E) (E in scaled time is ws·E: the gain scales by 1/sqrt(ws)), for
    an H2 limit b/sqrt(ws) (‖·‖₂² scales by 1/ws in scaled time)."""
    if lim.kind == "peak":
        return lim.bound / math.sqrt(lim.energy * ws)
    return lim.bound / math.sqrt(ws)


# -- variables and the linearised blocks ----------------------------------------------------

class _Vars:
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

    def AA(self, p: _Parts):
        if self.sf:
            return p.A @ self.W + p.B2 @ self.Yk
        return cp.bmat([[p.A @ self.X + p.B2 @ self.Ch, p.A + p.B2 @ self.Dh @ p.C2],
                        [self.Ah, self.Y @ p.A + self.Bh @ p.C2]])

    def BB(self, p: _Parts):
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

    def bind(self, p: _Parts):
        self._C2, self._D21 = p.C2, p.D21
        return self


def _mat(x):
    return x if isinstance(x, cp.Expression) else cp.Constant(np.asarray(x))


def _zeros(r, c):
    return np.zeros((r, c))


# -- the LMIs -------------------------------------------------------------------------------

def _classic_constraints(v: _Vars, parts, limits, alpha, *, gamma2=None, gamma=None,
                         Zobj=None, Zlim=None):
    """LMIs of the classic family: an H∞ objective (``gamma2`` = γ² with −I, −γ²I, or
    ``gamma`` with the symmetric −γI, −γI), an H2 objective (``Zobj``), and the limits (peak;
    H2 with the slacks ``Zlim``), all with one Lyapunov matrix."""
    cons = []
    N = v.size
    XX = v.XX()
    cons.append(XX >> _EPS * np.eye(N))
    for p in parts:
        v.bind(p)
        AA = v.AA(p) + alpha * XX
        BB = _mat(v.BB(p))
        nw = p.B1.shape[1]
        if gamma2 is not None or gamma is not None:
            CC = v.CC(p.C1, p.D12)
            DD = _mat(v.DD(p.D11, p.D12))
            nz = p.C1.shape[0]
            a, b = (1.0, gamma2) if gamma2 is not None else (gamma, gamma)
            M = cp.bmat([[He(AA), BB, CC.T],
                         [BB.T, -a * np.eye(nw), DD.T],
                         [CC, DD, -b * np.eye(nz)]])
            cons.append(M << -_EPS * np.eye(N + nw + nz))
        if Zobj is not None or limits:
            L = cp.bmat([[He(AA), BB], [BB.T, -np.eye(nw)]])
            cons.append(L << -_EPS * np.eye(N + nw))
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


def _limit_slacks(limits):
    return [cp.Variable((1, 1), symmetric=True) for _ in limits]


def _psi(band_w):
    """Ψ of the generalized KYP lemma for a band (scaled rad/s): (ψ11, ψ12, ψ22)."""
    w1, w2 = band_w
    if w1 == 0:
        return (-1.0, 0.0, w2 * w2)
    if math.isinf(w2):
        return (1.0, 0.0, -w1 * w1)
    return (-1.0, 0.5j * (w1 + w2), -w1 * w2)


def _dilated_constraints(v: _Vars, parts, band_w, limits, alpha, g2, sigma, delta):
    cons = []
    N = v.size
    XX = v.XX()
    for p in parts:
        v.bind(p)
        AA = v.AA(p)
        BB = _mat(v.BB(p))
        CC = v.CC(p.C1, p.D12)
        DD = _mat(v.DD(p.D11, p.D12))
        nw, nz = p.B1.shape[1], p.C1.shape[0]
        Z = _zeros
        if band_w is None:
            Pt = cp.Variable((N, N), symmetric=True)
            M11 = -He(XX)
            M12 = Pt + AA - sigma * XX.T
            M22 = sigma * He(AA)
            M = cp.bmat([[M11, M12, BB, Z(N, nz)],
                         [M12.T, M22, sigma * BB, CC.T],
                         [BB.T, sigma * BB.T, -g2 * np.eye(nw), DD.T],
                         [Z(nz, N), CC, DD, -np.eye(nz)]])
            cons.append(M << -_EPS * np.eye(2 * N + nw + nz))
        else:
            p11, p12, p22 = _psi(band_w)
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
            cons += [M << -_EPS * np.eye(2 * N + nw + nz), Qt >> 0]
        # stability with margin and energy-to-peak, sharing the slack
        Ps = cp.Variable((N, N), symmetric=True)
        AAa = AA + alpha * XX
        L12 = Ps + AAa - delta * XX.T
        L = cp.bmat([[-He(XX), L12, BB],
                     [L12.T, delta * He(AAa), delta * BB],
                     [BB.T, delta * BB.T, -np.eye(nw)]])
        cons += [L << -_EPS * np.eye(2 * N + nw), Ps >> _EPS * np.eye(N)]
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

def _controller(v: _Vars, p: _Parts):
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


def _unscale_controller(AK, BK, CK, DK, sc: _Scale, sf: bool):
    Su = np.diag(sc.Su)
    if sf:
        return None, None, None, Su @ DK @ np.diag(1 / sc.T)
    Syi = np.diag(1 / sc.Sy)
    return sc.ws * AK, sc.ws * BK @ Syi, Su @ CK, Su @ DK @ Syi


# -- closing the loop -----------------------------------------------------------------------

def lft(P: control.StateSpace, K: control.StateSpace, nmeas: int, ncon: int,
        name: str = "closed_loop") -> control.StateSpace:
    """The closed loop of P with u = K·y (positive feedback) as a named StateSpace: inputs w,
    outputs z, states P's then K's. Built by python-control's ``StateSpace.lft`` (the
    Redheffer star product; ``control.interconnect`` gives the same loop 15× slower) and
    checked against the algebra.

    Parameters
    ----------
    P : control.StateSpace
    K : control.StateSpace
        Inputs: the measurements (names of P's last ``nmeas`` outputs); outputs: the controls.
    nmeas, ncon : int
    name : str

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0, 0], [0, 0]],
    ...                inputs=["w", "u"], outputs=["z", "y"])
    >>> K = control.ss([], [], [], [[-2.0]], inputs=["y"], outputs=["u"])
    >>> lft(P, K, 1, 1).A
    array([[-3.]])
    """
    nz = P.noutputs - nmeas
    nw = P.ninputs - ncon
    Kn = control.ss(K.A, K.B, K.C, K.D)
    star = control.ss(P.A, P.B, P.C, P.D).lft(Kn, nu=ncon, ny=nmeas)
    states = [f"P_{x}" for x in P.state_labels] + [f"K_{x}" for x in K.state_labels]
    cl = control.ss(star.A, star.B, star.C, star.D, states=states[:star.nstates],
                    inputs=list(P.input_labels[:nw]), outputs=list(P.output_labels[:nz]),
                    name=name)
    # algebra: with D22 = 0, A_cl = [[A + B2·D_K·C2, B2·C_K], [B_K·C2, A_K]]
    A, B, C, D = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    B2, C2, D22 = B[:, nw:], C[nz:], D[nz:, nw:]
    AK, BK, CK, DK = (np.asarray(m, dtype=float).reshape(s) for m, s in zip(
        (K.A, K.B, K.C, K.D), ((K.nstates, K.nstates), (K.nstates, nmeas), (ncon, K.nstates),
                               (ncon, nmeas)), strict=True))
    F = np.linalg.inv(np.eye(ncon) - DK @ D22)
    Acl = np.block([[A + B2 @ F @ DK @ C2, B2 @ F @ CK],
                    [BK @ (np.eye(nmeas) + D22 @ F @ DK) @ C2, AK + BK @ D22 @ F @ CK]])
    ref = Acl if K.nstates else Acl[:A.shape[0], :A.shape[0]]
    got = np.asarray(cl.A)
    if got.shape != ref.shape or not np.allclose(got, ref, rtol=1e-9,
                                                 atol=1e-9 * max(np.abs(ref).max(), 1.0)):
        raise DesignError("the closed loop from control's StateSpace.lft disagrees with "
                          "the algebra of u = K·y")
    return cl


def closed_loop_of(P, K, nmeas, ncon, name="closed_loop"):
    """:func:`lft` for a plant or a list of vertex plants (a list of closed loops).

    Parameters
    ----------
    P : control.StateSpace or list
    K : control.StateSpace
    nmeas, ncon : int
    name : str

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]],
    ...                inputs=["w", "u"], outputs=["z", "y"])
    >>> K = control.ss([], [], [], [[-1.0]])
    >>> CL = closed_loop_of(P, K, 1, 1)
    >>> CL.poles().real.round(6).tolist()   # u = −y: ẋ = −2x + w
    [-2.0]
    """
    if isinstance(P, list | tuple):
        return [lft(p, K, nmeas, ncon, f"{name}_{i}") for i, p in enumerate(P)]
    return lft(P, K, nmeas, ncon, name)


# -- the drivers ----------------------------------------------------------------------------

def _setup(P, nmeas, ncon, objective, constraints, state_feedback, margin, kind,
           singular_ok=False):
    plants = _as_vertices(P)
    from ..checks import check_int

    nmeas = check_int("nmeas", nmeas, minimum=0)
    ncon = check_int("ncon", ncon, minimum=1)
    if nmeas == 0 and not state_feedback:
        raise ParameterError("nmeas", nmeas, "at least 1 measurement for output feedback "
                             "(nmeas = 0 only with state_feedback=True)")
    if isinstance(constraints, OutputLimit) or not isinstance(constraints, list | tuple):
        raise ParameterTypeError("constraints", constraints,
                                 "a list or tuple of OutputLimit (one limit: [limit])")
    limits = tuple(constraints)
    for lim in limits:
        if not isinstance(lim, OutputLimit):
            raise ParameterTypeError("constraints", lim, "ridebands.synthesis.OutputLimit items")
    zn, obj, nz, nw = _partition(plants[0], nmeas, ncon, objective, limits)
    limited = [lim.output for lim in limits]
    parts = [_parts(p, nz, nw, obj, limited) for p in plants]
    sf_auto = nmeas > 0 and _is_state_feedback(parts[0])
    sf = bool(state_feedback) if state_feedback is not None else sf_auto
    if sf and not sf_auto:  # u = K·x regardless of the measurement rows
        n = parts[0].A.shape[0]
        for p in parts:
            p.C2, p.D21, p.D22 = np.eye(n), np.zeros((n, nw)), np.zeros((n, ncon))
    alpha = check_real("margin", margin, minimum=0.0)
    names = {"u": list(plants[0].input_labels[nw:]), "y": list(plants[0].output_labels[nz:]),
             "x": list(plants[0].state_labels)}
    for p in parts:
        _check_plant(p, sf, alpha, names, kind, singular_ok)
    if not sf and any(np.any(p.D22) for p in parts):
        # loop shift (hinf_riccati.shift_d22): design for y − D22·u, K = K0·(I + D22·K0)⁻¹
        if any(not np.array_equal(p.D22, parts[0].D22) for p in parts):
            raise ParameterError("P", "vertices with different D22", "vertex plants with "
                                 "the same feedthrough D22 from the controls to the "
                                 "measurements (one controller cannot shift several)")
        names["D22"] = parts[0].D22.copy()
        for p in parts:
            p.D22 = np.zeros_like(p.D22)
    return plants, parts, limits, obj, nz, nw, sf, alpha, names


def _time_scale(parts, band_hz, time_scale):
    if time_scale is not None:
        return check_positive("time_scale", time_scale)
    if band_hz is not None:
        lo, hi = band_hz
        if lo > 0 and math.isfinite(hi):
            return 2 * math.pi * 0.5 * (lo + hi)
        return 2 * math.pi * (hi if lo == 0 else lo)
    lam = np.abs(np.linalg.eigvals(parts[0].A))
    lam = lam[lam > 1e-9 * max(lam.max(initial=0.0), 1e-300)]
    return float(np.exp(np.mean(np.log(lam)))) if lam.size else 1.0


def _normalisation(plants, nw, obj, band_hz, normalize) -> float:
    """Open-loop (u = 0) norm of w → objective on the band, when the open loop is stable."""
    if not normalize:
        return 1.0
    ol = plants[0][obj, list(plants[0].input_labels[:nw])]
    if np.asarray(ol.A).size and max_real_eig(ol.A) >= 0:
        return 1.0
    g = hinf_norm(ol, band_hz=band_hz)
    return g if math.isfinite(g) and g > 0 else 1.0


def _verify(plants, K, nmeas, ncon, obj, limits, band_hz, kind, certificate, alpha, info,
            name):
    cls = [lft(p, K, nmeas, ncon, name) for p in plants]
    worst_re = max(max_real_eig(c.A) for c in cls)
    info.max_real_eig = worst_re
    if worst_re > -alpha * (1 - 1e-6) - 1e-12:
        advice = ("relax the limits or the band" if limits or band_hz is not None or alpha
                  else "the solver's result is not trustworthy (no limit, band or margin "
                  "was asked for)")
        raise DesignError(f"the closed loop is not stable with the margin: max Re λ = "
                          f"{worst_re:.3g} 1/s (required <= {-alpha:g}); {advice}")
    wn = list(plants[0].input_labels[:plants[0].ninputs - ncon])
    norms = []
    for c in cls:
        if kind == "h2":
            norms.append(h2_norm(c, inputs=wn, outputs=obj))
        else:
            norms.append(hinf_norm(c, band_hz=band_hz, inputs=wn, outputs=obj))
    info.vertex_norms = norms
    verified = max(norms)
    for lim in limits:
        vals = []
        for c in cls:
            if lim.kind == "peak":
                g = peak_gains(c, inputs=wn, outputs=[lim.output])[lim.output]
                vals.append(g * math.sqrt(lim.energy))
            else:
                vals.append(h2_norm(c, inputs=wn, outputs=[lim.output]))
        v = max(vals)
        info.limits[lim.output] = {"kind": lim.kind, "bound": lim.bound, "verified": v,
                                   "ratio": v / lim.bound}
        if v > lim.bound * (1 + 1e-4):
            raise DesignError(f"the limit on {lim.output} is certified but the closed loop "
                              f"reaches {v:.4g} > {lim.bound:.4g}: the solver result is not "
                              "trustworthy")
    if verified > certificate * (1 + 2e-3) + 1e-12:
        raise DesignError(f"the closed-loop {('H2' if kind == 'h2' else 'H∞')} norm "
                          f"{verified:.5g} exceeds the certified {certificate:.5g}: the "
                          "solver result is not trustworthy")
    info.verified = verified
    return cls, verified


def _controller_system(AK, BK, CK, DK, names, sf, name="K"):
    if sf:
        return control.ss(np.zeros((0, 0)), np.zeros((0, len(names["x"]))),
                          np.zeros((DK.shape[0], 0)), DK, inputs=names["x"],
                          outputs=names["u"], name=name)
    if names.get("D22") is not None:  # designed for D22 = 0: shift the loop back
        AK, BK, CK, DK = shift_d22(AK, BK, CK, DK, names["D22"])
    n = AK.shape[0]
    return control.ss(AK, BK, CK, DK, states=[f"xk{i + 1}" for i in range(n)],
                      inputs=names["y"], outputs=names["u"], name=name)


def _state_feedback_plants(plants, nz, nw, sf, names):
    """For state feedback, the plants whose measurements are the states (y = x)."""
    if not sf:
        return plants
    out = []
    for p in plants:
        A, B, C, D = (np.asarray(m) for m in (p.A, p.B, p.C, p.D))
        n = A.shape[0]
        out.append(control.ss(A, B, np.vstack([C[:nz], np.eye(n)]),
                              np.vstack([D[:nz], np.zeros((n, B.shape[1]))]),
                              states=p.state_labels, inputs=p.input_labels,
                              outputs=list(p.output_labels[:nz]) + [f"x:{s}" for s in
                                                                    names["x"]],
                              name=p.name))
    return out


def hinfsyn(P, nmeas: int, ncon: int, *, band_hz=None, objective=None, constraints=(),
            state_feedback: bool | None = None, margin: float = 0.0,
            family: Literal["auto", "classic", "dilated"] = "auto",
            time_scale: float | None = None, normalize: bool = True, search: dict | None = None,
            conditioning: float = 2e-3, name: str = "K"):
    """H∞ (entire-frequency or finite-frequency) synthesis by LMIs, verified.

    Parameters
    ----------
    P : control.StateSpace or list of control.StateSpace
        Generalized plant (last ``ncon`` inputs are controls, last ``nmeas`` outputs
        measurements), or vertex plants with the same signals for a robust design.
    nmeas, ncon : int
        Numbers of measurements and controls.
    band_hz : (float, float), optional
        Finite-frequency band [f1, f2] in Hz (f1 = 0: a low band; f2 = inf: a high band),
        by the generalized KYP lemma; the entire frequency range by default.
    objective : list of str, optional
        Performance outputs in the H∞ objective (default: every performance output without a
        limit).
    constraints : sequence of OutputLimit
        Hard limits on performance outputs.
    state_feedback : bool, optional
        Static feedback of P's states (default: when the measurements are the states,
        noise-free).
    margin : float
        Required stability margin: closed-loop Re λ <= −margin, 1/s.
    family : {"auto", "riccati", "classic", "dilated"}
        Route: "riccati" is the two-Riccati γ-iteration (one plant, output feedback, the
        entire band, no limit, no margin; D12, D21 of full rank and no imaginary-axis zeros:
        :mod:`ridebands.synthesis.hinf_riccati`); "classic" and "dilated" the LMI families
        (module docstring). "auto" takes the Riccati route where it applies and falls back
        to the LMIs (the reason in ``info.diagnostics``), classic for the entire band and
        dilated for a finite band. ``info.family`` is the route taken.
    time_scale : float, optional
        ω_s, rad/s (default: the band centre, or the plant's mean mode frequency).
    normalize : bool
        Divide the objective by its open-loop norm so that γ is of order one.
    search : dict, optional
        Dilated family: ``sigmas``, ``deltas`` (start grids, default (1, 3) and (1,)) and
        ``budget`` (solves, default 8) of the pattern search on σ and δ.
    conditioning : float
        In [0, 1]. Classic output feedback: the controller is taken at
        γ = (1 + conditioning)·γ_opt with the most interior certificate, which keeps it well
        conditioned; the Riccati route: the central controller at that γ.
    name : str
        Name of the controller system.

    Returns
    -------
    K : control.StateSpace
        The controller u = K·y (static, on the states, for state feedback), named signals.
    CL : control.StateSpace or list
        The closed loop w → z (a list for vertex plants).
    gamma : float
        The closed-loop H∞ norm of w → objective on the band, verified.
    info : SynthesisInfo

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0, 1.0], [0.0, -2.0]], [[1.0, 0.0], [0.0, 1.0]],
    ...                [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    ...                [[0, 0], [0, 1.0], [0, 0], [0, 0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "x1", "x2"])
    >>> K, CL, gamma, info = hinfsyn(P, 2, 1)
    >>> info.state_feedback, bool(gamma <= info.certificate)
    (True, True)
    """
    t0 = time.perf_counter()
    nmeas, ncon = check_int("nmeas", nmeas, minimum=0), check_int("ncon", ncon, minimum=1)
    band = None if band_hz is None else check_band("band_hz", band_hz, allow_edges=True)
    conditioning = check_real("conditioning", conditioning, minimum=0.0, maximum=1.0)
    if family not in ("auto", "riccati", "elimination", "classic", "dilated"):
        raise ParameterError("family", family, "'auto', 'riccati', 'elimination', 'classic' "
                             "or 'dilated'")
    if search is not None:
        if not isinstance(search, dict):
            raise ParameterTypeError("search", search, "a dict")
        unknown = sorted(set(search) - {"sigmas", "deltas", "budget"})
        if unknown:
            raise ParameterError("search", unknown[0], "the keys 'sigmas', 'deltas', "
                                 "'budget'")
    # singular D12, D21 only where the elimination LMIs can take them
    singular_ok = (band is None and not constraints and not isinstance(P, list | tuple)
                   and margin == 0 and family in ("auto", "elimination"))
    plants, parts, limits, obj, nz, nw, sf, alpha, names = _setup(
        P, nmeas, ncon, objective, constraints, state_feedback, margin, "hinf", singular_ok)
    plain = band is None and not limits and len(plants) == 1 and not sf and alpha == 0
    if family in ("riccati", "elimination") and not plain:
        raise ParameterError("family", family, "'auto', 'classic' or 'dilated' (the Riccati "
                             "and elimination routes are for one plant, output feedback, the "
                             "entire band, no limit and no margin)")
    fam = family if family != "auto" else ("classic" if band is None else "dilated")
    if band is not None and fam == "classic":
        raise ParameterError("family", family, "'dilated' (or 'auto') for a finite band")
    if search and fam != "dilated":
        raise ParameterError("search", search, "None: the σ, δ search is the dilated "
                             "family's (a finite band)")
    ws = _time_scale(parts, band, time_scale)
    g = _normalisation(plants, nw, obj, band, normalize)
    sc = _choose_scale(parts, ws, g, limits, sf)
    info = SynthesisInfo("ffhinf" if band else "hinf", math.nan, math.nan, band, sf, fam,
                         vertices=len(plants))
    robust_of = len(plants) > 1 and not sf

    def finish(AK, BK, CK, DK, cert, diag, g):
        info.diagnostics.append(", ".join(f"{k} = {v:.3g}" for k, v in diag.items()
                                          if isinstance(v, float | int)))
        info.lower_bound *= g
        info.scaling = sc.to_dict()
        AK, BK, CK, DK = _unscale_controller(AK, BK, CK, DK, sc, sf)
        K = _controller_system(AK, BK, CK, DK, names, sf, name)
        info.certificate = cert * g
        cplants = _state_feedback_plants(plants, nz, nw, sf, names)
        ny = len(names["x"]) if sf else nmeas
        cls, gamma = _verify(cplants, K, ny, ncon, obj, limits, band, "hinf",
                             info.certificate, alpha, info, "closed_loop")
        if math.isfinite(info.lower_bound):
            info.diagnostics.append(
                f"optimality: γ > {info.lower_bound:.6g} for every controller ("
                + ("the γ-iteration found it infeasible" if info.family == "riccati" else
                   "the elimination LMIs' infimum, to the solver's accuracy")
                + f"); the verified γ {gamma:.6g} is "
                f"{100 * (gamma / info.lower_bound - 1):.3g} % above it"
                if info.lower_bound > 0 else "optimality: the lower bound of γ is 0")
        info.time_s = time.perf_counter() - t0
        return K, (cls if len(cls) > 1 else cls[0]), gamma, info

    if plain and family in ("auto", "riccati"):
        # the central controller at γ·(1 + c); a larger c if the verification refuses it
        bracket = None
        for c in sorted({conditioning, max(5 * conditioning, 0.01), 0.03, 0.1}):
            fast = _riccati_hinf_route(parts[0], sc, c, info, bracket)
            if isinstance(fast, str):
                break
            bracket = fast[-1]["bracket"]
            try:
                return finish(*fast, g)
            except DesignError as e:
                fast = f"the verification refused the central controller ({e})"
                info.diagnostics.append(f"the central controller at γ·(1 + {c:g}) was "
                                        f"refused by the verification ({e})")
                info.lower_bound, info.certificate = math.nan, math.nan
                info.limits = {}
        if family == "riccati":
            raise DesignError(f"H∞ by the Riccati route: {fast}")
        info.diagnostics.append(f"Riccati route not taken: {fast}; LMIs")
    if plain and family in ("auto", "elimination"):
        try:
            return _singular_route(parts[0], sc, conditioning, info, finish, g)
        except DesignError as e:
            if family == "elimination":
                raise DesignError(f"H∞ by the elimination LMIs: {e}") from None
            info.diagnostics.append(f"elimination LMIs failed ({e}); the classic LMIs")
            info.solves = [dict(x, chosen=False) for x in info.solves]
            info.lower_bound = math.nan
        info.family = fam
    if fam == "classic":
        AK, BK, CK, DK, cert, diag, sparts = _classic_hinf(
            parts, limits, alpha / ws, sf, info, conditioning, robust_of, sc,
            lambda: [_scaled(p, sc, limits) for p in parts])
        g = sc.g  # the objective normalisation the final solve used
    else:
        sparts = [_scaled(p, sc, limits) for p in parts]
        band_w = None if band is None else (2 * math.pi * band[0] / ws,
                                            2 * math.pi * band[1] / ws)
        if robust_of:
            raise ParameterError("P", "vertices", "one plant for finite-frequency output "
                                 "feedback (robust output feedback uses the classic family)")
        AK, BK, CK, DK, cert, diag = _dilated_hinf(sparts, band_w, limits, alpha / ws, sf,
                                                    info, search or {})
    return finish(AK, BK, CK, DK, cert, diag, g)


def _singular_route(p: _Parts, sc: _Scale, conditioning, info, finish, g):
    """Singular problems: synthesis.elimination.singular_route on the scaled plant."""
    sp = _scaled(p, sc, ())
    return singular_route((sp.A, sp.B1, sp.B2, sp.C1, sp.D11, sp.D12, sp.C2, sp.D21),
                          conditioning, info, finish, g)


def _riccati_hinf_route(p: _Parts, sc: _Scale, conditioning, info, bracket=None):
    """The two-Riccati γ-iteration (hinf_riccati) on the scaled plant: the scaled controller,
    certificate and diagnostics, or the reason the route does not apply."""
    sp = _scaled(p, sc, ())
    t = time.perf_counter()
    got = riccati_hinf(sp.A, sp.B1, sp.B2, sp.C1, sp.D11, sp.D12, sp.C2, sp.D21,
                       conditioning=conditioning, bracket=bracket)
    if isinstance(got, str):
        return got
    AK, BK, CK, DK, gk, lo, diag = got
    info.family = "riccati"
    info.lower_bound = lo
    info.solves.append({"step": "riccati", "solver": "scipy.linalg.solve_continuous_are",
                        "status": "solved", "time_s": time.perf_counter() - t,
                        "chosen": True, "evaluations": diag["riccati_tests"]})
    return AK, BK, CK, DK, gk, diag


def h2syn(P, nmeas: int, ncon: int, *, objective=None, constraints=(),
          state_feedback: bool | None = None, margin: float = 0.0,
          time_scale: float | None = None, conditioning: float = 1e-3, riccati=True,
          name: str = "K"):
    """H2 (LQG-optimal) synthesis by LMIs, verified: state feedback (LQR) or full-order output
    feedback, with hard limits and over vertex plants.

    Parameters
    ----------
    P : control.StateSpace or list of control.StateSpace
        Generalized plant (python-control's convention, see :func:`hinfsyn`).
    nmeas, ncon : int
    objective : list of str, optional
        Performance outputs whose H2 norm is minimised (default: all without a limit).
    constraints : sequence of OutputLimit
    state_feedback : bool, optional
    margin : float
        Stability margin, 1/s.
    time_scale : float, optional
        ω_s, rad/s.
    conditioning : float
        Output feedback: the controller is taken with an H2 certificate (1 + conditioning)
        above the optimum, from the most interior certificate (a well-conditioned controller).
    riccati : bool or "only"
        One plant: first solve by Riccati equations — the LQR (state feedback) or LQG
        (output feedback), with the H2 limits by Lagrange multipliers and the margin by
        shifted equations (docs/control.md) — the optimum over every stabilising controller
        (``info.family`` is ``"riccati"``); where that path does not apply (energy-to-peak
        limits, vertex plants, D11 or D22, a failed search) the LMIs are solved. False: always
        the LMIs. "only": never the LMIs (a ``DesignError`` names why the Riccati path
        failed) — for callers that try many candidates.
    name : str

    Returns
    -------
    K : control.StateSpace
    CL : control.StateSpace or list
    norm : float
        Verified closed-loop H2 norm of w → objective.
    info : SynthesisInfo

    Examples
    --------
    >>> import control
    >>> P = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]],
    ...                [[1.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
    ...                [[0, 0], [0, 1.0], [0, 0], [0, 0]],
    ...                inputs=["w", "u"], outputs=["z", "zu", "x1", "x2"])
    >>> K, CL, norm, info = h2syn(P, 2, 1)
    >>> Klqr, _, _ = control.lqr([[0, 1], [0, 0]], [[0], [1]], [[1, 0], [0, 0]], [[1]])
    >>> bool(abs(K.D + Klqr).max() < 1e-4)
    True
    """
    t0 = time.perf_counter()
    nmeas, ncon = check_int("nmeas", nmeas, minimum=0), check_int("ncon", ncon, minimum=1)
    if not (riccati is True or riccati is False or riccati == "only"):
        raise ParameterError("riccati", riccati, "True, False or 'only'")
    conditioning = check_real("conditioning", conditioning, minimum=0.0, maximum=1.0)
    plants, parts, limits, obj, nz, nw, sf, alpha, names = _setup(
        P, nmeas, ncon, objective, constraints, state_feedback, margin, "h2")
    if not sf:
        _h2_feedthrough(parts[0], obj, names)
    if riccati and len(plants) == 1:
        fast = _riccati_h2(plants, parts[0], nmeas, ncon, obj, limits, alpha, names, name, t0,
                           sf, nz, nw)
        if not isinstance(fast, str):
            return fast
        if riccati == "only":
            raise DesignError(f"H2 by Riccati equations: {fast}")
        why = f"Riccati path not taken: {fast}; LMIs"
    else:
        why = None
    ws = _time_scale(parts, None, time_scale)
    sc = _choose_scale(parts, ws, 1.0, limits, sf)
    info = SynthesisInfo("h2", math.nan, math.nan, None, sf, "classic", vertices=len(plants))
    if why:
        info.diagnostics.append(why)
    if len(plants) > 1 and not sf:
        sparts = [_scaled(p, sc, limits) for p in parts]
        AK, BK, CK, DK, cert2, diag = _robust_of(sparts, limits, alpha / ws, info, "h2")
    else:
        previous = math.inf
        for it in range(_RESCALES):  # re-scale from each solution until the optimum settles
            sparts = [_scaled(p, sc, limits) for p in parts]
            v = _Vars(parts[0].A.shape[0], parts[0].B2.shape[1], parts[0].C2.shape[0], sf,
                      False)
            nzo = parts[0].C1.shape[0]
            Z = cp.Variable((nzo, nzo), symmetric=True)
            cons = _classic_constraints(v, sparts, limits, alpha / ws, Zobj=Z,
                                        Zlim=_limit_slacks(limits))
            prob = cp.Problem(cp.Minimize(cp.trace(Z)), cons)
            try:
                res = solve(prob, "H2 LMI", "no feasible point")
            except DesignError as e:
                culprits = _blocking_limits(lambda pp, lims: _classic_feasible(
                    pp, lims, alpha / ws, sf, "h2"), limits, sparts)
                msg = _relax_message(culprits, "or the margin", limits, alpha)
                raise DesignError(f"{e}; {msg}") \
                    from None
            tr = max(float(prob.value), 1e-300)
            info.solves.append({**res.to_dict(), "step": "scaling", "iteration": it})
            value = tr * sc.g**2
            if (math.isfinite(previous) and abs(value - previous) <= 2e-5 * previous) \
                    or it == _RESCALES - 1:
                break  # the scaling of this last solve is the one the controller uses
            previous = value
            _rescale(sc, v, math.sqrt(tr))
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
        AK, BK, CK, DK, diag = _controller(v.bind(sparts[0]), sparts[0])
    info.diagnostics.append(", ".join(f"{k} = {v:.3g}" for k, v in diag.items()))
    info.scaling = sc.to_dict()
    AK, BK, CK, DK = _unscale_controller(AK, BK, CK, DK, sc, sf)
    K = _controller_system(AK, BK, CK, DK, names, sf, name)
    info.certificate = math.sqrt(cert2 * ws)  # ‖G‖₂² scales with ω_s
    cplants = _state_feedback_plants(plants, nz, nw, sf, names)
    ny = len(names["x"]) if sf else nmeas
    cls, norm = _verify(cplants, K, ny, ncon, obj, limits, None, "h2", info.certificate,
                        alpha, info, "closed_loop")
    info.time_s = time.perf_counter() - t0
    return K, (cls if len(cls) > 1 else cls[0]), norm, info


def _h2_feedthrough(p: _Parts, obj, names) -> None:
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


def _riccati_h2(plants, p: _Parts, nmeas, ncon, obj, limits, alpha, names, name, t0, sf, nz,
                nw):
    """The H2 optimum from Riccati equations — LQR for state feedback, LQG (two equations)
    for output feedback — with the H2 limits by their Lagrange multipliers.

    Over all stabilising controllers (Youla), each H2 norm² is a convex quadratic of the
    parameter, so the limited problem min ‖T_z‖² s.t. ‖T_li‖² <= b_i² has no duality gap
    (Slater), and for fixed multipliers λ the Lagrangian ‖T_z‖² + Σ λ_i·‖T_li‖² is minimised
    by the LQG of the plant with the rows √λ_i·l_i appended to z. The dual
    g(λ) = J_LQG(λ) − Σ λ_i·b_i² is concave with gradient ‖T_li‖² − b_i²: it is maximised by
    L-BFGS-B over λ >= 0 (the Kalman gain does not depend on λ: one filter Riccati equation,
    one control equation per evaluation). The controller is primal-feasible to 1e-5 and its
    objective within 1e-4 of the dual bound, both reported; this is the optimum the
    multi-objective LMIs approach from above (they share one Lyapunov matrix between the
    objective and the limits, which is conservative). None where the plant is outside the
    Riccati assumptions, a limit is energy-to-peak, or the margin is not met (the LMIs
    decide), with the reason as a string."""
    import scipy.optimize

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
                Y = scipy.linalg.solve_continuous_are(As.T, C2s.T, p.B1 @ p.B1.T, Rt,
                                                      s=p.B1 @ D21s.T)
                L = (-(Y @ C2s.T + p.B1 @ D21s.T) @ np.linalg.inv(Rt)) * Sy[None, :]

            def solve_lam(lam):
                C1 = np.vstack([p.C1] + [math.sqrt(li) * p.Cl[i:i + 1]
                                         for i, li in enumerate(lam) if li > 0])
                D12 = np.vstack([p.D12] + [math.sqrt(li) * p.Dl2[i:i + 1]
                                           for i, li in enumerate(lam) if li > 0])
                Rl = D12.T @ D12
                X = scipy.linalg.solve_continuous_are(As, p.B2, C1.T @ C1, Rl, s=C1.T @ D12)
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
                # primal feasibility: nudge the active multipliers up until every limit holds
                for _ in range(30):
                    F, J, n2, Acl = solve_lam(lam)
                    evals += 1
                    over = n2 / bounds2
                    if np.all(over <= 1 - 1e-6):
                        break
                    lam = np.where(over > 1 - 1e-6, np.maximum(lam * (1 + 50 * (over - 1 + 1e-6)),
                                                               lam + 1e-6 * scale), lam)
                else:
                    return "the multipliers did not reach a feasible controller"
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
        K = _controller_system(None, None, None, F, names, True, name)
    else:
        K = _controller_system(p.A + p.B2 @ F + L @ p.C2, -L, F, np.zeros((ncon, nmeas)),
                               names, False, name)
    info = SynthesisInfo("h2", norm, math.nan, None, sf, "riccati", vertices=1)
    info.solves.append({"step": "riccati", "solver": "scipy.linalg.solve_continuous_are",
                        "status": "solved", "time_s": time.perf_counter() - t0,
                        "chosen": True, "evaluations": evals})
    cplants = _state_feedback_plants(plants, nz, nw, sf, names)
    ny = len(names["x"]) if sf else nmeas
    try:
        cls, verified = _verify(cplants, K, ny, ncon, obj, limits, None, "h2", norm, alpha,
                                info, "closed_loop")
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


def _project_dd(v: _Vars, parts, limits) -> None:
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


def _rescale(sc: _Scale, v: _Vars, gamma_s: float | None) -> None:
    """Refine the scaling from a solution: states so that the certificate's diagonal is
    balanced (output feedback: diag X = diag Y, as X ~ P⁻¹ and Y ~ P transform oppositely;
    state feedback: diag W = 1), the objective by the γ found (γ_s -> 1)."""
    if v.sf:
        d = np.sqrt(np.clip(np.diag(v.W.value), 1e-300, None))
        t = d / np.exp(np.mean(np.log(d)))
    else:
        t = (np.clip(np.diag(v.X.value), 1e-300, None) /
             np.clip(np.diag(v.Y.value), 1e-300, None)) ** 0.25
    sc.T = sc.T * 2.0 ** np.round(np.log2(t))
    if gamma_s is not None and gamma_s > 0:
        sc.g = sc.g * gamma_s


def _classic_hinf(parts, limits, alpha, sf, info, conditioning, robust_of, sc, scale_parts):
    """Minimise γ², re-scaling from each solution until γ settles (the state balancing and
    γ_s -> 1 condition the SDP; the form itself does not depend on the normalisation, module
    docstring), then take the most interior certificate at (1 + conditioning)·γ_opt for
    output feedback."""
    if robust_of:
        return _robust_of(scale_parts(), limits, alpha, info, "hinf") + (scale_parts(),)
    previous = math.inf
    for it in range(_RESCALES):
        sparts = scale_parts()
        p0 = sparts[0]
        v = _Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, False)
        obj = cp.Variable(nonneg=True)  # γ² (or γ in the symmetric form)
        squared = _CLASSIC_HINF == "gamma2"
        cons = _classic_constraints(v, sparts, limits, alpha, Zlim=_limit_slacks(limits),
                                    **{"gamma2" if squared else "gamma": obj})
        prob = cp.Problem(cp.Minimize(obj), cons)
        try:
            res = solve(prob, "H∞ LMI", "no feasible point")
        except DesignError as e:
            culprits = _blocking_limits(lambda pp, lims: _classic_feasible(
                pp, lims, alpha, sf, "hinf"), limits, sparts)
            raise DesignError(f"{e}; {_relax_message(culprits, 'or the margin', limits, alpha)}"
                              ) from None
        g_s = math.sqrt(max(float(obj.value), 0.0)) if squared else float(obj.value)
        info.solves.append({**res.to_dict(), "step": "scaling", "iteration": it,
                            "gamma": g_s * sc.g})
        if (math.isfinite(previous) and abs(g_s * sc.g - previous) <= _HINF_SETTLED * previous) \
                or it == _RESCALES - 1:
            break  # the scaling of this last solve is the one the controller uses
        previous = g_s * sc.g
        _rescale(sc, v, g_s)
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
    _project_dd(v, sparts, limits)
    AK, BK, CK, DK, diag = _controller(v.bind(p0), p0)
    return AK, BK, CK, DK, cert, diag, sparts


def _dilated_hinf(parts, band_w, limits, alpha, sf, info, search):
    p0 = parts[0]
    v = _Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, True)
    sigma = cp.Parameter(pos=True, value=1.0)
    delta = cp.Parameter(pos=True, value=1.0)
    g2 = cp.Variable(nonneg=True)
    cons = _dilated_constraints(v, parts, band_w, limits, alpha, g2, sigma, delta)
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
            _project_dd(v, parts, limits)
            best = (gval, s, d, _controller(v.bind(p0), p0), entry)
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
        culprits = _blocking_limits(lambda pp, lims: any(
            _dilated_feasible(pp, band_w, lims, alpha, sf, s_, d_)
            for s_ in sigmas for d_ in deltas), limits, parts)
        raise DesignError(f"the LMIs are infeasible for every scalar tried ({len(tried)}): "
                          + _relax_message(culprits, "the band or the margin"))
    best[4]["chosen"] = True
    AK, BK, CK, DK, diag = best[3]
    diag = {**diag, "sigma": best[1], "delta": best[2]}
    return AK, BK, CK, DK, best[0], diag


def _classic_feasible(parts, limits, alpha, sf, kind) -> bool:
    p0 = parts[0]
    v = _Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, False)
    if kind == "hinf":  # the form of the nominal design whose failure is being explained
        obj = cp.Variable(nonneg=True)
        cons = _classic_constraints(v, parts, limits, alpha, Zlim=_limit_slacks(limits), **{
            "gamma2" if _CLASSIC_HINF == "gamma2" else "gamma": obj})
    else:
        Z = cp.Variable((p0.C1.shape[0],) * 2, symmetric=True)
        cons = _classic_constraints(v, parts, limits, alpha, Zobj=Z, Zlim=_limit_slacks(limits))
        obj = cp.trace(Z)
    try:
        solve(cp.Problem(cp.Minimize(obj), cons), "feasibility", "")
        return True
    except DesignError:
        return False


def _dilated_feasible(parts, band_w, limits, alpha, sf, sigma, delta) -> bool:
    p0 = parts[0]
    v = _Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], sf, True)
    g2 = cp.Variable(nonneg=True)
    cons = _dilated_constraints(v, parts, band_w, limits, alpha, g2, sigma, delta)
    try:
        solve(cp.Problem(cp.Minimize(g2), cons), "feasibility", "")
        return True
    except DesignError:
        return False


def _without(parts, drop):
    """The scaled parts without the limited outputs ``drop`` (their rows removed)."""
    keep = [j for j in range(parts[0].Cl.shape[0]) if j not in drop]
    return [_Parts(p.A, p.B1, p.B2, p.C1, p.D11, p.D12, p.Cl[keep], p.Dl1[keep], p.Dl2[keep],
                   p.C2, p.D21, p.D22) for p in parts]


def _blocking_limits(feasible, limits, parts) -> list[str]:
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


def _relax_message(culprits, other: str, limits=(1,), alpha=1.0) -> str:
    if not limits and not alpha and "band" not in other:
        return ("no limit and no margin were asked for, so the plant itself: check that it "
                "is stabilisable by the controls, detectable from the measurements and "
                "scaled sensibly")
    if culprits:
        return ("relax the limit on " + " or on ".join(culprits) +
                " (each alone makes it infeasible)")
    return f"relax the limits (the tightest first), {other}"


# -- robust output feedback: the V–K iteration ----------------------------------------------

def _robust_of(parts, limits, alpha, info, kind, iterations: int = 6):
    """Output feedback robust over vertices (module docstring). Scaled units throughout."""
    p0 = parts[0]
    # a nominal start: the design on the vertex mean, with a small extra stability margin
    # (a tenth of the slowest plant mode) so that no closed-loop mode sits next to the
    # imaginary axis, where one certificate for every vertex cannot exist
    mean = _Parts(*[np.mean([getattr(p, f) for p in parts], axis=0)
                    for f in _Parts.__annotations__])
    lam = np.abs(np.linalg.eigvals(mean.A))
    alpha0 = alpha + 0.1 * float(lam[lam > 0].min(initial=1.0))
    v = _Vars(p0.A.shape[0], p0.B2.shape[1], p0.C2.shape[0], False, False)
    if kind == "hinf":
        gam = cp.Variable(nonneg=True)
        cons = _classic_constraints(v, [mean], limits, alpha0, gamma=gam,
                                    Zlim=_limit_slacks(limits))
        objective = gam
    else:
        nzo = p0.C1.shape[0]
        Zo = cp.Variable((nzo, nzo), symmetric=True)
        cons = _classic_constraints(v, [mean], limits, alpha0, Zobj=Zo,
                                    Zlim=_limit_slacks(limits))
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
    ctrl = _controller(v.bind(mean), mean)[:4]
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


def _cl_matrices(p: _Parts, ctrl):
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
        cons.append(M << -_EPS * np.eye(N + nw + nz))
    if kind == "h2" or limits:
        L = cp.bmat([[PA + PA.T + 2 * alpha * P, PB], [PB.T, -np.eye(nw)]])
        cons.append(L << -_EPS * np.eye(N + nw))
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
    T = _balance(A0, B0, C0)
    Ti = 1.0 / T
    P = cp.Variable((N, N), symmetric=True)
    gam = cp.Variable(nonneg=True) if kind == "hinf" else None
    nzo = parts[0].C1.shape[0]
    Zo = cp.Variable((nzo, nzo), symmetric=True) if kind == "h2" else None
    cons = [P >> _EPS * np.eye(N)]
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
        cons += _robust_lmis(P, A, B, C1, _mat(D1), Cl, Dl, limits, alpha, kind, gam, Zo)
    obj = gam if kind == "hinf" else cp.trace(Zo)
    res = solve(cp.Problem(cp.Minimize(obj), cons), "robust controller step",
                "narrow the vertices")
    info.solves.append({**res.to_dict(), "step": "controller", "iteration": it})
    return AK.value, BK.value, CK.value, DK.value

