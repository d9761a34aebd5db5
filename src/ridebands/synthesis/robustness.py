"""Robust stability over the payload (layer 6): the exact test by the guardian map
(:func:`payload_stability`) and the common quadratic Lyapunov function of vertex loops
(:func:`quadratic_stability`), the certificates of the ``robust`` design
(:mod:`ridebands.synthesis.realistic`).
"""

from __future__ import annotations

import math

import control
import cvxpy as cp
import numpy as np

from ..checks import check_positive, renamed
from ..errors import DesignError, ParameterTypeError
from ..vehicles import VehicleParameters
from ..vehicles.hardware import Actuator, Payload, Sensors
from .comfort_plants import output_feedback_loop
from .designs import _vehicle
from .lmi import solve

__all__ = ["payload_stability", "quadratic_stability"]


def quadratic_stability(loops, margin: float = 0.0) -> dict:
    """A common quadratic Lyapunov function of vertex closed loops: P ≻ 0 with
    A_iᵀP + P·A_i + 2·margin·P ≺ 0 for every i (one LMI; by convexity it holds on the whole
    polytope of the A_i).

    Parameters
    ----------
    loops : list of control.StateSpace
    margin : float
        Decay rate, 1/s.

    Returns
    -------
    dict
        ``certified`` (bool), ``status`` (the solver's), ``time_s``.

    Examples
    --------
    >>> import control
    >>> loops = [control.ss([[-1.0]], [[1.0]], [[1.0]], [[0.0]]),
    ...          control.ss([[-3.0]], [[1.0]], [[1.0]], [[0.0]])]
    >>> quadratic_stability(loops, margin=0.5)["certified"]
    True
    """
    import scipy.linalg

    from .verify import deflate_kinematic

    # a kinematic mode (the full car's warp, λ = 0 in every vertex, reached by nothing) is
    # not the controller's to stabilise: it is moved aside as in the verification
    As = [np.asarray(deflate_kinematic(sys).A, dtype=float) for sys in loops]
    n = As[0].shape[0]
    alpha = check_positive("margin", margin, allow_zero=True)
    # precondition: in the coordinates where the vertex mean's Lyapunov matrix (with the
    # margin) is the identity, the common certificate is sought near I — the states span
    # metres to newtons and the raw LMI is beyond the solver's accuracy
    Am = np.mean(As, axis=0) + alpha * np.eye(n)
    try:
        P0 = scipy.linalg.solve_continuous_lyapunov(Am.T, -np.eye(n))
        L = np.linalg.cholesky(0.5 * (P0 + P0.T)).T  # P0 = Lᵀ·L
        Li = np.linalg.inv(L)
    except (np.linalg.LinAlgError, ValueError):
        return {"certified": False, "status": "the vertex mean is not stable with the margin",
                "time_s": math.nan}
    Ts = [L @ A @ Li + alpha * np.eye(n) for A in As]
    P = cp.Variable((n, n), symmetric=True)
    t = cp.Variable()
    eps = 1e-3  # strictness, against P ⪰ I (the mean alone meets it with 1, at P = I)
    cons = [P >> np.eye(n), P << t * np.eye(n)]
    cons += [T.T @ P + P @ T << -eps * np.eye(n) for T in Ts]
    prob = cp.Problem(cp.Minimize(t), cons)
    try:
        res = solve(prob, "quadratic stability LMI", "the vertices have no common certificate")
    except DesignError as e:
        return {"certified": False, "status": str(e), "time_s": math.nan}
    # the certificate checked independently of the solver (a congruence keeps definiteness:
    # Lᵀ·(T̃ᵀP̃ + P̃T̃)·L = AᵀP + PA + 2αP with P = Lᵀ·P̃·L)
    Pt = 0.5 * (np.asarray(P.value) + np.asarray(P.value).T)
    worst = max(float(np.linalg.eigvalsh(T.T @ Pt + Pt @ T).max()) for T in Ts)
    ok = worst < 0 and float(np.linalg.eigvalsh(Pt).min()) > 0
    return {"certified": bool(ok), "status": res.status, "time_s": res.time_s,
            "condition": float(t.value), "max_eig": worst}


@renamed(car="vehicle")
def payload_stability(vehicle: VehicleParameters, K: control.StateSpace,
                      actuator: Actuator | None = None, sensors: Sensors | None = None,
                      payload: Payload | None = None, margin: float = 0.0) -> dict:
    """Exact robust stability of an output-feedback loop over the payload interval by the
    guardian map (Saydy, Tits & Abed 1990).

    The sprung mass and its inertias scale together by s, so the loop's A is affine in
    δ = 1/s − 1: A(δ) = A0 + δ·A1, A1 = E·Fᵀ of the rank r of the body's rows. Every
    eigenvalue of A(δ) + α·I stays left of the axis on the δ interval iff it does at δ = 0
    and the Kronecker sum S(δ) = A_α(δ) ⊕ A_α(δ) (eigenvalues λ_i + λ_j) is nonsingular on
    the interval (an eigenvalue reaching the axis makes λ_i + λ̄_i, or 2λ_i, zero). With
    S(δ) = S0 + δ·U·Vᵀ, S(δ) is singular exactly when −1/δ is an eigenvalue of the
    2rn × 2rn matrix Vᵀ·S0⁻¹·U, whose columns are Sylvester solutions — no gridding.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    K : control.StateSpace
        The controller (measurements → commands).
    actuator, sensors, payload : optional
    margin : float
        Decay rate α, 1/s.

    Returns
    -------
    dict
        ``certified``, ``status``, ``time_s``, ``crossings`` (the δ where the loop reaches
        the margin, as sprung-mass ratios; empty when certified), ``affine_error``.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = rb.synthesis.design_h2_of(rb.QuarterCar())
    >>> payload_stability(rb.QuarterCar(), d.controller, payload=Payload(0.3))["certified"]
    True
    """
    import time

    import scipy.linalg

    from .verify import deflate_kinematic

    t0 = time.perf_counter()
    vehicle = _vehicle(vehicle)
    if not isinstance(K, control.StateSpace):
        raise ParameterTypeError("K", K, "a control.StateSpace controller (measurements → "
                                 "commands), e.g. a Design's .controller")
    payload = Payload() if payload is None else payload
    if not isinstance(payload, Payload):
        raise ParameterTypeError("payload", payload, "a ridebands.synthesis.Payload")
    alpha = check_positive("margin", margin, allow_zero=True)
    lo, hi = payload.vehicles(vehicle)
    f = "m_s" if vehicle.kind == "quarter" else "m_c"

    def a_of(v):
        loop = output_feedback_loop(v, K, actuator, sensors, "guardian")
        return np.asarray(deflate_kinematic(loop).A, dtype=float)

    A0, Alo, Ahi = a_of(vehicle), a_of(lo), a_of(hi)
    d_lo = getattr(vehicle, f) / getattr(lo, f) - 1.0
    d_hi = getattr(vehicle, f) / getattr(hi, f) - 1.0
    A1 = (Alo - A0) / d_lo
    err = float(np.abs(A0 + d_hi * A1 - Ahi).max() / max(np.abs(Ahi).max(), 1e-300))
    n = A0.shape[0]
    out = {"certified": False, "time_s": math.nan, "crossings": [], "affine_error": err}
    if err > 1e-8:
        out["status"] = f"the loop is not affine in 1/m (error {err:.1e})"
        return out
    Aa = A0 + alpha * np.eye(n)
    if np.linalg.eigvals(Aa).real.max() >= 0:
        out.update(status="the nominal loop misses the margin",
                   time_s=time.perf_counter() - t0)
        return out
    u_, sv, vt = np.linalg.svd(A1)
    r = int(np.sum(sv > 1e-12 * sv[0])) if sv.size and sv[0] > 0 else 0
    if r == 0:
        out.update(certified=True, status="the loop does not depend on the payload",
                   time_s=time.perf_counter() - t0)
        return out
    E, F = u_[:, :r] * sv[:r], vt[:r].T  # A1 = E·Fᵀ
    eye = np.eye(n)
    # S(δ) = Aa ⊗ I + I ⊗ Aa + δ·(A1 ⊗ I + I ⊗ A1); column-major vec: vec(M·X + X·Mᵀ) =
    # (I ⊗ M + M ⊗ I)·vec(X), so S0⁻¹·vec(C) = vec(X) with Aa·X + X·Aaᵀ = C
    U = np.hstack([np.kron(E, eye), np.kron(eye, E)])  # A1 ⊗ I = (E ⊗ I)(F ⊗ I)ᵀ
    V = np.hstack([np.kron(F, eye), np.kron(eye, F)])
    # scipy.linalg.solve_sylvester's steps with the one real Schur form Aa = Q·R·Qᵀ shared by
    # every column (it would recompute two Schur forms a column): R·Y + Y·Rᵀ = Qᵀ·C·Q
    R, Q = scipy.linalg.schur(Aa, output="real")
    trsyl, = scipy.linalg.get_lapack_funcs(("trsyl",), (R,))
    Cs = U.T.reshape(-1, n, n).transpose(0, 2, 1)  # column j as its n × n matrix (order F)
    F = Q.T @ Cs @ Q
    Y = np.empty_like(F)
    for j in range(F.shape[0]):
        y, scale, info = trsyl(R, R, F[j], tranb="C")
        if info < 0:
            raise np.linalg.LinAlgError(f"trsyl: illegal value in argument {-info}")
        Y[j] = scale * y
    Z = (Q @ Y @ Q.T).transpose(0, 2, 1).reshape(-1, n * n).T
    mu = np.linalg.eigvals(V.T @ Z)
    tol = 1e-6 * max(float(np.abs(mu).max()), 1e-300)
    real = mu[(np.abs(mu.imag) <= tol) & (np.abs(mu.real) > tol)].real
    deltas = -1.0 / real
    inside = np.sort(deltas[(deltas >= min(d_lo, d_hi)) & (deltas <= max(d_lo, d_hi))])
    out["time_s"] = time.perf_counter() - t0
    if inside.size:
        # λ_i + λ_j and λ_j + λ_i: every crossing appears twice
        out["crossings"] = sorted({round(float(1.0 / (1.0 + d)), 10) for d in inside})
        out["status"] = ("the loop reaches the margin at sprung-mass ratio "
                         + ", ".join(f"{x:.3f}" for x in out["crossings"]))
        return out
    out.update(certified=True, status=f"no eigenvalue reaches Re λ = −{alpha:g} 1/s for "
               f"sprung-mass ratios {1 - payload.mass:g} … {1 + payload.mass:g} "
               f"(guardian map, rank {r})")
    return out
