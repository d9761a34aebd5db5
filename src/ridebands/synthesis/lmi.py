"""Shared machinery of the LMI designs: scaling, solving with Clarabel, the closed loop, and
the verification every design must pass (independent of its certificate)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import control
import cvxpy as cp
import numpy as np

from ..errors import DesignError, ParameterError
from ..vehicle import VELOCITY_STATES, HalfCar
from .plant import U_INPUTS, W_INPUTS, Constraints

__all__ = ["Design", "Scaled", "scale_plant", "solve", "closed_loop", "band_peak",
           "hinf_norm", "verify", "check_band"]

#: state scaling to well-conditioned units: deflections in cm, tire deflections in mm
STATE_SCALE = np.array([100.0, 100.0, 1000.0, 1000.0, 1.0, 1.0, 1.0, 1.0])
FORCE_SCALE = 1e-3  # N -> kN
#: Clarabel tolerances of the H∞ scalar searches: 1e-6 on the gap moves the certified γ in the
#: 3rd digit and saves a third of the iterations; the verification does not rely on the
#: certificate's precision (LQR keeps the defaults: its gain is checked against control.lqr)
SEARCH_OPTIONS = {"tol_gap_abs": 1e-6, "tol_gap_rel": 1e-6, "tol_feas": 1e-7}


@dataclass
class Design:
    """A verified state-feedback design u = K·x.

    Attributes
    ----------
    K : ndarray (2, 8)
        Gain, N per state unit; rows ``inputs``, columns ``states``.
    closed_loop : control.StateSpace
        Inputs q_f_dot, q_r_dot; outputs z_c_ddot, phi_c_ddot, defl_f, defl_r, tire_f,
        tire_r, u_f, u_r.
    bound : float
        The certified bound of the synthesis (γ for H∞ designs, the H2 norm for LQR).
    method : str
    band_hz : tuple or None
    solver : dict
        Solver name, status, time and the scalars of the search.
    verified : dict
        Figures of :func:`verify`.
    """

    K: np.ndarray
    closed_loop: control.StateSpace
    bound: float
    method: str
    band_hz: tuple | None
    solver: dict
    verified: dict = field(default_factory=dict)
    states: list = field(default_factory=lambda: list(VELOCITY_STATES))
    inputs: list = field(default_factory=lambda: list(U_INPUTS))
    extra: dict = field(default_factory=dict)

    def gain(self, v: float | None = None) -> np.ndarray:
        """The gain (for a scheduled design, interpolated at speed v)."""
        return self.K

    def to_dict(self) -> dict:
        """The JSON interface of ``ridebands design --json``."""
        return {"method": self.method, "band_hz": list(self.band_hz) if self.band_hz else None,
                "states": list(self.states), "inputs": list(self.inputs),
                "K": np.asarray(self.K).tolist(), "bound": float(self.bound),
                "verified": {k: _json(v) for k, v in self.verified.items()},
                "solve_time_s": float(self.solver.get("time_s", 0.0)),
                "solver": self.solver.get("name", "CLARABEL"), **self.extra}


def _json(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, np.ndarray):
        return v.tolist()
    return v


def check_band(band_hz) -> tuple[float, float]:
    """Validate a frequency band (f1, f2) Hz with 0 < f1 < f2 <= 50."""
    try:
        f1, f2 = (float(b) for b in band_hz)
    except (TypeError, ValueError):
        raise ParameterError("band_hz", band_hz, "two frequencies (f1, f2) in Hz") from None
    if not (0 < f1 < f2 <= 50.0):
        raise DesignError(f"band_hz = ({f1}, {f2}) is not allowed: 0 < f1 < f2 <= 50 Hz")
    return f1, f2


@dataclass
class Scaled:
    """The plant in scaled units (time by ω_s, deflections in cm and mm, force in kN)."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray  # performance rows
    D12: np.ndarray
    Cc: np.ndarray  # constrained state rows (stroke, load)
    Dc: np.ndarray
    S: np.ndarray  # x_s = S·x
    w_s: float  # time scale, rad/s
    force_limit: float  # in kN (1/force-row gain)
    energy: float  # disturbance energy in scaled time

    def unscale_gain(self, Ks: np.ndarray) -> np.ndarray:
        """u = K·x from u_s = K_s·x_s."""
        return Ks @ np.diag(self.S) / FORCE_SCALE


def scale_plant(P: control.StateSpace, performance, constraints: Constraints,
                w_s: float) -> Scaled:
    """Scaled matrices of the generalized plant for the LMIs (REFERENCE.md §7: unscaled,
    Clarabel reports numerical errors)."""
    A, B = np.asarray(P.A), np.asarray(P.B)
    C, D = np.asarray(P.C), np.asarray(P.D)
    out = list(P.output_labels)
    perf = [out.index(n) for n in performance]
    cons = [out.index(n) for n in ("stroke_f", "stroke_r", "load_f", "load_r")]
    S = STATE_SCALE
    Si = np.diag(1 / S)
    As = np.diag(S) @ A @ Si / w_s
    B1 = np.diag(S) @ B[:, :2] / w_s
    B2 = np.diag(S) @ B[:, 2:] / (FORCE_SCALE * w_s)
    C1 = C[perf] @ Si
    D12 = D[perf][:, 2:] / FORCE_SCALE
    Cc = C[cons] @ Si
    Dc = D[cons][:, 2:] / FORCE_SCALE
    if np.any(Dc != 0):
        raise DesignError("constrained outputs with feedthrough from u are not supported")
    return Scaled(As, B1, B2, C1, D12, Cc, Dc, S, w_s, constraints.force * FORCE_SCALE,
                  constraints.energy * w_s)


def solve(problem: cp.Problem, what: str, relax: str, options: dict | None = None) -> str:
    """Solve with Clarabel; raise DesignError unless the status is optimal (or optimal but
    inaccurate: every design is verified independently afterwards). Returns the status."""
    if "CLARABEL" not in cp.installed_solvers():
        raise DesignError("the Clarabel solver is not installed (pip install clarabel)")
    try:
        problem.solve(solver=cp.CLARABEL, **(options or {}))
    except cp.error.SolverError as e:
        raise DesignError(f"{what}: Clarabel failed ({e}); {relax}") from None
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE):
        raise DesignError(f"{what}: solver status {problem.status}; {relax}")
    return problem.status


def closed_loop(car: HalfCar, K: np.ndarray, name: str = "closed_loop") -> control.StateSpace:
    """The closed loop u = K·x built with ``control.interconnect`` (names kept).

    Inputs q_f_dot, q_r_dot; outputs z_c_ddot, phi_c_ddot, defl_f, defl_r, tire_f, tire_r,
    u_f, u_r (N).
    """
    from ..vehicle import half_car_model

    base = half_car_model(car, actuators=True, road_input="velocity")
    n = base.nstates
    with_states = control.ss(base.A, base.B, np.vstack([base.C, np.eye(n)]),
                             np.vstack([base.D, np.zeros((n, base.ninputs))]),
                             states=base.state_labels, inputs=base.input_labels,
                             outputs=list(base.output_labels) + [f"x_{s}" for s in
                                                                  base.state_labels],
                             name="car")
    gain = control.ss([], [], [], np.asarray(K, dtype=float),
                      inputs=[f"x_{s}" for s in base.state_labels], outputs=U_INPUTS,
                      name="K")
    cl = control.interconnect([with_states, gain], inputs=W_INPUTS,
                              outputs=list(base.output_labels) + U_INPUTS, name=name,
                              check_unused=False)
    # the interconnection must equal A + B2·K (python-control and the algebra agree)
    A_ref = np.asarray(base.A) + np.asarray(base.B)[:, 2:] @ K
    if not np.allclose(np.asarray(cl.A), A_ref, rtol=1e-9, atol=1e-9 * np.abs(A_ref).max()):
        raise DesignError("closed loop from control.interconnect disagrees with A + B2·K")
    return cl


def band_peak(sys: control.StateSpace, band_hz, outputs=("z_c_ddot",), points: int = 4001
              ) -> tuple[float, float]:
    """Largest σ̄ of the road-velocity → ``outputs`` transfer over a band by a dense sweep.

    Returns (peak, frequency of the peak in Hz).
    """
    f = np.linspace(band_hz[0], band_hz[1], points)
    sv = _sigma_max(sys[list(outputs), W_INPUTS], f)
    k = int(np.argmax(sv))
    return float(sv[k]), float(f[k])


def _sigma_max(sub: control.StateSpace, f) -> np.ndarray:
    """Largest singular value of sub(j2πf) at every f (one stacked SVD)."""
    H = np.asarray(sub(2j * np.pi * np.atleast_1d(f)))
    H = H.reshape(sub.noutputs, sub.ninputs, -1)
    return np.linalg.svd(np.moveaxis(H, -1, 0), compute_uv=False)[:, 0]


def hinf_norm(sys: control.StateSpace, outputs=("z_c_ddot",), fmax: float = 500.0) -> float:
    """Full-band H∞ norm of road velocity → ``outputs``: dense log sweep, then refinement."""
    import scipy.optimize

    sub = sys[list(outputs), W_INPUTS]

    def sv(f):
        return float(_sigma_max(sub, f)[0])

    f = np.geomspace(1e-3, fmax, 6000)
    vals = _sigma_max(sub, f)
    k = int(np.argmax(vals))
    lo, hi = f[max(k - 1, 0)], f[min(k + 1, f.size - 1)]
    r = scipy.optimize.minimize_scalar(lambda x: -sv(x), bounds=(lo, hi), method="bounded",
                                       options={"xatol": 1e-9})
    return max(float(vals[k]), -float(r.fun), float(np.abs(np.atleast_2d(sub.dcgain())).max()))


def verify(car: HalfCar, K: np.ndarray, constraints: Constraints, band_hz, bound: float | None,
           bound_kind: str, cl: control.StateSpace | None = None, scenario=None,
           simulate_fn=None) -> dict:
    """Figures of a design, computed independently of its certificate.

    Closed-loop eigenvalues; in-band peak by a dense sweep (and the passive car's); full-band
    H∞ norm; energy-to-peak bounds of the constraints from the controllability Gramian; a
    time-domain run of the paper's case (class C, from rest at 2 m/s², 14 s, seed 0) with
    peak stroke, tire-load ratio and force. Raises DesignError if the design is unstable (or
    inside the margin), breaks a limit in the time-domain run, or if the sweep contradicts a
    band certificate.
    """
    from ..scenario import Scenario
    from ..vehicle import half_car_model

    cl = closed_loop(car, K) if cl is None else cl
    lam = np.linalg.eigvals(np.asarray(cl.A))
    max_re = float(np.max(lam.real))
    if max_re > -constraints.margin:
        raise DesignError(f"closed loop not stable with margin: max Re λ = {max_re:.3g} 1/s "
                          f"(required <= {-constraints.margin}); relax the constraints or the band")
    passive = half_car_model(car, road_input="velocity")
    peak, f_peak = band_peak(cl, band_hz) if band_hz else (float("nan"), float("nan"))
    ppeak, _ = band_peak(passive, band_hz) if band_hz else (float("nan"), float("nan"))
    if bound_kind == "band" and peak > bound * (1 + 1e-3) + 1e-9:
        raise DesignError(f"in-band peak {peak:.4g} exceeds the certified bound {bound:.4g}: "
                          "the solver result is not trustworthy")
    hinf = hinf_norm(cl)
    if bound_kind == "hinf" and hinf > bound * (1 + 1e-3) + 1e-9:
        raise DesignError(f"H∞ norm {hinf:.4g} exceeds the certified bound {bound:.4g}")
    # energy-to-peak bounds: |c·x(t)|² <= E·c·X·cᵀ with X the controllability Gramian
    A = np.asarray(cl.A)
    B1 = np.asarray(cl.B)
    X = control.lyap(A, B1 @ B1.T)
    out = list(cl.output_labels)
    Ccl = np.asarray(cl.C)
    sf, sr = car.static_tire_loads
    lim = {"defl_f": constraints.stroke, "defl_r": constraints.stroke,
           "tire_f": constraints.tire_load_ratio * sf, "tire_r": constraints.tire_load_ratio * sr,
           "u_f": constraints.force, "u_r": constraints.force}
    gram = {k: float(math.sqrt(constraints.energy * Ccl[out.index(k)] @ X @ Ccl[out.index(k)])
                     / v) for k, v in lim.items()}
    sc = Scenario() if scenario is None else scenario
    t = sc.time_grid()
    from ..simulate import simulate

    r = (simulate_fn or (lambda: simulate(cl, sc.wheel_inputs(), t)))()
    peaks = check_limits(car, constraints, {k: r.outputs[out.index(k)] for k in lim},
                         "time-domain check of the paper's case failed")
    return {"band_peak": peak, "band_peak_hz": f_peak, "passive_band_peak": ppeak, "hinf": hinf,
            "max_real_eig": max_re, **peaks, "gramian_bound_ratio": gram}


def check_limits(car: HalfCar, constraints: Constraints, y: dict, what: str) -> dict:
    """Peak stroke, tire-load ratio and force of time series ``y`` (defl_f, defl_r, tire_f,
    tire_r, u_f, u_r); DesignError naming every broken limit."""
    sf, sr = car.static_tire_loads
    stroke = float(max(np.max(np.abs(y["defl_f"])), np.max(np.abs(y["defl_r"]))))
    load = float(max(np.max(np.abs(y["tire_f"])) / sf, np.max(np.abs(y["tire_r"])) / sr))
    force = float(max(np.max(np.abs(y["u_f"])), np.max(np.abs(y["u_r"]))))
    broken = []
    if stroke > constraints.stroke:
        broken.append(f"stroke {stroke:.4f} m > {constraints.stroke} m")
    if load > constraints.tire_load_ratio:
        broken.append(f"tire-load ratio {load:.3f} > {constraints.tire_load_ratio}")
    if force > constraints.force:
        broken.append(f"force {force:.0f} N > {constraints.force} N")
    if broken:
        raise DesignError(f"{what}: " + "; ".join(broken)
                          + " — tighten the energy bound or relax the band")
    return {"stroke_peak_m": stroke, "tire_load_ratio_peak": load, "force_peak_n": force}

