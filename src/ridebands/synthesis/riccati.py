"""Riccati references for the LMI engine (layer 6), independent of it: the LQG (H2) optimal
output-feedback controller and the optimal H∞ level by γ-bisection on the two-Riccati
(DGKF) existence conditions. Both from ``scipy.linalg.solve_continuous_are``.

Assumptions (checked): D11 = 0, D22 = 0, D12 with full column rank, D21 with full row rank,
and the usual rank conditions on the imaginary axis. Cross terms C1ᵀD12 and B1D21ᵀ are
allowed: they enter through A_x = A − B2R⁻¹D12ᵀC1 and A_y = A − B1D21ᵀR̃⁻¹C2
(R = D12ᵀD12, R̃ = D21D21ᵀ).

* LQG: X from ``A_xᵀX + XA_x − XB2R⁻¹B2ᵀX + C1ᵀ(I − D12R⁻¹D12ᵀ)C1 = 0``, F = −R⁻¹(B2ᵀX + D12ᵀC1);
  Y from the dual equation, L = −(YC2ᵀ + B1D21ᵀ)R̃⁻¹; the controller u = K·y is
  A_K = A + B2F + LC2, B_K = −L, C_K = F, D_K = 0.
* H∞ (Zhou, Doyle & Glover, *Robust and Optimal Control*, Thm 16.4 with the cross terms):
  γ is achievable iff X∞ ⪰ 0 and Y∞ ⪰ 0 are the stabilising solutions of
  ``A_xᵀX + XA_x + X(γ⁻²B1B1ᵀ − B2R⁻¹B2ᵀ)X + C1ᵀ(I − D12R⁻¹D12ᵀ)C1 = 0`` and
  ``A_yY + YA_yᵀ + Y(γ⁻²C1ᵀC1 − C2ᵀR̃⁻¹C2)Y + B1(I − D21ᵀR̃⁻¹D21)B1ᵀ = 0`` and
  ρ(X∞Y∞) < γ².
"""

from __future__ import annotations

import math

import control
import numpy as np
import scipy.linalg

from ..errors import DesignError

__all__ = ["lqg", "hinf_gamma"]


def _split(P, nmeas, ncon):
    A, B, C, D = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    p = {"A": A, "B1": B[:, :nw], "B2": B[:, nw:], "C1": C[:nz], "C2": C[nz:],
         "D11": D[:nz, :nw], "D12": D[:nz, nw:], "D21": D[nz:, :nw], "D22": D[nz:, nw:]}
    if np.any(p["D11"]) or np.any(p["D22"]):
        raise DesignError("the Riccati references need D11 = 0 and D22 = 0")
    R, Rt = p["D12"].T @ p["D12"], p["D21"] @ p["D21"].T
    if np.linalg.matrix_rank(R) < R.shape[0] or np.linalg.matrix_rank(Rt) < Rt.shape[0]:
        raise DesignError("the Riccati references need D12 of full column rank and D21 of "
                          "full row rank")
    return p, R, Rt


def lqg(P: control.StateSpace, nmeas: int, ncon: int):
    """The H2-optimal (LQG) output-feedback controller of P from two Riccati equations.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant (python-control's convention).
    nmeas, ncon : int

    Returns
    -------
    K : control.StateSpace
        u = K·y.
    norm : float
        The closed-loop H2 norm of w → z it achieves (from the Gramian).

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
    ...                inputs=["w", "v", "u"], outputs=["z", "zu", "y"])
    >>> K, norm = lqg(P, 1, 1)
    >>> round(norm, 4)
    0.6966
    """
    from .engine import lft
    from .norms import h2_norm

    p, R, Rt = _split(P, nmeas, ncon)
    A, B1, B2, C1, C2, D12, D21 = (p[k] for k in ("A", "B1", "B2", "C1", "C2", "D12", "D21"))
    X = scipy.linalg.solve_continuous_are(A, B2, C1.T @ C1, R, s=C1.T @ D12)
    F = -np.linalg.solve(R, B2.T @ X + D12.T @ C1)
    Y = scipy.linalg.solve_continuous_are(A.T, C2.T, B1 @ B1.T, Rt, s=B1 @ D21.T)
    L = -(Y @ C2.T + B1 @ D21.T) @ np.linalg.inv(Rt)
    K = control.ss(A + B2 @ F + L @ C2, -L, F, np.zeros((ncon, nmeas)),
                   inputs=list(P.output_labels[P.noutputs - nmeas:]),
                   outputs=list(P.input_labels[P.ninputs - ncon:]), name="K_lqg")
    cl = lft(P, K, nmeas, ncon)
    return K, h2_norm(cl)


def _achievable(p, R, Rt, g) -> bool:
    A, B1, B2, C1, C2, D12, D21 = (p[k] for k in ("A", "B1", "B2", "C1", "C2", "D12", "D21"))
    nw = B1.shape[1]
    nz = C1.shape[0]
    Ri = np.linalg.inv(R)
    Rti = np.linalg.inv(Rt)
    Ax = A - B2 @ Ri @ D12.T @ C1
    Qx = C1.T @ (np.eye(nz) - D12 @ Ri @ D12.T) @ C1
    Ay = A - B1 @ D21.T @ Rti @ C2
    Qy = B1 @ (np.eye(nw) - D21.T @ Rti @ D21) @ B1.T
    try:
        X = scipy.linalg.solve_continuous_are(Ax, np.hstack([B1, B2]), Qx,
                                              scipy.linalg.block_diag(-g * g * np.eye(nw), R))
        Y = scipy.linalg.solve_continuous_are(Ay.T, np.hstack([C1.T, C2.T]), Qy,
                                              scipy.linalg.block_diag(-g * g * np.eye(nz),
                                                                      Rt))
    except (np.linalg.LinAlgError, ValueError):
        return False
    if not (np.all(np.isfinite(X)) and np.all(np.isfinite(Y))):
        return False
    sx = max(1.0, np.abs(X).max())
    sy = max(1.0, np.abs(Y).max())
    if np.linalg.eigvalsh(0.5 * (X + X.T)).min() < -1e-8 * sx or \
            np.linalg.eigvalsh(0.5 * (Y + Y.T)).min() < -1e-8 * sy:
        return False
    # stabilising: the closed-loop Hamiltonian matrices are Hurwitz
    Hx = Ax + (B1 @ B1.T / (g * g) - B2 @ Ri @ B2.T) @ X
    Hy = Ay + Y @ (C1.T @ C1 / (g * g) - C2.T @ Rti @ C2)
    if np.linalg.eigvals(Hx).real.max() >= 0 or np.linalg.eigvals(Hy).real.max() >= 0:
        return False
    return float(np.max(np.abs(np.linalg.eigvals(X @ Y)))) < g * g


def hinf_gamma(P: control.StateSpace, nmeas: int, ncon: int, *, rtol: float = 1e-6,
               gamma_max: float = 1e6) -> float:
    """The optimal H∞ level of output feedback for P by bisection on the DGKF conditions.

    Parameters
    ----------
    P : control.StateSpace
        Generalized plant meeting the assumptions of the module docstring.
    nmeas, ncon : int
    rtol : float
        Relative width of the final bracket.
    gamma_max : float
        Upper end of the search.

    Returns
    -------
    float
        γ_opt to within ``rtol`` (the upper end of the final bracket).

    Examples
    --------
    >>> import control
    >>> P = control.ss([[-1.0]], [[1.0, 0.0, 1.0]], [[1.0], [0.0], [1.0]],
    ...                [[0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]],
    ...                inputs=["w", "v", "u"], outputs=["z", "zu", "y"])
    >>> round(hinf_gamma(P, 1, 1), 4)
    0.7321
    """
    p, R, Rt = _split(P, nmeas, ncon)
    lo, hi = 0.0, 1.0
    while not _achievable(p, R, Rt, hi):
        lo, hi = hi, 2 * hi
        if hi > gamma_max:
            raise DesignError(f"no γ <= {gamma_max:g} is achievable")
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi) if lo > 0 else hi / 2
        if _achievable(p, R, Rt, mid):
            hi = mid
        else:
            lo = mid
        if lo == 0 and hi < 1e-12:
            return 0.0
    return hi if math.isfinite(hi) else math.inf
