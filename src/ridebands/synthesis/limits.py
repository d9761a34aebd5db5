"""The limit of performance of a generalized plant (layer 6; docs/control.md, "Limits of
performance"): the best any stabilising LTI controller can do on an H2 or (band) H∞
objective under the engine's hard limits, bracketed by an upper bound that a real, verified
controller achieves and a lower bound that holds for every stabilising controller.

**Parametrization** (Boyd & Barratt, *Linear Controller Design: Limits of Performance*, 1991,
ch. 7 and 14). For a stable plant P (python-control's convention, u = K·y, positive
feedback) every stabilising controller is K = Q·(I + P22·Q)⁻¹ with Q stable, and the closed
loop is T = P11 + P12·Q·P21, affine in Q. State feedback (``nmeas = 0``) measures y = x.

**Ritz approximation (the upper bound).** Q = Θ0 + Σ_{a, k} Θ_{a,k}·L_{a,k}(s) with the
orthonormal Laguerre functions L_{a,k}(s) = √(2a)/(s + a)·((s − a)/(s + a))^(k−1) for a set
of real poles a (default: the magnitudes of the plant's poles, and the band's edges and
centre), k = 1 … order; each Θ is a free m×p matrix. The basis grows by raising the order of
every pole (nested bases, so the optimum of the sampled problem cannot rise) until the
verified value moves by less than ``settle`` between two orders. The problem is convex in
θ = vec(Θ) and is solved by cvxpy + Clarabel:

* an H2 objective and every limit (an energy-to-peak gain of output i is the H2 norm of row i,
  sqrt(c_i·W·c_iᵀ); an H2 limit likewise) are quadratic forms θᵀHθ + 2gᵀθ + c evaluated by a
  Gauss–Legendre quadrature of (1/π)∫₀^∞ ‖T(jω)‖_F² dω on a log-frequency grid with both tails
  (relative error below 1e-9 on the open loops of the tests); each is a second-order cone;
* an H∞ objective on a band (or the whole axis) is σ̄(T(jω_k)) <= γ at frequency samples (a
  second-order cone for a single objective row or column, a small LMI otherwise); the exact
  norm of the resulting loop (:func:`~ridebands.synthesis.norms.hinf_norm`, a Hamiltonian
  test) is computed, its peak frequency added to the samples and the problem solved again
  until the two agree within 2e-4 (the plant's modal frequencies and the axis zeros of P12
  and P21 are among the samples from the start).

Why frequency samples and not one state-space realisation with C(θ) affine: Θ sits between
P12 and P21, both dynamic, so a realisation with θ only in the output map carries a copy of
P12's states per measured channel and basis function (thousands of states on the half car);
the quadrature gives the same quadratic forms to 1e-9 at a fraction of the cost, and every
number reported is the exact one of the realised loop.

Every θ is a real controller: K is built (``control.feedback(Q, P22, sign=-1)``), the closed
loop closed with :func:`~ridebands.synthesis.lft` and verified exactly — stability with the
margin, the objective by the package's norms, each limit by its Gramian; a limit the
quadrature let slip by more than 1e-6 is tightened by the ratio and the problem solved again.
The value of that loop is the **upper bound** ``limit_upper``. The controller (order n + the
basis' states) is reduced by balanced truncation (``control.balred``) to the lowest order
whose loop is within 1 % of the full one and meets every limit, verified again.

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
from .engine import OutputLimit, h2syn, lft
from .lmi import solve
from .norms import freqresp, h2_norm, hinf_norm, max_real_eig, peak_gains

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

def laguerre_basis(poles, order: int):
    """The scalar Laguerre chain of each pole a, as one state-space system: input the signal,
    outputs L_{a,1} … L_{a,order} (module docstring), poles in order.

    Parameters
    ----------
    poles : sequence of float
        Real poles a > 0, rad/s.
    order : int

    Returns
    -------
    (A, B, C) : arrays
        The chain (len(poles)·order states, one input, len(poles)·order outputs).

    Examples
    --------
    >>> import numpy as np
    >>> A, B, C = laguerre_basis([2.0], 2)
    >>> s = 1j * 3.0
    >>> g = C @ np.linalg.solve(s * np.eye(2) - A, B)
    >>> ref = np.sqrt(4.0) / (s + 2) * np.array([1.0, (s - 2) / (s + 2)])
    >>> bool(np.allclose(g[:, 0], ref))
    True
    """
    blocks_a, blocks_b, blocks_c = [], [], []
    for a in poles:
        A = np.zeros((order, order))
        C = np.zeros((order, order))
        c_prev = None
        for k in range(order):
            if k == 0:
                A[0, 0] = -a
                c = np.zeros(order)
                c[0] = 1.0
            else:  # x_k' = −a·x_k + out_{k−1}; out_k = out_{k−1} − 2a·x_k
                A[k] = c_prev
                A[k, k] += -a
                c = c_prev.copy()
                c[k] += -2.0 * a
            C[k] = c
            c_prev = c
        B = np.zeros((order, 1))
        B[0, 0] = math.sqrt(2.0 * a)
        blocks_a.append(A)
        blocks_b.append(B)
        blocks_c.append(C)
    import scipy.linalg

    return (scipy.linalg.block_diag(*blocks_a), np.vstack(blocks_b),
            scipy.linalg.block_diag(*blocks_c))


def _basis_values(poles, order, w) -> np.ndarray:
    """(len w, len poles·order) values of the Laguerre functions at jω."""
    s = 1j * np.asarray(w)[:, None]
    out = []
    for a in poles:
        first = math.sqrt(2 * a) / (s + a)
        allp = (s - a) / (s + a)
        out += [first * allp ** k for k in range(order)]
    return np.hstack(out) if out else np.zeros((len(w), 0), complex)


def _default_poles(A, band_w, margin):
    """Magnitudes of the plant's poles merged within a factor 1.3, the band's edges and
    centre; each above the margin."""
    lam = np.abs(np.linalg.eigvals(A)) if A.size else np.zeros(0)
    cand = [x for x in lam if x > 1e-6]
    if band_w is not None:
        lo, hi = band_w
        if lo > 0:
            cand.append(lo)
        if math.isfinite(hi):
            cand.append(hi)
        if lo > 0 and math.isfinite(hi):
            cand.append(math.sqrt(lo * hi))
    cand = sorted(cand)
    poles = []
    for x in cand:
        if not poles or x > 1.3 * poles[-1]:
            poles.append(float(x))
    poles = [max(p, 2.0 * margin + 1e-3) for p in poles] or [1.0]
    return sorted(set(poles))


# -- frequency data --------------------------------------------------------------------------

def _quadrature(wmin, wmax, per_decade=16, nodes=8, poles=(), breaks=()):
    """Nodes and weights of ∫₀^∞ f(ω) dω: Gauss–Legendre on [0, ωmin], composite
    Gauss–Legendre on [ωmin, ωmax] between log-spaced breakpoints and, around every lightly
    damped pole σ ± jω₀ of the integrand, breakpoints ω₀ ± c·abs(σ) (c = 1/4 … 64) so that a
    resonance is resolved whatever its damping, and the tail ω = ωmax/t, t ∈ (0, 1]."""
    x, wt = np.polynomial.legendre.leggauss(nodes)
    pts, wts = [0.5 * wmin * (x + 1)], [0.5 * wmin * wt]
    decades = math.log10(wmax / wmin)
    edges = [np.geomspace(wmin, wmax, max(1, int(math.ceil(decades * per_decade))) + 1)]
    c = np.array([0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0])
    for lam in np.asarray(poles, dtype=complex).ravel():
        w0, sig = abs(lam.imag), abs(lam.real)
        if w0 > 0 and sig < 0.5 * w0:
            edges.append(np.concatenate([w0 - c * sig, w0 + c * sig]))
    edges.append(np.asarray(breaks, dtype=float))
    e = np.unique(np.concatenate(edges))
    e = e[(e >= wmin) & (e <= wmax)]
    a, b = e[:-1], e[1:]
    pts.append((0.5 * (b - a)[:, None] * (x + 1)[None, :] + a[:, None]).ravel())
    wts.append((0.5 * (b - a)[:, None] * wt[None, :]).ravel())
    t = 0.5 * (x + 1)
    pts.append(wmax / t)
    wts.append(0.5 * wt * wmax / t**2)
    return np.concatenate(pts), np.concatenate(wts)


@dataclass
class _Problem:
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray  # objective rows
    D11: np.ndarray
    D12: np.ndarray
    Cl: np.ndarray  # limited rows
    Dl1: np.ndarray
    Dl2: np.ndarray
    C2: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    def blocks(self, w):
        """Frequency responses (len w, ·, ·) of P11, P12, Pl1, Pl2, P21, P22."""
        B = np.hstack([self.B1, self.B2])
        nw = self.B1.shape[1]
        C = np.vstack([self.C1, self.Cl, self.C2])
        D = np.block([[self.D11, self.D12], [self.Dl1, self.Dl2], [self.D21, self.D22]])
        G = freqresp(self.A, B, C, D, w)
        no, nl = self.C1.shape[0], self.Cl.shape[0]
        return (G[:, :no, :nw], G[:, :no, nw:], G[:, no:no + nl, :nw], G[:, no:no + nl, nw:],
                G[:, no + nl:, :nw], G[:, no + nl:, nw:])


def _affine(P1, P2, P21, bvals):
    """T(jω_k) = t_k + M_k·θ: t (F, r, nw) and M (F, r·nw, N) with θ = [vec Θ_0 …] stacked
    (column-major vec, basis index outer)."""
    F, r, nw = P1.shape
    m, p = P2.shape[2], P21.shape[1]
    # vec(P2 Θ P21) = (P21ᵀ ⊗ P2) vec Θ
    # rows b·r + i (column-major vec of T), columns j·m + a (column-major vec of Θ)
    kr = np.einsum("fjb,fia->fbija", P21, P2).reshape(F, nw * r, p * m)
    M = (bvals[:, None, :, None] * kr[:, :, None, :]).reshape(F, nw * r, -1)
    t = np.transpose(P1, (0, 2, 1)).reshape(F, nw * r)  # column-major vec of each T
    return t, M


def _quadratic(t, M, wq):
    """(1/π)·Σ w_k ‖t_k + M_k θ‖² = θᵀHθ + 2gᵀθ + c (real)."""
    H = np.einsum("f,fri,frj->ij", wq, M.conj(), M).real / math.pi
    g = np.einsum("f,fri,fr->i", wq, M.conj(), t).real / math.pi
    c = float(np.einsum("f,fr,fr->", wq, t.conj(), t).real / math.pi)
    return 0.5 * (H + H.T), g, c


def _form(P1, P2, P21, bvals, central, wq):
    """The quadratic form of :func:`_quadratic` from the Kronecker structure
    M_f = [b_fᵀ ⊗ (P21ᵀ ⊗ P2)_f, c_f] (c the central column) without forming M."""
    F, r, nw = P1.shape
    m, p = P2.shape[2], P21.shape[1]
    kr = np.einsum("fjb,fia->fbija", P21, P2).reshape(F, nw * r, p * m)
    t = np.transpose(P1, (0, 2, 1)).reshape(F, nw * r)
    w = wq / math.pi
    G = np.einsum("fri,frj->fij", kr.conj(), kr)  # (F, pm, pm)
    L = bvals.shape[1]
    Bb = (w[:, None, None] * bvals.conj()[:, :, None] * bvals[:, None, :]).reshape(F, L * L)
    Hk = (Bb.T @ G.reshape(F, -1)).reshape(L, L, p * m, p * m)
    Hk = Hk.transpose(0, 2, 1, 3).reshape(L * p * m, L * p * m).real
    kt = np.einsum("fri,fr->fi", kr.conj(), t)  # (F, pm)
    gk = np.einsum("fl,fi->li", w[:, None] * bvals.conj(), kt).reshape(-1).real
    c = float(np.einsum("f,fr,fr->", w, t.conj(), t).real)
    if central is None:
        return 0.5 * (Hk + Hk.T), gk, c
    cc = np.transpose(np.einsum("fia,fab,fbj->fij", P2, central, P21), (0, 2, 1)).reshape(
        F, nw * r)
    # cross terms: Σ_f w b̄_l (kr_fᴴ c_f)
    kc = np.einsum("fri,fr->fi", kr.conj(), cc)
    hc = np.einsum("fl,fi->li", w[:, None] * bvals.conj(), kc).reshape(-1).real
    hcc = float(np.einsum("f,fr,fr->", w, cc.conj(), cc).real)
    gc = float(np.einsum("f,fr,fr->", w, cc.conj(), t).real)
    H = np.block([[Hk, hc[:, None]], [hc[None, :], np.array([[hcc]])]])
    return 0.5 * (H + H.T), np.concatenate([gk, [gc]]), c


def _soc_form(H, g, c, V):
    """Reduced coordinates θ = V·φ: (R, r, c0) with θᵀHθ + 2gᵀθ + c = ‖Rφ + r‖² + c0."""
    Hr = V.T @ H @ V
    gr = V.T @ g
    lam, U = np.linalg.eigh(0.5 * (Hr + Hr.T))
    keep = lam > 1e-13 * max(lam.max(initial=0.0), 1e-300)
    R = np.sqrt(lam[keep])[:, None] * U[:, keep].T
    r = (U[:, keep].T @ gr) / np.sqrt(lam[keep])
    c0 = max(c - float(r @ r), 0.0)
    return R, r, c0


def _central_q(K0, pr: _Problem):
    """Q0 = K0·(I − P22·K0)⁻¹ of a controller K0 (u = K0·y) that stabilises P."""
    P22 = control.ss(pr.A, pr.B2, pr.C2, pr.D22)
    Q0 = control.feedback(control.ss(K0.A, K0.B, K0.C, K0.D), P22, sign=1)
    if Q0.nstates and max_real_eig(Q0.A) >= 0:
        raise ParameterError("central", K0.name, "a controller that stabilises P (its Q is "
                             f"unstable: max Re λ = {max_real_eig(Q0.A):.3g})")
    return Q0


def _central_values(Q0, pr, w):
    return freqresp(Q0.A, Q0.B, Q0.C, Q0.D, w)


def _h2_central(P, nmeas, ncon, obj, limits, sf, nz, nw, alpha):
    """The engine's Riccati H2 design (H2 limits only) on the same objective, as K0 on y."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (P.A, P.B, P.C, P.D))
    D22 = None
    if not sf and np.any(D[nz:, nw:]):
        D22 = D[nz:, nw:].copy()
        D = D.copy()
        D[nz:, nw:] = 0.0
    Pn = control.ss(A, B, C, D, states=P.state_labels, inputs=P.input_labels,
                    outputs=P.output_labels)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        K0, _, _, _ = h2syn(Pn, nmeas, ncon, objective=obj,
                            constraints=[lim for lim in limits if lim.kind == "h2"],
                            state_feedback=sf or None, margin=alpha, riccati="only")
    if D22 is not None:  # u = K0'·(y − D22·u)
        K0 = control.feedback(K0, control.ss([], [], [], D22), sign=-1)
    return K0


# -- the driver ------------------------------------------------------------------------------

def _split(P, nmeas, ncon, outputs, limits, state_feedback):
    if not isinstance(P, control.StateSpace) or not P.isctime():
        raise ParameterTypeError("P", P, "a continuous control.StateSpace")
    nmeas = check_int("nmeas", nmeas, minimum=0)
    ncon = check_int("ncon", ncon, minimum=1)
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    if nz < 1 or nw < 1:
        raise ParameterError("nmeas, ncon", (nmeas, ncon), f"at most {P.noutputs - 1} "
                             f"measurements and {P.ninputs - 1} controls")
    zn = list(P.output_labels[:nz])
    limited = []
    for lim in limits:
        if not isinstance(lim, OutputLimit):
            raise ParameterTypeError("constraints", lim, "ridebands.synthesis.OutputLimit items")
        if lim.output not in zn:
            raise ParameterError("constraints", lim.output, "performance outputs of P: "
                                 + ", ".join(zn))
        limited.append(lim.output)
    obj = [z for z in zn if z not in limited] if outputs is None else list(outputs)
    if not obj:
        raise ParameterError("outputs", outputs, "at least one performance output")
    for z in obj:
        if z not in zn:
            raise ParameterError("outputs", z, "performance outputs of P: " + ", ".join(zn))
    A, B, C, D = (np.asarray(x, dtype=float) for x in (P.A, P.B, P.C, P.D))
    n = A.shape[0]
    sf = (nmeas == 0) if state_feedback is None else bool(state_feedback)
    if sf and nmeas:
        raise ParameterError("state_feedback", state_feedback,
                             "False (or None) when P has measurements")
    if nmeas == 0 and not sf:
        raise ParameterError("state_feedback", state_feedback, "True (or None) when P has no "
                             "measurements: the controller then measures the states")
    io = [zn.index(z) for z in obj]
    il = [zn.index(z) for z in limited]
    if sf:
        C2, D21, D22 = np.eye(n), np.zeros((n, nw)), np.zeros((n, ncon))
        ynames = list(P.state_labels)
    else:
        C2, D21, D22 = C[nz:], D[nz:, :nw], D[nz:, nw:]
        ynames = list(P.output_labels[nz:])
    pr = _Problem(A, B[:, :nw], B[:, nw:], C[io], D[io, :nw], D[io, nw:], C[il],
                  D[il, :nw], D[il, nw:], C2, D21, D22)
    return pr, obj, limited, zn, nz, nw, sf, ynames


def _controller(pr: _Problem, theta, poles, order, const, ynames, unames, name,
                central=None):
    """K = Q·(I + P22·Q)⁻¹ for the Q of θ (a named StateSpace); the last entry of θ weighs
    the central Q when there is one."""
    m, p = pr.B2.shape[1], pr.C2.shape[0]
    if central is not None:
        theta, tc = theta[:-1], float(theta[-1])
    nb = len(poles) * order
    # θ blocks: basis index outer, then column-major vec of the m×p Θ
    blocks = [theta[i * m * p:(i + 1) * m * p].reshape(p, m).T
              for i in range((1 if const else 0) + nb)]
    DQ = blocks[0] if const else np.zeros((m, p))
    lag = blocks[1:] if const else blocks
    if nb:
        Ab, Bb, Cb = laguerre_basis(poles, order)
        AQ = np.kron(np.eye(p), Ab)
        BQ = np.kron(np.eye(p), Bb)
        # output: u = Σ_l Θ_l · (L_l ⊗ y): state of channel j, basis l: index j·nb + ...
        CQ = np.zeros((m, p * nb))
        for j in range(p):
            sl = slice(j * nb, (j + 1) * nb)
            for li in range(nb):
                CQ[:, sl] += np.outer(lag[li][:, j], Cb[li])
        Q = control.ss(AQ, BQ, CQ, DQ)
    else:
        Q = control.ss([], [], [], DQ)
    if central is not None:
        Q = control.parallel(Q, tc * central)
    P22 = control.ss(pr.A, pr.B2, pr.C2, pr.D22)
    K = control.feedback(Q, P22, sign=-1)
    return control.ss(K.A, K.B, K.C, K.D, states=[f"xq{i + 1}" for i in range(K.nstates)],
                      inputs=ynames, outputs=unames, name=name)


def _verify(Pc, K, ny, ncon, obj, limits, kind, band_hz, nw_names):
    cl = lft(Pc, K, ny, ncon, "limit_loop")
    re = max_real_eig(cl.A)
    if kind == "h2":
        v = h2_norm(cl, inputs=nw_names, outputs=obj)
        fpk = math.nan
    else:
        v, fpk = hinf_norm(cl, band_hz=band_hz, inputs=nw_names, outputs=obj,
                           return_frequency=True)
    lims = {}
    # one Gramian for every limit: an H2 limit on one output is the same sqrt(c·W·cᵀ)
    gains = peak_gains(cl, inputs=nw_names, outputs=[lim.output for lim in limits]) \
        if limits else {}
    for lim in limits:
        g = gains[lim.output]
        val = g * math.sqrt(lim.energy) if lim.kind == "peak" else g
        lims[lim.output] = {"kind": lim.kind, "bound": lim.bound, "verified": val,
                            "ratio": val / lim.bound}
    return cl, re, v, fpk, lims


def _plant_for_loop(P, nz, nw, sf):
    if not sf:
        return P, P.noutputs - nz
    A, B, C, D = (np.asarray(x) for x in (P.A, P.B, P.C, P.D))
    n = A.shape[0]
    Pc = control.ss(A, B, np.vstack([C[:nz], np.eye(n)]),
                    np.vstack([D[:nz], np.zeros((n, B.shape[1]))]), states=P.state_labels,
                    inputs=P.input_labels,
                    outputs=list(P.output_labels[:nz]) + [f"x:{s}" for s in P.state_labels])
    return Pc, n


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
