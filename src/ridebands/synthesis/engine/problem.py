"""The synthesis problem of the engine (layer 6): the plant checked and partitioned, its
scaling, and :class:`Problem`, the frozen set-up every algorithm of the package takes.

**Conventions** (python-control's ``hinfsyn``): the generalized plant ``P`` is a named
``control.StateSpace`` whose last ``ncon`` inputs are the controls u (the others the
disturbances w) and whose last ``nmeas`` outputs are the measurements y (the others the
performance outputs z). Each vertex is partitioned into A, B1, B2, the objective rows C1, D11,
D12, the limited rows Cl, Dl1, Dl2 and the measurements C2, D21, D22. State feedback
(measurements equal to the states without noise, or asked for) replaces C2, D21, D22 by
I, 0, 0. A plant with D22 ≠ 0 is designed for the measurement y − D22·u (the loop shift of
Glover & Doyle, 1988; Zhou, Doyle & Glover 1996, §17) and the controller shifted back.

**Checks** before any solve: (A, B2) stabilisable and (C2, A) detectable with the margin α
(the PBH rank test on every mode with Re λ >= −α), D21 of full row rank and D12 (objective
and limited rows) of full column rank unless the problem is one the elimination LMIs take,
and no H2 objective with feedthrough D11 under state feedback.

**Scaling** (automatic): time by ω_s (the band centre, or the geometric mean of the plant's
mode frequencies), states by a diagonal balancing of [A, B; C] (an Osborne-type iteration in
powers of two), controls and measurements channel by channel, the objective outputs by the
open-loop (u = 0) norm on the band so that γ is of order one, each limited output by its bound
(a peak limit's gain bound b/sqrt(E) in scaled time, an H2 limit's b/sqrt(ω_s)). Norms,
bands, energies and margins are mapped accordingly; the verification is done on the unscaled
closed loop.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Literal

import control
import numpy as np

from ...checks import check_int, check_positive, check_real
from ...errors import DesignError, ParameterError, ParameterTypeError
from ..norms import hinf_norm, max_real_eig

__all__ = ["OutputLimit", "SynthesisInfo"]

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
    >>> from ridebands.synthesis import hinfsyn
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

@dataclass(frozen=True)
class Parts:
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


def as_vertices(P) -> list[control.StateSpace]:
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


def partition(P: control.StateSpace, nmeas: int, ncon: int, objective, limits):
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


def _parts(P, nz, nw, obj, limited) -> Parts:
    A, B, C, D = (np.asarray(m, dtype=float) for m in (P.A, P.B, P.C, P.D))
    out = list(P.output_labels)
    io = [out.index(z) for z in obj]
    il = [out.index(z) for z in limited]
    return Parts(A, B[:, :nw], B[:, nw:], C[io], D[io, :nw], D[io, nw:], C[il], D[il, :nw],
                  D[il, nw:], C[nz:], D[nz:, :nw], D[nz:, nw:])


def uncontrollable(A, B, alpha):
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


def check_plant(p: Parts, sf: bool, alpha: float, names, objective_kind: str,
                 singular_ok: bool = False):
    bad = uncontrollable(p.A, p.B2, alpha)
    if bad:
        raise DesignError(f"(A, B2) is not stabilisable: the mode(s) {fmt_eigs(bad)} cannot be "
                          "moved by the controls u" + (f" with the margin {alpha:g} 1/s" if
                                                      alpha > 0 else ""))
    if not sf:
        bad = uncontrollable(p.A.T, p.C2.T, alpha)
        if bad:
            raise DesignError(f"(C2, A) is not detectable: the mode(s) {fmt_eigs(bad)} are "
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


def fmt_eigs(lams):
    return ", ".join(f"{x.real:.3g}{x.imag:+.3g}j" for x in lams[:4])


def is_state_feedback(p: Parts) -> bool:
    n = p.A.shape[0]
    return (p.C2.shape == (n, n) and np.allclose(p.C2, np.eye(n)) and not np.any(p.D21)
            and not np.any(p.D22))


# -- scaling --------------------------------------------------------------------------------

@dataclass(frozen=True)
class Scale:
    ws: float  # time scale, rad/s
    T: np.ndarray  # x = T·x_s (diagonal entries)
    Su: np.ndarray  # u = Su·u_s
    Sy: np.ndarray  # y = Sy·y_s
    g: float  # objective outputs divided by g

    def to_dict(self) -> dict:
        return {"time_scale_rad_s": self.ws, "objective_normalisation": self.g,
                "state_scale": self.T.tolist(), "control_scale": self.Su.tolist(),
                "measurement_scale": self.Sy.tolist()}


def balance(A, B, C, iters: int = 8) -> np.ndarray:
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


def choose_scale(parts: list[Parts], ws, g, limits, sf) -> Scale:
    p = parts[0]
    Call = np.vstack([p.C1, p.Cl] + ([] if sf else [p.C2]))
    T = balance(p.A / ws, np.hstack([p.B1, p.B2]) / ws, Call)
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
    return Scale(ws, T, Su, Sy, g)


def scaled(p: Parts, sc: Scale, limits) -> Parts:
    T, Ti = np.diag(sc.T), np.diag(1 / sc.T)
    Su = np.diag(sc.Su)
    Syi = np.diag(1 / sc.Sy) if sc.Sy.size else np.zeros((0, 0))
    ws = sc.ws
    lim_scale = np.array([limit_scale(lim, ws) for lim in limits]) if limits else np.zeros(0)
    Li = np.diag(1 / lim_scale) if limits else np.zeros((0, 0))
    return Parts(
        A=Ti @ p.A @ T / ws, B1=Ti @ p.B1 / ws, B2=Ti @ p.B2 @ Su / ws,
        C1=p.C1 @ T / sc.g, D11=p.D11 / sc.g, D12=p.D12 @ Su / sc.g,
        Cl=Li @ p.Cl @ T if limits else p.Cl, Dl1=Li @ p.Dl1 if limits else p.Dl1,
        Dl2=Li @ p.Dl2 @ Su if limits else p.Dl2,
        C2=Syi @ p.C2 @ T if sc.Sy.size else p.C2, D21=Syi @ p.D21 if sc.Sy.size else p.D21,
        D22=Syi @ p.D22 @ Su if sc.Sy.size else p.D22)


def limit_scale(lim: OutputLimit, ws: float) -> float:
    """Divide a limited output by this so that its scaled LMI bound is 1: for a peak limit
    the gain bound b/sqrt(E) (E in scaled time is ws·E: the gain scales by 1/sqrt(ws)), for
    an H2 limit b/sqrt(ws) (‖·‖₂² scales by 1/ws in scaled time)."""
    if lim.kind == "peak":
        return lim.bound / math.sqrt(lim.energy * ws)
    return lim.bound / math.sqrt(ws)

@dataclass(frozen=True)
class Options:
    """The settings of a synthesis beyond the plant: the route (``family``), the
    conditioning margin, the dilated family's σ, δ search, the classic family's H∞ LMI form
    (``hinf_form``: "gamma2", the −I, −γ²I form, or "symmetric", −γI, −γI; :mod:`.lmis`)
    and the relative move of γ at which its re-scaling has settled, and the controller's
    name."""

    family: str = "auto"
    conditioning: float = 2e-3
    search: dict | None = None
    hinf_form: Literal["gamma2", "symmetric"] = "gamma2"
    # γ has settled when it moves by less than this between two solves: above Clarabel's own
    # scatter at one scaling (1e-5 relative, seen as γ moving up and down once settled) and
    # five times below the 0.5 % to which a certified bound must be reproducible
    settled: float = 1e-3
    name: str = "K"

    def __post_init__(self):
        if self.hinf_form not in ("gamma2", "symmetric"):
            raise ParameterError("hinf_form", self.hinf_form, "'gamma2' or 'symmetric'")
        object.__setattr__(self, "settled", check_positive("settled", self.settled))


@dataclass(frozen=True)
class Problem:
    """A synthesis problem as every algorithm of the engine takes it (built by
    :func:`setup`): the vertex plants, their partitioned matrices (unscaled; state feedback
    and the D22 shift applied), the signal counts and names, the limits, the band, the
    margin, the initial scaling and the options."""

    plants: tuple  # the vertex plants as given
    parts: tuple  # Parts of each vertex, unscaled
    closing: tuple  # the plants the controller closes (state feedback: measurements y = x)
    kind: str  # "hinf" or "h2"
    nmeas: int
    ncon: int
    nz: int
    nw: int
    objective: tuple  # the objective's output names
    limits: tuple  # OutputLimit
    sf: bool
    alpha: float  # the margin, 1/s
    names: dict  # "u", "y", "x" signal names; "D22" when the loop is shifted
    band_hz: tuple | None
    ws: float  # time scale, rad/s
    scale: Scale  # the initial scaling
    options: Options = Options()

    @property
    def vertices(self) -> int:
        return len(self.plants)

    @property
    def robust_of(self) -> bool:
        """Output feedback over several vertices (the V–K iteration)."""
        return len(self.plants) > 1 and not self.sf

    @property
    def ny_closed(self) -> int:
        """The controller's inputs: the states for state feedback, else the measurements."""
        return len(self.names["x"]) if self.sf else self.nmeas

    def scaled(self, sc: Scale | None = None, limits=None) -> list[Parts]:
        """Every vertex in the units of ``sc`` (default: the initial scaling)."""
        sc = self.scale if sc is None else sc
        limits = self.limits if limits is None else limits
        return [scaled(p, sc, limits) for p in self.parts]


def setup(P, nmeas, ncon, *, kind, objective=None, constraints=(), state_feedback=None,
          margin=0.0, band_hz=None, time_scale=None, normalize=True, singular_ok=False,
          options: Options = Options()) -> Problem:
    """Check and partition the plant(s), choose the scaling: the :class:`Problem`.
    ``singular_ok``: D12, D21 may be rank deficient (the elimination route's problems)."""
    plants = as_vertices(P)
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
    zn, obj, nz, nw = partition(plants[0], nmeas, ncon, objective, limits)
    limited = [lim.output for lim in limits]
    parts = [_parts(p, nz, nw, obj, limited) for p in plants]
    sf_auto = nmeas > 0 and is_state_feedback(parts[0])
    sf = bool(state_feedback) if state_feedback is not None else sf_auto
    if sf and not sf_auto:  # u = K·x regardless of the measurement rows
        n = parts[0].A.shape[0]
        parts = [dataclasses.replace(p, C2=np.eye(n), D21=np.zeros((n, nw)),
                                     D22=np.zeros((n, ncon))) for p in parts]
    alpha = check_real("margin", margin, minimum=0.0)
    names = {"u": list(plants[0].input_labels[nw:]), "y": list(plants[0].output_labels[nz:]),
             "x": list(plants[0].state_labels)}
    for p in parts:
        check_plant(p, sf, alpha, names, kind, singular_ok)
    if not sf and any(np.any(p.D22) for p in parts):
        # loop shift (hinf_riccati.shift_d22): design for y − D22·u, K = K0·(I + D22·K0)⁻¹
        if any(not np.array_equal(p.D22, parts[0].D22) for p in parts):
            raise ParameterError("P", "vertices with different D22", "vertex plants with "
                                 "the same feedthrough D22 from the controls to the "
                                 "measurements (one controller cannot shift several)")
        names["D22"] = parts[0].D22.copy()
        parts = [dataclasses.replace(p, D22=np.zeros_like(p.D22)) for p in parts]
    ws = choose_time_scale(parts, band_hz, time_scale)
    g = normalisation(plants, nw, obj, band_hz, normalize and kind == "hinf")
    sc = choose_scale(parts, ws, g, limits, sf)
    return Problem(tuple(plants), tuple(parts), tuple(state_feedback_plants(plants, nz, sf, names)),
                   kind, nmeas, ncon, nz, nw, tuple(obj), limits, sf, alpha, names, band_hz, ws,
                   sc, options)


def state_feedback_plants(plants, nz, sf, names):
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


def choose_time_scale(parts, band_hz, time_scale):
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


def normalisation(plants, nw, obj, band_hz, normalize) -> float:
    """Open-loop (u = 0) norm of w → objective on the band, when the open loop is stable."""
    if not normalize:
        return 1.0
    ol = plants[0][obj, list(plants[0].input_labels[:nw])]
    if np.asarray(ol.A).size and max_real_eig(ol.A) >= 0:
        return 1.0
    g = hinf_norm(ol, band_hz=band_hz)
    return g if math.isfinite(g) and g > 0 else 1.0

