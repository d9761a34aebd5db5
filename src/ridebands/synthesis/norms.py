"""System norms computed independently of any certificate (layer 6): the H∞ norm on the
whole axis or on a band (Bruinsma–Steinbuch Hamiltonian iteration), the H2 norm and the
energy-to-peak gains (Gramians), and batched frequency responses.

* :func:`hinf_norm` — sup of σ̄(G(jω)) over ω ≥ 0 or over [ω1, ω2]: start from a batched
  sweep, then iterate: at γ = (1 + 2ε)·γ_lb the imaginary eigenvalues jω of the Hamiltonian
  ``H(γ) = [[A − B R⁻¹DᵀC, −γ B R⁻¹Bᵀ], [γ CᵀS⁻¹C, −Aᵀ + CᵀD R⁻¹Bᵀ]]`` (R = DᵀD − γ²I,
  S = DDᵀ − γ²I) are where γ is a singular value of G; the midpoints of consecutive crossings
  (and the band edges) raise γ_lb. When H(γ) has no crossing inside the band, γ_lb ≤ norm <
  γ: the result is within the relative tolerance ε (1e-7 by default) — an exact test, not a
  sweep. The band version keeps the crossings inside the band and the band edges.
* :func:`band_peak` — the same on a band of frequencies in Hz, with the peak frequency.
* :func:`h2_norm`, :func:`peak_gains` — from the controllability Gramian.

Examples
--------
>>> import control
>>> g = control.ss(control.tf([1.0], [1.0, 0.2, 1.0]))   # resonance: peak 1/(2ζ√(1−ζ²))
>>> round(hinf_norm(g), 6)
5.025189
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from ..checks import check_band
from ..errors import ParameterError
from ..response import freqresp, sigma_max, subsystem

__all__ = ["freqresp", "sigma_max", "hinf_norm", "band_peak", "h2_norm", "peak_gains",
           "max_real_eig", "subsystem"]


def _mats(sys):
    return tuple(np.asarray(m, dtype=float) for m in (sys.A, sys.B, sys.C, sys.D))


def max_real_eig(A) -> float:
    """max Re λ(A) (−inf for an empty matrix).

    Parameters
    ----------
    A : array_like

    Examples
    --------
    >>> import numpy as np
    >>> max_real_eig(np.array([[-1.0, 5.0], [0.0, -2.0]]))
    -1.0
    """
    A = np.asarray(A, dtype=float)
    return float(np.max(np.linalg.eigvals(A).real)) if A.size else -math.inf


def _hamiltonian_crossings(A, B, C, D, g):
    """Frequencies ω >= 0 (rad/s) where g is a singular value of G(jω)."""
    m, p = B.shape[1], C.shape[0]
    R = D.T @ D - g * g * np.eye(m)
    S = D @ D.T - g * g * np.eye(p)
    Ri = np.linalg.inv(R)
    Si = np.linalg.inv(S)
    H = np.block([[A - B @ Ri @ D.T @ C, -g * B @ Ri @ B.T],
                  [g * C.T @ Si @ C, -A.T + C.T @ D @ Ri @ B.T]])
    ev = np.linalg.eigvals(H)
    scale = max(1.0, float(np.max(np.abs(ev), initial=1.0)))
    imag = ev[np.abs(ev.real) < 1e-8 * scale]
    w = np.sort(np.abs(imag.imag))
    return w


def hinf_norm(sys: control.StateSpace, *, band_hz=None, inputs=None, outputs=None,
              tol: float = 1e-7, return_frequency: bool = False):
    """H∞ norm of a stable system, on the whole frequency axis or on a band.

    Parameters
    ----------
    sys : control.StateSpace
        Continuous-time system.
    band_hz : (float, float), optional
        Band [f1, f2] in Hz (f1 may be 0, f2 may be inf); the whole axis by default.
    inputs, outputs : list of str, optional
        Channels (all by default).
    tol : float
        Relative accuracy of the result.
    return_frequency : bool
        Also return the frequency (Hz) of the peak.

    Returns
    -------
    float, or (float, float)
        ``inf`` for an unstable system (on the whole axis).

    Examples
    --------
    >>> import control
    >>> g = control.ss(control.tf([1.0], [1.0, 0.2, 1.0]))
    >>> round(hinf_norm(g, band_hz=(0.0, 0.1)), 4)   # below the peak at 0.16 Hz
    1.6178
    """
    sub = subsystem(sys, inputs, outputs)
    if not sub.isctime():
        raise ParameterError("sys.dt", sub.dt, "a continuous-time system")
    A, B, C, D = _mats(sub)
    if band_hz is None:
        lo, hi = 0.0, math.inf
    else:
        lo, hi = check_band("band_hz", band_hz, allow_edges=True)
    w_lo, w_hi = 2 * math.pi * lo, 2 * math.pi * hi
    if A.size and max_real_eig(A) >= 0:
        if band_hz is None:
            return (math.inf, math.nan) if return_frequency else math.inf
    # starting frequencies: band edges, modal frequencies inside, a dense log sweep
    lam = np.linalg.eigvals(A) if A.size else np.zeros(0)
    cand = [w_lo]
    if math.isfinite(w_hi):
        cand.append(w_hi)
    cand += [abs(x.imag) for x in lam] + [abs(x) for x in lam]
    top = w_hi if math.isfinite(w_hi) else 10 * max([abs(x) for x in lam] + [1.0])
    bottom = w_lo if w_lo > 0 else max(1e-4 * top, 1e-6) if top > 0 else 1e-6
    cand += list(np.geomspace(max(bottom, 1e-9), max(top, 2 * bottom), 400))
    cand = np.array([c for c in cand if w_lo <= c <= w_hi])

    def smax(w):
        return np.linalg.svd(freqresp(A, B, C, D, w), compute_uv=False)[:, 0]

    vals = smax(cand)
    k = int(np.argmax(vals))
    g_lb, w_pk = float(vals[k]), float(cand[k])
    if not math.isfinite(w_hi):
        dinf = float(np.linalg.svd(D, compute_uv=False)[0]) if D.size else 0.0
        if dinf > g_lb:
            g_lb, w_pk = dinf, math.inf
    for _ in range(60):
        if g_lb == 0:
            break
        g = (1 + 2 * tol) * g_lb
        cross = _hamiltonian_crossings(A, B, C, D, g)
        cross = cross[(cross >= w_lo) & (cross <= w_hi)]
        if cross.size == 0:
            break
        pts = np.unique(np.concatenate([[w_lo], cross] + ([[w_hi]] if math.isfinite(w_hi)
                                                          else [[cross[-1]]])))
        mids = 0.5 * (pts[1:] + pts[:-1])
        mids = mids[(mids >= w_lo) & (mids <= w_hi)]
        if mids.size == 0:
            break
        v = smax(mids)
        j = int(np.argmax(v))
        if v[j] <= g_lb * (1 + tol):
            break
        g_lb, w_pk = float(v[j]), float(mids[j])
    f_pk = w_pk / (2 * math.pi)
    return (g_lb, f_pk) if return_frequency else g_lb


def band_peak(sys: control.StateSpace, band_hz, *, inputs=None, outputs=None
              ) -> tuple[float, float]:
    """Largest σ̄ over a band and its frequency (Hz): :func:`hinf_norm` on the band.

    Parameters
    ----------
    sys : control.StateSpace
    band_hz : (float, float)
        Band, Hz.
    inputs, outputs : list of str, optional

    Returns
    -------
    (peak, frequency in Hz)

    Examples
    --------
    >>> import ridebands as rb
    >>> p, f = band_peak(rb.half_car_model(road_input="velocity"), (4.0, 8.0),
    ...                  inputs=["q_f_dot", "q_r_dot"], outputs=["z_c_ddot"])
    >>> round(p, 2), round(f, 2)
    (4.54, 7.85)
    """
    return hinf_norm(sys, band_hz=check_band("band_hz", band_hz, allow_edges=True),
                     inputs=inputs, outputs=outputs, return_frequency=True)


def _gramian(A, B):
    return scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)


def _feedthrough(C, B, D) -> np.ndarray:
    """Rows of D that are a real feedthrough, not the rounding of a product that is zero
    in exact arithmetic (abs(D_i) above 1e-12 of the row's scale abs(C_i)·abs(B) or of abs(D)): a
    controller whose feedthrough the LMIs force to zero leaves ~1e-17 after unscaling."""
    if D.size == 0:
        return np.zeros(D.shape[0], dtype=bool)
    scale = np.maximum(np.abs(C).max(axis=1, initial=0.0) * (np.abs(B).max(initial=0.0)),
                       np.abs(D).max())
    return np.abs(D).max(axis=1) > 1e-12 * np.maximum(scale, 1e-300)


def h2_norm(sys: control.StateSpace, *, inputs=None, outputs=None) -> float:
    """H2 norm sqrt(trace(C·W_c·Cᵀ)) of a stable, strictly proper system (inf otherwise).

    Parameters
    ----------
    sys : control.StateSpace
    inputs, outputs : list of str, optional

    Examples
    --------
    >>> import control
    >>> round(h2_norm(control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]])), 6)   # sqrt(1/2)
    0.707107
    """
    A, B, C, D = _mats(subsystem(sys, inputs, outputs))
    if np.any(_feedthrough(C, B, D)) or (A.size and max_real_eig(A) >= 0):
        return math.inf
    if A.size == 0:
        return 0.0
    W = _gramian(A, B)
    return float(math.sqrt(max(np.trace(C @ W @ C.T), 0.0)))


def peak_gains(sys: control.StateSpace, *, inputs=None, outputs=None) -> dict:
    """Energy-to-peak gains sup abs(z_i(t))/‖w‖₂ = sqrt(c_i·W_c·c_iᵀ) of every output (the
    generalized H2 norm per output; inf where D ≠ 0 or unstable).

    Parameters
    ----------
    sys : control.StateSpace
    inputs, outputs : list of str, optional

    Returns
    -------
    dict
        Output name → gain.

    Examples
    --------
    >>> import control
    >>> g = control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]], outputs=["z"])
    >>> {k: round(v, 6) for k, v in peak_gains(g).items()}
    {'z': 0.707107}
    """
    sub = subsystem(sys, inputs, outputs)
    A, B, C, D = _mats(sub)
    if A.size and max_real_eig(A) >= 0:
        return {k: math.inf for k in sub.output_labels}
    W = _gramian(A, B) if A.size else np.zeros((0, 0))
    out = {}
    real = _feedthrough(C, B, D)
    for i, name in enumerate(sub.output_labels):
        out[name] = math.inf if real[i] else float(math.sqrt(max(C[i] @ W @ C[i], 0.0)))
    return out
