"""LQR as the H2 state-feedback LMI (cross-checked against ``control.lqr``).

Performance output (all rows of the normalised generalized plant, with weights):
``z = [z̈_c, ρ_φ·φ̈_c, ρ_s·stroke_f, ρ_s·stroke_r, ρ_t·load_f, ρ_t·load_r, ρ_u·force_f,
ρ_u·force_r] = C1·x + D12·u``. The H2 LMI (scaled units, X ≻ 0, Y = K·X):

    min trace(Z)  s.t.  He(AX + B2Y) + B1B1ᵀ + εI ≺ 0,   [[Z, C1X + D12Y], [*, X]] ≻ 0

gives the H2-optimal full-information gain, which is the LQR gain for Q = C1ᵀC1,
R = D12ᵀD12, N = C1ᵀD12 whatever the disturbance input (εI makes X well conditioned without
changing the optimal gain).
"""

from __future__ import annotations

import math
import time

import control
import cvxpy as cp
import numpy as np

from ..errors import DesignError
from ..vehicle import HalfCar
from .lmi import Design, check_band, closed_loop, scale_plant, solve, verify
from .plant import CONSTRAINED, PERFORMANCE, Constraints, plant

__all__ = ["design_lqr", "lqr_weights"]

DEFAULT_WEIGHTS = {"pitch": 0.5, "stroke": 1.0, "load": 1.0, "force": 0.1}


def lqr_weights(P: control.StateSpace, weights: dict | None = None):
    """C1, D12 of the weighted performance output in original units."""
    w = dict(DEFAULT_WEIGHTS)
    if weights:
        unknown = set(weights) - set(w)
        if unknown:
            raise DesignError(f"unknown LQR weight(s) {sorted(unknown)}; known: {sorted(w)}")
        w.update(weights)
    rho = [1.0, w["pitch"], w["stroke"], w["stroke"], w["load"], w["load"], w["force"],
           w["force"]]
    out = list(P.output_labels)
    rows = [out.index(n) for n in PERFORMANCE + CONSTRAINED]
    C = np.asarray(P.C)[rows] * np.array(rho)[:, None]
    D = np.asarray(P.D)[rows][:, 2:] * np.array(rho)[:, None]
    return C, D


def design_lqr(car: HalfCar | None = None, constraints: Constraints | None = None,
               weights: dict | None = None, report_band=(4.0, 7.0)) -> Design:
    """LQR/H2 state feedback by the H2 LMI, cross-checked against ``control.lqr``.

    ``weights``: ``pitch``, ``stroke``, ``load``, ``force`` (defaults in
    :data:`DEFAULT_WEIGHTS`) multiply the normalised outputs. The LMI gain must equal
    ``-control.lqr(A, B2, Q, R, N)[0]`` to 1e-3 relative, or DesignError.
    """
    car = HalfCar() if car is None else car
    constraints = Constraints() if constraints is None else constraints
    band = check_band(report_band)
    P = plant(car, constraints)
    C1, D12 = lqr_weights(P, weights)
    w_s = 2 * math.pi * 5.0
    S = scale_plant(P, ["z_c_ddot"], constraints, w_s)
    Si = np.diag(1 / S.S)
    C1s, D12s = C1 @ Si, D12 * 1e3  # force in kN
    n, m, p = S.A.shape[0], S.B2.shape[1], C1.shape[0]
    X = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    Z = cp.Variable((p, p), symmetric=True)
    AX = S.A @ X + S.B2 @ Y
    eps = 1e-6
    cons = [AX + AX.T + S.B1 @ S.B1.T + eps * np.eye(n) << 0,
            cp.bmat([[Z, C1s @ X + D12s @ Y], [(C1s @ X + D12s @ Y).T, X]]) >> 0,
            X >> 1e-9 * np.eye(n)]
    prob = cp.Problem(cp.Minimize(cp.trace(Z)), cons)
    t0 = time.perf_counter()
    status = solve(prob, "H2 LMI", "check the weights (force weight must be > 0)")
    elapsed = time.perf_counter() - t0
    K = S.unscale_gain(Y.value @ np.linalg.inv(X.value))
    # cross-check against the Riccati solution of python-control (u = −K_lqr·x)
    A, B2 = np.asarray(P.A), np.asarray(P.B)[:, 2:]
    K_lqr, _, _ = control.lqr(A, B2, C1.T @ C1, D12.T @ D12, C1.T @ D12)
    rel = float(np.linalg.norm(K + K_lqr) / np.linalg.norm(K_lqr))
    if rel > 1e-3:
        raise DesignError(f"H2 LMI gain differs from control.lqr by {rel:.2e} (relative); "
                          "the solver result is not trustworthy")
    h2 = math.sqrt(max(prob.value, 0.0) * w_s)  # time scaling: ‖G‖₂² scales with ω_s
    cl = closed_loop(car, K, name="lqr")
    fig = verify(car, K, constraints, band, None, "none", cl)
    solver = {"name": "CLARABEL", "status": status, "time_s": elapsed,
              "lqr_relative_difference": rel}
    return Design(K, cl, h2, "lqr", band, solver, fig)
