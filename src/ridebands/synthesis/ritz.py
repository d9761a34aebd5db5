"""The Ritz (Youla) problem of :func:`~ridebands.synthesis.performance_limit` (layer 6):
the Laguerre basis, the frequency quadrature, the closed loop affine in the basis'
coefficients and its quadratic and cone forms, the controller a coefficient vector is, and
its exact verification.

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
"""


from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import control
import numpy as np

from ..checks import check_int
from ..errors import ParameterError, ParameterTypeError
from .engine import OutputLimit, h2syn, lft
from .norms import freqresp, h2_norm, hinf_norm, max_real_eig, peak_gains

__all__ = ["laguerre_basis"]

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
