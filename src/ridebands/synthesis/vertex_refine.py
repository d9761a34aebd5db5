"""A fixed-order output-feedback controller optimised directly over several plants (layer 6):
the refinement of ``design_robust(..., refine=True)`` (docs/control.md, "Realistic designs").

The controller keeps an observer form on a model interpolated between two plants,
``Ak = A(θ) + B2(θ)·Ck − Bk·C2(θ) + E0`` (``E0`` makes the warm start exact), with ``Bk``,
``Ck`` and ``θ`` free: the LQG controllers are points of this set (Bk, Ck their Kalman and
regulator gains), its other points are not LQG. The problem is

    min t  s.t.  J_obj,v(K) / s_v <= t,  J_lim,v,i(K) <= β_i²  at every plant v,

every J an H2 norm squared (one Lyapunov equation per plant for the Gramian, one per row
group for its adjoint, all on one real Schur form, the gradients in closed form), solved by
scipy's trust-constr. Each gain is scaled by its own size and the epigraph variable t by a
few % of its start. A point where a loop is unstable breaks every constraint and the trust
region shrinks; SLSQP, whose line search accepts a step after a few halvings, ended on such
points in two of three variants on the paper case ("singular matrix E"); the raw (Ak, Bk, Ck),
whose entries span 1e-3…1e7, did not move at all. Nothing here certifies robustness between
the plants: the caller does (the guardian map), and verifies the limits in the time domain.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import control
import numpy as np
import scipy.linalg as sla
import scipy.optimize as so

from ..comfort import seat_axes
from ..errors import LimitViolation
from ..motion import ConstantSpeed
from ..stochastic import comfort_value
from ..vehicles import vehicle_model
from .comfort_plants import output_feedback_loop
from .verify import verify_design

__all__: list[str] = []  # internal: design_robust(refine=True) is the public door

_RADIUS = 0.05  #: trust-constr's first trust radius (0.01 and 0.1 ended higher, 200 iterations)
_UNSTABLE = 1.0  #: each constraint's value at a point where a loop is unstable (negated)


@dataclass
class VertexProblem:
    """One plant's matrices, split into the objective rows and the limit rows."""

    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C2: np.ndarray
    D21: np.ndarray
    rows: list  #: (C1, D12) of the objective group, then of each limit row
    limit_names: list
    scale: float  #: the objective is J_obj / scale

    def values(self, Ak, Bk, Ck, margin, grad=False):
        """Every row group's H2 norm squared (and its gradients in Ak, Bk, Ck); None when the
        loop is not stable with the margin."""
        n = self.A.shape[0]
        Acl = np.block([[self.A, self.B2 @ Ck], [Bk @ self.C2, Ak]])
        # every Lyapunov equation of this loop on one real Schur form Acl = Z·T·Zᵀ
        # (Bartels–Stewart: only the triangular solve per right-hand side); T's diagonal
        # holds the eigenvalues' real parts (LAPACK's 2×2 blocks have equal diagonals)
        T, Z = sla.schur(Acl, output="real")
        if np.max(np.diag(T)) >= -margin:
            return None
        Bcl = np.vstack([self.B1, Bk @ self.D21])
        X = _lyap(T, Z, Bcl @ Bcl.T, "N")
        vals, grads = [], []
        for C1, D12 in self.rows:
            Ccl = np.hstack([C1, D12 @ Ck])
            vals.append(float(np.trace(Ccl @ X @ Ccl.T)))
            if grad:  # J = tr(Ccl·X·Cclᵀ): dJ/dAcl = 2YX, dJ/dBcl = 2YBcl, dJ/dCcl = 2CclX
                Y = _lyap(T, Z, Ccl.T @ Ccl, "T")
                GA, GB, GC = 2 * Y @ X, 2 * Y @ Bcl, 2 * Ccl @ X
                grads.append((GA[n:, n:], GA[n:, :n] @ self.C2.T + GB[n:] @ self.D21.T,
                              self.B2.T @ GA[:n, n:] + D12.T @ GC[:, n:]))
        return vals, grads


def _lyap(T, Z, Q, trans):
    """X with Acl·X + X·Aclᵀ + Q = 0 (``trans="N"``) or Aclᵀ·X + X·Acl + Q = 0 (``"T"``),
    from Acl's real Schur form."""
    x, scale, info = sla.lapack.dtrsyl(T, T, -(Z.T @ Q @ Z), trana=trans,
                                       tranb="T" if trans == "N" else "N")
    if info < 0:
        raise ValueError(f"dtrsyl: argument {-info} is illegal")
    X = Z @ (x / scale) @ Z.T
    return 0.5 * (X + X.T)


def vertex_problem(P: control.StateSpace, nmeas: int, ncon: int, objective: list,
                   limits: list, scale: float = 1.0) -> VertexProblem:
    """The :class:`VertexProblem` of generalized plant ``P`` (exogenous inputs, then
    ``ncon`` commands; performance outputs, then ``nmeas`` measurements), with the objective
    the H2 norm of the ``objective`` outputs and one limit per name in ``limits``."""
    A, B, C, D = (np.asarray(x, dtype=float) for x in (P.A, P.B, P.C, P.D))
    nz, nw = P.noutputs - nmeas, P.ninputs - ncon
    labels = list(P.output_labels)
    obj = [labels.index(o) for o in objective]
    lim = [labels.index(o) for o in limits]
    if np.any(D[nz:, nw:]) or np.any(D[obj + lim, :nw]):
        raise ValueError("vertex_problem: D22 and the rows' D11 must vanish (finite H2)")
    rows = [(C[r], D[r][:, nw:]) for r in [obj] + [[i] for i in lim]]
    return VertexProblem(A, B[:, :nw], B[:, nw:], C[nz:], D[nz:, :nw], rows, list(limits),
                         float(scale))


def refine_controller(K0: control.StateSpace, vertices: list, models: tuple, theta0: float,
                      bounds: dict, margin: float = 0.0, maxiter: int = 300) -> tuple:
    """Minimise the worst plant's objective from controller ``K0`` (strictly proper) under
    ``bounds`` (per plant, limit name → bound on its H2 norm), the controller's model interpolated
    between ``models`` = ((A, B2, C2) at θ = 0, at θ = 1), ``K0`` read at ``theta0``.

    Returns
    -------
    K : control.StateSpace or None
        The best feasible point met (None when none was).
    info : dict
        ``worst_before``, ``worst`` (objectives, not squared), ``theta``, ``iterations``,
        ``history`` (the best feasible objective every 10 iterations), ``time_s``, ``status``.
    """
    t_start = time.perf_counter()
    Ak0, Bk0, Ck0 = (np.asarray(x, dtype=float) for x in (K0.A, K0.B, K0.C))
    if np.any(np.asarray(K0.D)):
        raise ValueError("refine_controller: K0 must be strictly proper (D = 0)")
    nk, ny, nu = Ak0.shape[0], Bk0.shape[1], Ck0.shape[0]
    (A_0, B_0, C_0), (A_1, B_1, C_1) = models
    dA, dB, dC = A_1 - A_0, B_1 - B_0, C_1 - C_0

    def model(th):
        return A_0 + th * dA, B_0 + th * dB, C_0 + th * dC

    Am, Bm, Cm = model(theta0)
    E0 = Ak0 - (Am + Bm @ Ck0 - Bk0 @ Cm)
    # elementwise scales: a unit step is a relative change of each gain
    sB, sC = (np.abs(x) + 1e-3 * np.abs(x).max() for x in (Bk0, Ck0))
    nb = nk * ny

    def unpack(x):
        b = Bk0 + x[:nb].reshape(nk, ny) * sB
        cc = Ck0 + x[nb:nb + nu * nk].reshape(nu, nk) * sC
        Am, Bm, Cm = model(x[-2])
        return Am + Bm @ cc - b @ Cm + E0, b, cc, Bm, Cm

    lims = [[b[nm] ** 2 for nm in v.limit_names] for v, b in zip(vertices, bounds, strict=True)]
    cache, best = {}, [np.inf, None]

    def evaluate(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            a, b, cc, _, _ = unpack(x)
            r = cache[key] = [v.values(a, b, cc, margin, grad=True) for v in vertices]
            if all(e is not None for e in r):
                worst = max(e[0][0] / v.scale for v, e in zip(vertices, r, strict=True))
                ok = all(x_ <= lim for e, lv in zip(r, lims, strict=True)
                         for x_, lim in zip(e[0][1:], lv, strict=True))
                if ok and worst < best[0]:
                    best[:] = [worst, (a, b, cc, float(x[-2]))]
        return cache[key]

    r0 = evaluate(np.r_[np.zeros(nb + nu * nk), theta0, 0.0])
    if any(e is None for e in r0):
        raise ValueError("refine_controller: K0 does not stabilise every plant")
    t0 = 1.001 * max(e[0][0] / v.scale for v, e in zip(vertices, r0, strict=True))
    ts = 0.028 * t0  # t = t0 + ts·x[-1]: the epigraph variable at the gains' scale
    m = sum(1 + len(v.limit_names) for v in vertices)

    def flat(g, x):
        _, b, cc, Bm, Cm = unpack(x)
        gA, gB, gC = g
        return np.concatenate([((gB - gA @ Cm.T) * sB).ravel(),
                               ((gC + Bm.T @ gA) * sC).ravel(),
                               [np.sum(gA * (dA + dB @ cc - b @ dC)), 0.0]])

    def cons(x):
        r = evaluate(x)
        if any(e is None for e in r):  # outside the stable region: every constraint broken,
            return np.full(m, -_UNSTABLE)  # the trust region then shrinks
        out = []
        for v, (vals, _), lv in zip(vertices, r, lims, strict=True):
            out.append(t0 + ts * x[-1] - vals[0] / v.scale)
            out += [lim - x_ for x_, lim in zip(vals[1:], lv, strict=True)]
        return np.array(out)

    def jac(x):
        r = evaluate(x)
        if any(e is None for e in r):
            return np.zeros((m, x.size))
        rows = []
        for v, (_, grads) in zip(vertices, r, strict=True):
            g = -flat(grads[0], x) / v.scale
            g[-1] = ts
            rows.append(g)
            rows += [-flat(gg, x) for gg in grads[1:]]
        return np.array(rows)

    x0 = np.r_[np.zeros(nb + nu * nk), theta0, 0.0]
    history = []  # the best feasible objective after each iteration

    def callback(*_):
        history.append(float(np.sqrt(best[0])))

    with warnings.catch_warnings():  # trust-constr's quasi-Newton notes on a linear objective
        warnings.simplefilter("ignore")
        res = so.minimize(lambda x: x[-1], x0, jac=lambda x: np.eye(1, x.size, x.size - 1)[0],
                          hess=lambda x: np.zeros((x.size, x.size)), method="trust-constr",
                          constraints=[so.NonlinearConstraint(cons, 0.0, np.inf, jac=jac,
                                                              hess=so.BFGS())],
                          options={"maxiter": maxiter, "initial_tr_radius": _RADIUS},
                          callback=callback)
    info = {"worst_before": float(np.sqrt(t0 / 1.001)), "iterations": int(res.nit),
            "history": history[::10],
            "status": str(res.message), "time_s": time.perf_counter() - t_start}
    if best[1] is None:
        return None, {**info, "worst": None, "theta": None}
    a, b, cc, th = best[1]
    K = control.ss(a, b, cc, np.zeros((nu, ny)), inputs=list(K0.input_labels),
                   outputs=list(K0.output_labels), name=K0.name)
    return K, {**info, "worst": float(np.sqrt(best[0])), "theta": th}


#: limit family → (its peak in a Verification, its Constraints field)
_PEAK = {"stroke": ("stroke_peak_m", "stroke"),
         "load": ("tire_load_ratio_peak", "tire_load_ratio"), "force": ("force_peak_n", "force")}
MAXITER = 200  #: trust-constr iterations of a refinement round (300 gained nothing more)


def limit_bounds(K, prob, v, c, band, check, margin, tightened, actuator, sensors):
    """The refinement's bounds on one vertex's limit rows (H2 norms). Without a check, the
    design's own H2 limit 1; with one, margin × limit / κ, κ = K's peak / K's largest H2
    value of the family (the peak taken as proportional to the H2 value), and never below
    K's own value where K holds that limit (a start that holds the limits stays feasible),
    unless the family is ``tightened`` (a refinement broke it)."""
    vals = prob.values(*(np.asarray(x, dtype=float) for x in (K.A, K.B, K.C)), c.margin)[0]
    h2 = dict(zip(prob.limit_names, np.sqrt(vals[1:]), strict=True))
    if check is None:
        return dict.fromkeys(h2, 1.0)
    loop = output_feedback_loop(v, K, actuator, sensors, "bounds")
    try:
        peaks = verify_design(loop, v, c, band_hz=band, check=check).to_dict()
    except LimitViolation as e:
        peaks = e.peaks
    out = {}  # (rows of other names, e.g. the body's rotations, are the caller's to bound)
    for fam, (key, lim) in _PEAK.items():
        names = [n for n in h2 if n.startswith(f"lim_{fam}")]
        top, ratio = max(h2[n] for n in names), peaks[key] / getattr(c, lim)
        bound = margin[fam] * top / ratio
        floor = ratio <= 1 and fam not in tightened
        out.update(dict.fromkeys(names, max(bound, top) if floor else bound))
    return out


def stationary_av(K, verts, actuator, sensors, road, speed, passive=None):
    """Each vertex's ISO a_v with controller K (sensor noise included) over its passive car's
    at the design speed: exact by PEM over 20 s from rest (the start's transient included),
    → (ratios, the passive cars' a_v)."""
    t, motion = np.linspace(0.0, 20.0, 11), ConstantSpeed(speed)
    axes = seat_axes(verts[0])
    if passive is None:
        passive = [comfort_value(vehicle_model(v, road_input="velocity"), axes, road, motion,
                                 t)["a_v"] for v in verts]
    out = []
    for v, p in zip(verts, passive, strict=True):
        loop = output_feedback_loop(v, K, actuator, sensors, "stationary")
        noise = {f"n_{s}": a for s, a in sensors.channels(v).items()
                 if f"n_{s}" in loop.input_labels}
        out.append(comfort_value(loop, axes, road, motion, t, noise=noise)["a_v"] / p)
    return out, passive
