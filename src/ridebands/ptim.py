"""Precise time integration (PTIM; Zhong & Williams 1994; paper Eq. 3–8) for ẋ = H·x + B·u(t).

* :func:`expm_2n` — the 2^N algorithm for T = e^{HΔt}, storing the increment T − I.
* GL3 form — the particular solution over a step by 3-point Gauss–Legendre quadrature
  (Eq. 6–8): ``Σ_i (Δt/2)·X_i·e^{H(Δt − ξ_i)}·B·u(t_k + ξ_i)``; O(Δt⁶) for smooth u, so
  u must be a callable that can be evaluated at the Gauss points.
* Linear-load form — u linearly interpolated between samples, integrated exactly. The
  kernels come from the 2^N exponential of the augmented matrix
  ``[[HΔt, BΔt, 0], [0, 0, I], [0, 0, 0]]``, which equals the H⁻¹ formula of PIM-L
  (docs/reference.md §3) without needing H invertible. This is exactly what
  ``control.forced_response`` computes, to rounding.
* Batched — inputs shaped ``(n_runs, n_inputs, n_steps)``: the recurrence runs once for all
  realisations. For LTI systems it is diagonalised (T = VΛV⁻¹) and each mode is a
  first-order recursion run by ``scipy.signal.lfilter`` (no Python loop per step);
  where V is ill-conditioned the plain loop is used instead.
* LTV — H and B frozen over each step (given per step): exact for piecewise-constant
  systems (scheduled gains updated per step, the filtered-noise road over a step), second
  order in the variation of H within a step otherwise; and :func:`ltv_cf4`, the fourth-order
  commutator-free Magnus integrator (two exponentials per step from H, B and u at the two
  Gauss points), for smoothly varying systems.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.signal

from .errors import SimulationError

__all__ = [
    "GL3_NODES",
    "GL3_WEIGHTS",
    "expm_2n",
    "gauss_times",
    "gl3_kernels",
    "linear_kernels",
    "hermite_kernels",
    "Recurrence",
    "lti_gl3",
    "lti_linear",
    "ltv_gl3",
    "ltv_linear",
    "ltv_cf4",
    "GL2_NODES",
]

#: 2-point Gauss–Legendre nodes on [0, 1] (the sample points of :func:`ltv_cf4`)
GL2_NODES = np.array([0.5 - math.sqrt(3) / 6, 0.5 + math.sqrt(3) / 6])

GL3_NODES = np.array([-math.sqrt(0.6), 0.0, math.sqrt(0.6)])  #: Gauss–Legendre nodes on [−1, 1]
GL3_WEIGHTS = np.array([5.0 / 9.0, 8.0 / 9.0, 5.0 / 9.0])  #: and weights


def expm_2n(H, dt: float, N: int | None = None) -> np.ndarray:
    """e^{H·dt} by the 2^N algorithm with incremental storage (docs/reference.md §3).

    The number of squarings N is chosen from x = ‖H·dt‖₁: the 4th-order Taylor series of
    e^{Hτ} − I, τ = dt/2^N, leaves a relative error of about (x/2^N)⁴/120 per step, which the
    N squarings multiply by 2^N; N = max(20, ⌈(4·log2 x + 50)/3⌉) keeps the total below
    1e-17 — N = 20 (the paper's choice) up to x ≈ 7, one more squaring per factor 1.7 of x
    beyond (a fixed N = 20 leaves 2e-6 of error at ω·dt = 1e4). Beyond x = 2^40 (or for a
    non-finite H) it refuses: such a step resolves nothing of the dynamics.

    Parameters
    ----------
    H : array_like, shape (..., n, n)
        Matrix or stack of matrices (1/s).
    dt : float
        Step, s.
    N : int, optional
        Number of squarings; chosen from ‖H·dt‖ by default.

    Returns
    -------
    ndarray, shape (..., n, n)

    Examples
    --------
    >>> import numpy as np, scipy.linalg
    >>> H = np.array([[0.0, 1.0], [-1e8, -20.0]])   # ω = 1e4 rad/s, ω·dt = 1e4
    >>> err = np.abs(expm_2n(H, 1.0) - scipy.linalg.expm(H)).max()
    >>> bool(err < 1e-9)
    True
    """
    H = np.asarray(H, dtype=float)
    if not np.all(np.isfinite(H)):
        raise SimulationError("H", "NaN or inf", "a finite system matrix")
    norm = float(np.max(np.sum(np.abs(H), axis=-2), initial=0.0)) * abs(float(dt))
    if N is None:
        N = max(20, math.ceil((4 * math.log2(norm) + 50) / 3)) if norm > 0 else 20
    if norm > 2.0**40:
        raise SimulationError("dt", dt, f"a step with ‖H·dt‖ <= 2^40 (here {norm:.3g}): "
                              "the fastest mode is far faster than the step")
    A = H * (dt / 2.0**N)
    A2 = A @ A
    # T_a = Aτ + (Aτ)²·[I + Aτ/3 + (Aτ)²/12]/2  (Taylor to 4th order, without the identity)
    Ta = A + (A2 + (A2 @ A) / 3.0 + (A2 @ A2) / 12.0) / 2.0
    for _ in range(int(N)):
        Ta = 2.0 * Ta + Ta @ Ta  # (I + Ta)² − I, never forming I + Ta
    return np.eye(H.shape[-1]) + Ta


def gauss_times(t) -> np.ndarray:
    """Gauss points t_k + ξ_i of every step of a uniform grid, shape (len(t) − 1, 3), s.

    Parameters
    ----------
    t : array_like
        Uniform time grid, s.

    Examples
    --------
    >>> import numpy as np
    >>> tg = gauss_times(np.array([0.0, 1.0]))
    >>> [round(float(x), 4) for x in tg[0]]   # (1 ∓ √(3/5))/2 and the midpoint
    [0.1127, 0.5, 0.8873]
    """
    t = np.asarray(t, dtype=float)
    dt = t[1] - t[0]
    return t[:-1, None] + 0.5 * dt * (1.0 + GL3_NODES)[None, :]


def gl3_kernels(H, B, dt: float, N: int | None = None, form: str = "quadrature"
                ) -> tuple[np.ndarray, np.ndarray]:
    """T = e^{HΔt} and the kernels K_i of the particular solution Σ_i K_i·u(t_k + ξ_i).

    Parameters
    ----------
    H : ndarray (n, n)
        System matrix, 1/s.
    B : ndarray (n, m)
        Input matrix.
    dt : float
        Step, s.
    N : int, optional
        Squarings of the 2^N algorithm (chosen from ‖H·Δt‖ by default; see :func:`expm_2n`).
    form : {"quadrature", "product"}
        ``"quadrature"`` — the paper's Eq. 8, K_i = (Δt/2)·X_i·e^{H(Δt − ξ_i)}·B: Gauss–Legendre
        quadrature of the whole integrand, O(Δt⁶) while abs(λ)·Δt is small, but wrong for modes
        with abs(λ)·Δt ≫ 1 (the kernel then oscillates within the step).
        ``"product"`` — the same three Gauss-point samples, with the kernel integrated exactly
        against their quadratic interpolant: K_i = ∫_0^Δt e^{H(Δt−s)}·B·ℓ_i(s) ds (ℓ_i the
        Lagrange basis on the nodes). Because the nodal polynomial of the Gauss points is
        orthogonal to quadratics it keeps O(Δt⁶) for smooth kernels, and it stays accurate for
        stiff modes. The moments come from one 2^N exponential of an augmented matrix.

    Returns
    -------
    T : ndarray (..., n, n)
    K : ndarray (..., 3, n, m)

    Examples
    --------
    >>> import numpy as np, scipy.linalg
    >>> H, B = np.array([[0.0, 1.0], [-4.0, -0.4]]), np.array([[0.0], [1.0]])
    >>> T, K = gl3_kernels(H, B, 0.01)
    >>> bool(np.allclose(T, scipy.linalg.expm(H * 0.01), rtol=0, atol=1e-15)), K.shape
    (True, (3, 2, 1))
    """
    H = np.asarray(H, dtype=float)
    B = np.asarray(B, dtype=float)
    if form == "product":
        return _gl3_product(H, B, dt, N)
    if form != "quadrature":
        raise SimulationError("form", form, "'quadrature' or 'product'")
    T = expm_2n(H, dt, N)
    Ks = []
    for z, w in zip(GL3_NODES, GL3_WEIGHTS, strict=True):
        E = expm_2n(H, 0.5 * dt * (1.0 - z), N)
        Ks.append(0.5 * dt * w * (E @ B))
    return T, np.stack(Ks, axis=-3)


def _gl3_product(H, B, dt, N):
    n, m = H.shape[-1], B.shape[-1]
    lead = H.shape[:-2]
    # expm of [[HΔt, BΔt, 0, 0], [0, 0, I, 0], [0, 0, 0, I], [0, 0, 0, 0]]: the top row holds
    # Φ_j = ∫_0^Δt e^{H(Δt−s)}·B·σ^j/j! ds, σ = s/Δt, j = 0, 1, 2
    Mx = np.zeros(lead + (n + 3 * m, n + 3 * m))
    Mx[..., :n, :n] = H * dt
    Mx[..., :n, n:n + m] = B * dt
    Mx[..., n:n + m, n + m:n + 2 * m] = np.eye(m)
    Mx[..., n + m:n + 2 * m, n + 2 * m:] = np.eye(m)
    E = expm_2n(Mx, 1.0, N)
    phi = [E[..., :n, n + j * m:n + (j + 1) * m] * math.factorial(j) for j in range(3)]
    sigma = 0.5 * (1.0 + GL3_NODES)
    Vinv = np.linalg.inv(np.vander(sigma, 3, increasing=True))  # u-samples -> σ^j coefficients
    K = [sum(Vinv[j, i] * phi[j] for j in range(3)) for i in range(3)]
    return E[..., :n, :n], np.stack(K, axis=-3)


def linear_kernels(H, B, dt: float, N: int | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """T and the linear-load kernels (Γ0, Γ1): x_{k+1} = T·x_k + Γ0·u_k + Γ1·u_{k+1}.

    Parameters
    ----------
    H : ndarray (n, n)
        System matrix, 1/s.
    B : ndarray (n, m)
        Input matrix.
    dt : float
        Step, s.
    N : int, optional
        Squarings of the 2^N algorithm (chosen from ‖H·Δt‖ by default; see :func:`expm_2n`).

    Examples
    --------
    >>> import numpy as np
    >>> H, B = np.array([[-1.0]]), np.array([[1.0]])
    >>> T, G0, G1 = linear_kernels(H, B, 0.1)
    >>> round(float(G0[0, 0] + G1[0, 0]), 12) == round(1 - float(T[0, 0]), 12)  # constant load
    True
    """
    H = np.asarray(H, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = H.shape[-1], B.shape[-1]
    lead = H.shape[:-2]
    M = np.zeros(lead + (n + 2 * m, n + 2 * m))
    M[..., :n, :n] = H * dt
    M[..., :n, n:n + m] = B * dt
    M[..., n:n + m, n + m:] = np.eye(m)
    E = expm_2n(M, 1.0, N)
    T = E[..., :n, :n]
    G1 = E[..., :n, n + m:]
    G0 = E[..., :n, n:n + m] - G1
    return T, G0, G1


def hermite_kernels(H, B, dt: float, N: int | None = None
                    ) -> tuple[np.ndarray, np.ndarray]:
    """T and the kernels of a load given by its values and rates at both ends of the step:
    x_{k+1} = T·x_k + K_0·u_k + K_1·Δt·u̇_k + K_2·u_{k+1} + K_3·Δt·u̇_{k+1}, the load taken as
    its cubic Hermite interpolant over the step and integrated exactly (O(Δt⁵) a step for a
    smooth load).

    Parameters
    ----------
    H : ndarray (..., n, n)
        System matrix, 1/s.
    B : ndarray (..., n, m)
        Input matrix.
    dt : float
        Step, s.
    N : int, optional
        Squarings of the 2^N algorithm.

    Returns
    -------
    T : ndarray (..., n, n)
    K : ndarray (..., 4, n, m)

    Examples
    --------
    >>> import numpy as np
    >>> H, B = np.array([[-1.0]]), np.array([[1.0]])
    >>> T, K = hermite_kernels(H, B, 0.1)
    >>> _, G0, G1 = linear_kernels(H, B, 0.1)
    >>> bool(np.allclose(K[0] + K[2], G0 + G1, rtol=1e-14))  # a constant load
    True
    """
    H = np.asarray(H, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = H.shape[-1], B.shape[-1]
    lead = np.broadcast_shapes(H.shape[:-2], B.shape[:-2])
    # expm of [[HΔt, BΔt, 0, 0, 0], [0, 0, I, 0, 0], [0, 0, 0, I, 0], [0, 0, 0, 0, I], 0]:
    # its top row holds Φ_j = ∫_0^Δt e^{H(Δt−s)}·B·σ^j/j! ds, σ = s/Δt, j = 0 … 3
    Mx = np.zeros(lead + (n + 4 * m, n + 4 * m))
    Mx[..., :n, :n] = H * dt
    Mx[..., :n, n:n + m] = B * dt
    for j in range(3):
        Mx[..., n + j * m:n + (j + 1) * m, n + (j + 1) * m:n + (j + 2) * m] = np.eye(m)
    E = expm_2n(Mx, 1.0, N)
    M0, M1, M2, M3 = (E[..., :n, n + j * m:n + (j + 1) * m] * math.factorial(j)
                      for j in range(4))
    # the Hermite basis 1 − 3σ² + 2σ³, σ − 2σ² + σ³, 3σ² − 2σ³, σ³ − σ²
    K = [M0 - 3 * M2 + 2 * M3, M1 - 2 * M2 + M3, 3 * M2 - 2 * M3, M3 - M2]
    return E[..., :n, :n], np.stack(K, axis=-3)


class Recurrence:
    """x_{k+1} = T·x_k + P_k for a batch, with T analysed once.

    The diagonalised path (T = VΛV⁻¹, one ``lfilter`` per mode) is used when the
    eigenvectors reproduce T to 1e-12 relative, the plain loop otherwise.

    Parameters
    ----------
    T : ndarray (n, n)
    modal : bool, optional
        Force (True) or forbid (False) the diagonalised path.

    Examples
    --------
    >>> import numpy as np
    >>> rec = Recurrence(np.array([[0.5]]))
    >>> x = rec(np.zeros((1, 1)), np.ones((1, 1, 3)))   # x_{k+1} = x_k/2 + 1
    >>> x[0, 0].tolist()
    [0.0, 1.0, 1.5, 1.75]
    """

    def __init__(self, T, modal: bool | None = None):
        self.T = np.asarray(T, dtype=float)
        self.modal = False
        if modal is not False:
            lam, V = np.linalg.eig(self.T)
            try:
                Vinv = np.linalg.inv(V)
                resid = np.linalg.norm((V * lam) @ Vinv - self.T) / max(
                    np.linalg.norm(self.T), 1e-300)
            except np.linalg.LinAlgError:
                Vinv, resid = None, np.inf
            self.modal = bool(modal) or resid < 1e-12
            self.lam, self.V, self.Vinv = lam, V, Vinv if np.isfinite(resid) else None

    def __call__(self, x0, P, C=None) -> np.ndarray:
        """x0 (R, n), P (n, R, S) state-major → states (R, n, S + 1), or C·x (R, p, S + 1)."""
        if self.modal:
            return _recur_modal(self.lam, self.V, self.Vinv, x0, P, C)
        n, R, S = P.shape
        X = np.empty((S + 1, n, R))
        X[0] = np.asarray(x0, dtype=float).T
        Pt = np.ascontiguousarray(np.moveaxis(P, 2, 0))  # (S, n, R)
        x = X[0]
        for k in range(S):
            x = self.T @ x + Pt[k]
            X[k + 1] = x
        X = np.transpose(X, (2, 1, 0))
        return X if C is None else np.asarray(C, dtype=float) @ X


def _run_chunks(T, x0, R, S, particular, modal, C=None) -> np.ndarray:
    """Propagate R runs in chunks of about 1e6 numbers (large temporaries cost page faults)."""
    rec = Recurrence(T, modal)
    n = rec.T.shape[0]
    X = np.empty((R, n if C is None else np.shape(C)[0], S + 1))
    size = max(1, (1 << 20) // max(1, n * S))
    for i in range(0, R, size):
        sl = slice(i, min(R, i + size))
        X[sl] = rec(x0[sl], particular(sl), C)
    return X


# Runs at which stepping all runs together (one small BLAS product per step) beats one
# ``lfilter`` per mode and run (measured: 2x at 256 runs of the 8-state half car).
BATCH_RUNS = 32


def _stepped_outputs(M, n: int, V, z0, Cz, block: int = 256) -> np.ndarray:
    """z_k = [x_k; v_k], x_{k+1} = M·z_k, y_k = Cz·z_k for R runs stepped together.

    V (S + 1, q, R) holds the inputs of every step (its last row is used by the output only),
    z0 (n, R) the first state; returns y (R, p, S + 1). The states are kept only a block of
    steps at a time, so memory is the outputs' and not the states'.
    """
    S1, q, R = V.shape
    Y = np.empty((Cz.shape[0], R, S1))  # filled a block at a time, output-major
    Z = np.empty((block, n + q, R))
    x = np.asarray(z0, dtype=float)
    for k0 in range(0, S1, block):
        b = min(S1, k0 + block) - k0
        Zb = Z[:b]
        Zb[:, n:] = V[k0:k0 + b]
        Zb[0, :n] = x
        for j in range(b - 1):  # each step writes the next state in place
            np.matmul(M, Zb[j], out=Zb[j + 1, :n])
        x = M @ Zb[b - 1]
        Y[:, :, k0:k0 + b] = np.transpose(Cz @ Zb, (1, 2, 0))
    return np.transpose(Y, (1, 0, 2))


def _recur_modal(lam, V, Vinv, x0, P, C=None):
    n, R, S = P.shape
    # one mode of each conjugate pair (imag > 0) and every real mode; x = Re Σ c_i·v_i·z_i
    tol = 1e-14 * np.abs(lam)
    keep = lam.imag > tol
    idx = np.flatnonzero(keep | (np.abs(lam.imag) <= tol))
    scale = np.where(keep[idx], 2.0, 1.0)
    W = Vinv[idx]
    k = idx.size
    z = np.empty((k, R, S + 1), dtype=complex)
    x0 = np.asarray(x0, dtype=float).T
    Pf = P.reshape(n, R * S)
    # real BLAS products only (numpy's complex @ real product does not use BLAS)
    z.real[:, :, 0], z.imag[:, :, 0] = W.real @ x0, W.imag @ x0
    z.real[:, :, 1:] = (W.real @ Pf).reshape(k, R, S)
    z.imag[:, :, 1:] = (W.imag @ Pf).reshape(k, R, S)
    for j, i in enumerate(idx):  # z_{k+1} = λ_i z_k + p_k, one C loop per mode
        z[j] = scipy.signal.lfilter([1.0], [1.0, -lam[i]], z[j], axis=-1)
    Vs = V[:, idx] * scale
    if C is not None:
        Vs = np.asarray(C, dtype=float) @ Vs
    x = (Vs @ z.reshape(k, R * (S + 1))).real
    return np.transpose(x.reshape(Vs.shape[0], R, S + 1), (1, 0, 2))


def _apply(G, u) -> np.ndarray:
    """G (n, m) applied to u (R, m, S) as one BLAS product, returned state-major (n, R, S)."""
    R, m, S = u.shape
    return (G @ np.moveaxis(u, 1, 0).reshape(m, R * S)).reshape(G.shape[0], R, S)


def _check_grid(t) -> tuple[np.ndarray, float]:
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 2:
        raise SimulationError("t", f"shape {t.shape}", "a 1-D time grid with >= 2 points")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0 or np.max(np.abs(np.diff(t) - dt)) > 1e-9 * max(1.0, abs(t[-1])):
        raise SimulationError("t", "uneven or decreasing", "evenly spaced increasing times")
    return t, dt


def _x0(x0, R: int, n: int) -> np.ndarray:
    if x0 is None:
        return np.zeros((R, n))
    x0 = np.asarray(x0, dtype=float)
    if x0.shape == (n,):
        return np.broadcast_to(x0, (R, n)).copy()
    if x0.shape == (R, n):
        return x0
    raise SimulationError("x0", f"shape {x0.shape}", f"shape ({n},) or ({R}, {n})")


def lti_gl3(H, B, t, u_gauss, *, x0=None, N: int | None = None, modal: bool | None = None,
            C=None, form: str = "quadrature") -> np.ndarray:
    """PTIM with the GL3 particular solution for an LTI system.

    Parameters
    ----------
    N : int, optional
        Squarings of the 2^N algorithm (chosen from ‖H·Δt‖ by default).
    modal : bool, optional
        Force (True) or forbid (False) the diagonalised recurrence (see :class:`Recurrence`).
        By default, with ``C`` and at least ``BATCH_RUNS`` runs, all runs are stepped
        together instead (one small matrix product per step).
    H : (n, n)
    B : (n, m)
    t : (S + 1,) uniform time grid, s
    u_gauss : (R, m, S, 3)
        Inputs at the Gauss points of every step (see :func:`gauss_times`).
    x0 : (n,) or (R, n), optional
    C : (p, n), optional
        Return C·x instead of x (cheaper when only a few outputs are wanted).
    form : {"quadrature", "product"}
        GL3 kernels: the paper's quadrature or the stiff-safe product form (see
        :func:`gl3_kernels`).

    Returns
    -------
    ndarray (R, n, S + 1), or (R, p, S + 1) with C

    Examples
    --------
    >>> import numpy as np
    >>> H, B = np.array([[-1.0]]), np.array([[1.0]])
    >>> t = np.linspace(0, 2, 21)
    >>> x = lti_gl3(H, B, t, np.ones((1, 1, 20, 3)))   # unit step from rest
    >>> bool(abs(x[0, 0, -1] - (1 - np.exp(-2.0))) < 1e-12)
    True
    """
    t, dt = _check_grid(t)
    T, K = gl3_kernels(H, B, dt, N, form)
    u = np.asarray(u_gauss, dtype=float)
    R, S = u.shape[0], t.size - 1
    if C is not None and R >= BATCH_RUNS and modal is None:
        n, m = T.shape[0], u.shape[1]
        V = np.zeros((S + 1, 3 * m, R))
        V[:S] = np.transpose(u, (2, 3, 1, 0)).reshape(S, 3 * m, R)
        M = np.hstack([T, K[0], K[1], K[2]])
        Cz = np.hstack([np.asarray(C, dtype=float), np.zeros((np.shape(C)[0], 3 * m))])
        return _stepped_outputs(M, n, V, _x0(x0, R, n).T, Cz)
    return _run_chunks(T, _x0(x0, R, T.shape[0]), R, S,
                       lambda sl: sum(_apply(K[i], u[sl, ..., i]) for i in range(3)), modal, C)


def lti_linear(H, B, t, u, *, x0=None, N: int | None = None, modal: bool | None = None,
               C=None) -> np.ndarray:
    """PTIM with the linear-load particular solution (u sampled on the grid, (R, m, S + 1)).

    Arguments and result as :func:`lti_gl3`.

    Parameters
    ----------
    H : (n, n)
    B : (n, m)
    t : (S + 1,) uniform time grid, s
    u : (R, m, S + 1)
        Inputs at the grid points.
    x0 : (n,) or (R, n), optional
    N : int, optional
        Squarings of the 2^N algorithm (chosen from ‖H·Δt‖ by default).
    modal : bool, optional
        Force (True) or forbid (False) the diagonalised recurrence (default: as
        :func:`lti_gl3`).
    C : (p, n), optional
        Return C·x instead of x.

    Examples
    --------
    >>> import numpy as np
    >>> H, B = np.array([[-1.0]]), np.array([[1.0]])
    >>> t = np.linspace(0, 2, 21)
    >>> x = lti_linear(H, B, t, np.ones((1, 1, 21)))
    >>> bool(abs(x[0, 0, -1] - (1 - np.exp(-2.0))) < 1e-12)
    True
    """
    t, dt = _check_grid(t)
    T, G0, G1 = linear_kernels(H, B, dt, N)
    u = np.asarray(u, dtype=float)
    R, S = u.shape[0], t.size - 1
    if C is not None and R >= BATCH_RUNS and modal is None:
        # w_k = x_k − G1·u_k obeys w_{k+1} = T·w_k + (T·G1 + G0)·u_k: one input per step
        C = np.asarray(C, dtype=float)
        V = np.ascontiguousarray(np.transpose(u, (2, 1, 0)))
        w0 = _x0(x0, R, T.shape[0]).T - G1 @ V[0]
        return _stepped_outputs(np.hstack([T, T @ G1 + G0]), T.shape[0], V, w0,
                                np.hstack([C, C @ G1]))
    return _run_chunks(T, _x0(x0, R, T.shape[0]), R, S,
                       lambda sl: _apply(G0, u[sl, :, :-1]) + _apply(G1, u[sl, :, 1:]), modal, C)


def _ltv_loop(T, x0, P):
    n, R, S = P.shape
    X = np.empty((S + 1, n, R))
    X[0] = np.asarray(x0, dtype=float).T
    Pt = np.ascontiguousarray(np.moveaxis(P, 2, 0))  # (S, n, R)
    x = X[0]
    for k in range(S):
        x = T[k] @ x + Pt[k]
        X[k + 1] = x
    return np.transpose(X, (2, 1, 0))


def ltv_gl3(H_steps, B_steps, t, u_gauss, *, x0=None, N: int | None = None) -> np.ndarray:
    """PTIM-GL3 for a linear time-varying system, H and B frozen over each step.

    Parameters
    ----------
    x0 : (n,) or (R, n), optional
    N : int, optional
        Squarings of the 2^N algorithm (chosen per step from ‖H·Δt‖ by default).
    H_steps : (S, n, n)
        System matrix of each step (e.g. evaluated at the step midpoint).
    B_steps : (S, n, m)
    t : (S + 1,) uniform grid, s
    u_gauss : (R, m, S, 3)

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 11)
    >>> H = np.full((10, 1, 1), -1.0); B = np.ones((10, 1, 1))
    >>> x = ltv_gl3(H, B, t, np.ones((1, 1, 10, 3)))
    >>> bool(abs(x[0, 0, -1] - (1 - np.exp(-1.0))) < 1e-12)
    True
    """
    t, dt = _check_grid(t)
    T, K = gl3_kernels(H_steps, B_steps, dt, N)  # (S, n, n), (S, 3, n, m)
    u = np.asarray(u_gauss, dtype=float)
    P = np.einsum("sinm,rmsi->nrs", K, u, optimize=True)
    return _ltv_loop(T, _x0(x0, u.shape[0], T.shape[-1]), P)


def ltv_linear(H_steps, B_steps, t, u, *, x0=None, N: int | None = None) -> np.ndarray:
    """PTIM linear-load form for an LTV system with H and B frozen over each step.

    Parameters
    ----------
    H_steps : (S, n, n)
        System matrix of each step.
    B_steps : (S, n, m)
    t : (S + 1,) uniform grid, s
    u : (R, m, S + 1)
        Inputs at the grid points.
    x0 : (n,) or (R, n), optional
    N : int, optional
        Squarings of the 2^N algorithm.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 11)
    >>> H = np.full((10, 1, 1), -1.0); B = np.ones((10, 1, 1))
    >>> x = ltv_linear(H, B, t, np.ones((1, 1, 11)))
    >>> bool(abs(x[0, 0, -1] - (1 - np.exp(-1.0))) < 1e-12)
    True
    """
    t, dt = _check_grid(t)
    T, G0, G1 = linear_kernels(H_steps, B_steps, dt, N)
    u = np.asarray(u, dtype=float)
    P = (np.einsum("snm,rms->nrs", G0, u[:, :, :-1], optimize=True)
         + np.einsum("snm,rms->nrs", G1, u[:, :, 1:], optimize=True))
    return _ltv_loop(T, _x0(x0, u.shape[0], T.shape[-1]), P)


def _phi_blocks(M, dt):
    """e^{M·dt} and dt·φ1(M·dt) from one exponential of [[M·dt, dt·I], [0, 0]] (stacked)."""
    n = M.shape[-1]
    Z = np.zeros(M.shape[:-2] + (2 * n, 2 * n))
    Z[..., :n, :n] = M * dt
    Z[..., :n, n:] = dt * np.eye(n)
    E = expm_2n(Z, 1.0)
    return E[..., :n, :n], E[..., :n, n:]


def ltv_cf4(H_nodes, B_nodes, t, u_nodes, *, x0=None) -> np.ndarray:
    """Fourth-order commutator-free Magnus integrator for ẋ = H(t)·x + B(t)·u(t).

    With H_i, f_i = B_i·u_i at the Gauss points t_k + c_i·Δt (c = 1/2 ∓ √3/6) and
    α1 = 1/4 + √3/6, α2 = 1/4 − √3/6, each step applies the augmented exponentials
    ``exp(Δt·[[α1H1 + α2H2, α1f1 + α2f2], [0, 0]])`` and then
    ``exp(Δt·[[α2H1 + α1H2, α2f1 + α1f2], [0, 0]])`` (Blanes & Moan's CF4 of the system with
    the forcing as an extra state): O(Δt⁴) for smooth H, B and u, exact for constant ones.

    Parameters
    ----------
    H_nodes : (S, 2, n, n)
    B_nodes : (S, 2, n, m)
    t : (S + 1,) uniform grid, s
    u_nodes : (R, m, S, 2)
        Inputs at the two Gauss points of every step.
    x0 : (n,) or (R, n), optional

    Returns
    -------
    ndarray (R, n, S + 1)

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0, 1, 101)
    >>> tg = t[:-1, None] + (0.5 + np.array([-1, 1]) * np.sqrt(3) / 6) * 0.01  # Gauss nodes
    >>> H = -tg[:, :, None, None]; B = np.zeros((100, 2, 1, 1))
    >>> x = ltv_cf4(H, B, t, np.zeros((1, 1, 100, 2)), x0=np.ones(1))   # ẋ = −t·x
    >>> bool(abs(x[0, 0, -1] - np.exp(-0.5)) < 1e-9)
    True
    """
    t, dt = _check_grid(t)
    H = np.asarray(H_nodes, dtype=float)
    B = np.asarray(B_nodes, dtype=float)
    u = np.asarray(u_nodes, dtype=float)
    a1, a2 = 0.25 + math.sqrt(3) / 6, 0.25 - math.sqrt(3) / 6
    E1, F1 = _phi_blocks(a1 * H[:, 0] + a2 * H[:, 1], dt)
    E2, F2 = _phi_blocks(a2 * H[:, 0] + a1 * H[:, 1], dt)
    f = np.einsum("sinm,rmsi->isnr", B, u, optimize=True)  # (2, S, n, R)
    g1 = a1 * f[0] + a2 * f[1]
    g2 = a2 * f[0] + a1 * f[1]
    S, n, R = g1.shape
    X = np.empty((S + 1, n, R))
    X[0] = _x0(x0, R, n).T
    x = X[0]
    p1 = F1 @ g1  # (S, n, R)
    p2 = F2 @ g2
    T2 = E2
    for k in range(S):
        x = T2[k] @ (E1[k] @ x + p1[k]) + p2[k]
        X[k + 1] = x
    return np.transpose(X, (2, 1, 0))
