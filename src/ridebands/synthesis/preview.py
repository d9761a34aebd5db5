"""Wheelbase and look-ahead preview at varying speed (layer 6; docs/control.md, "Preview").

The rear wheel meets the road the front wheel met τ(t) earlier, so the rear input is known in
advance. A delay line of the previewed road appended to the car's state makes it a state, and
LQ (H2) on the augmented system — the discrete Riccati equation — gives feedback on the car's
states plus feedforward on the taps (Hac 1992; Roh & Park 1999).

**The delay line is sampled in distance**: tap j holds the road velocity of the point
ℓ − j·Δx ahead of the front wheel (ℓ the look-ahead of a road sensor, 0 for wheelbase preview
alone), so the rear wheel is always tap T = (ℓ + L)/Δx, whatever the speed. At speed v the
controller runs at Δt = Δx/v: the line's structure does not depend on the speed, which makes a
speed-scheduled bank a set of gains of one shape, interpolated in v. The white road velocity
(ISO waviness 2, one-sided density S_q̇ = 4π²·G_d(n0)·n0²·v) held over a step has variance
S_q̇/(2·Δt), the variance of the newest sample e_k.

Augmented state ζ_k = [x_k; p_1 … p_T], p_j,k = e_{k−j}: x_{k+1} = Ad·x + B_f·w_f + B_r·p_T +
B_u·u with w_f = p_M (M = ℓ/Δx) or e_k without look-ahead; the car's continuous dynamics are
held exactly over the step (ZOH). Cost Σ z_kᵀz_k·Δt with the LQR's weighted outputs
(:func:`ridebands.synthesis.design_lqr`'s weights and limits normalisation), so the H2 cost of
the preview loop and of the same-weight LQ without preview compare like with like; both are
evaluated on the augmented system, where the rear input is the exact delay of the front one.

The speed-aware loop feeds the taps from the road at the exact distances (the rear tap is the
road under the rear wheel, τ(t) exact); the constant-τ variant time-samples the front road
velocity as if the speed were the mean one, so its "rear" tap is q̇_f(t − τ̄), not q̇_r(t).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import control
import numpy as np
import scipy.linalg

from ..checks import check_memory, check_positive, old_name, renamed
from ..errors import DesignError, ParameterError
from ..road import as_road
from .designs import _lqr_weight_table, _weighted_plant
from .plants import Constraints, control_inputs

__all__ = ["PreviewDesign", "design_preview", "preview_size"]

#: the bank's names, in :mod:`ridebands.synthesis.preview_bank` (a level above the design)
_BANK_NAMES = ("PreviewBank", "design_preview_bank", "simulate_preview")

#: the cost model of one preview design (the discrete Riccati equation and the Lyapunov
#: solves on the augmented state of size N): bytes ≈ MEMORY_PER_STATE2·N², seconds ≈
#: SECONDS_PER_STATE3·N³ — measured on the development machine (2 shared cores) at
#: N = 120 … 600 (benchmarks/bench_estimate.py)
MEMORY_PER_STATE2 = 450.0
#: the coarsest tap spacing, m: the taps sample the white road velocity, and a coarser line
#: holds a road sample over metres (the design degenerates; its variances lose all digits)
MAX_DX = 0.5
SECONDS_PER_STATE3 = 2.0e-7


@dataclass
class PreviewDesign:
    """A preview LQ controller at one speed: u = Kx·x + Kp·p.

    Attributes
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    speed : float
        m/s.
    dx : float
        Tap spacing, m.
    lookahead : float
        ℓ, m.
    n_taps : int
        T = (ℓ + L)/Δx taps per track (one track for the quarter and half car, two for the
        full car: left first, as ``car.wheels.tracks``).
    Kx, Kp : ndarray
        Gains on the car's states and on the taps (track by track).
    closed_loop : control.StateSpace
        Discrete (dt = Δx/v): inputs ``e`` (``e_0``, ``e_1`` … per track: the newest
        previewed road velocity, m/s, white of variance ``noise_variance``, tracks
        independent) and, with look-ahead noise, ``n_0`` … (the sensor's noise, variance
        r²·σ², r = ``lookahead_noise``); outputs the weighted LQR outputs; its H2 cost is
        trace(C·P·Cᵀ) with P = dlyap(A, B·W·Bᵀ).
    reference_loop : control.StateSpace
        The same with the non-preview LQ gain (taps ignored).
    noise_variance : float
        σ² = S_q̇/(2·Δt).
    cost, reference_cost : float
        Stationary E[zᵀz] of the two loops.
    rms, reference_rms : dict
        Stationary RMS of each normalised output (stroke/limit, load/static, force/limit, ...).
    info : dict
    lookahead_noise : float
        RMS of the look-ahead sensor's error / RMS of the previewed road velocity sample.

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_preview(rb.HalfCar(), speed=14.0)
    >>> d.n_taps, bool(d.cost < d.reference_cost)
    (112, True)
    """

    vehicle: object
    speed: float
    dx: float
    lookahead: float
    n_taps: int
    Kx: np.ndarray
    Kp: np.ndarray
    closed_loop: control.StateSpace
    reference_loop: control.StateSpace
    noise_variance: float
    cost: float
    reference_cost: float
    rms: dict
    reference_rms: dict
    info: dict = field(default_factory=dict)
    lookahead_noise: float = 0.0

    @property
    def car(self):
        """Old name of :attr:`vehicle` (goes in the next release)."""
        old_name("car", "vehicle")
        return self.vehicle

    @property
    def cost_ratio(self) -> float:
        """Preview cost / non-preview cost."""
        return self.cost / self.reference_cost


#: a wheel more than this off the track of a front wheel (m) cannot be previewed from it
TRACK_TOLERANCE = 0.10


def _preview_wheels(car, dx, lookahead):
    """The previewed tracks (those of the front wheels, left first), each wheel's track among
    them and its distance behind the look-ahead point in taps.

    A rear wheel is previewed from the front track nearest to it: with unequal front and rear
    track widths it runs a few centimetres beside it (the design takes it as the same road;
    the simulation feeds the rear wheel its own). More than :data:`TRACK_TOLERANCE` off is
    refused.
    """
    wheels = car.wheels
    front = min(wheels.lags)
    tracks = tuple(sorted({y for y, lag in zip(wheels.y, wheels.lags, strict=True)
                           if lag == front}, reverse=True))
    n_ahead = int(round(lookahead / dx))
    if abs(n_ahead * dx - lookahead) > 1e-9 * max(lookahead, 1.0):
        raise ParameterError("dx", dx, f"a spacing that divides the look-ahead {lookahead:g} m")
    delays, track_of = [], []
    for name, x, y in zip(wheels.names, wheels.lags, wheels.y, strict=True):
        d = int(round(x / dx))
        if abs(d * dx - x) > 1e-9 * max(x, 1.0):
            raise ParameterError("dx", dx, f"a spacing that divides the wheelbase "
                                 f"{car.wheelbase:g} m")
        delays.append(n_ahead + d)
        k = int(np.argmin([abs(y - yt) for yt in tracks]))
        if abs(y - tracks[k]) > TRACK_TOLERANCE:
            raise ParameterError("vehicle", f"wheel {name} at y = {y:g} m",
                                 f"rear wheels within {TRACK_TOLERANCE:g} m of a front "
                                 f"wheel's track (nearest {tracks[k]:g} m): preview reads "
                                 "the rear road from the front's")
        track_of.append(k)
    T = max(delays)
    if T == 0:
        raise ParameterError("lookahead", lookahead, f"a look-ahead > 0 m for a "
                             f"{type(car).__name__} (one axle: no wheelbase preview)")
    return wheels, tracks, track_of, delays, n_ahead, T


@renamed(car="vehicle")
def preview_size(vehicle, lookahead: float, dx: float) -> dict:
    """The size of a preview design before it is made: taps per track, the augmented state,
    and the memory (bytes) and time (s) the cost model (:data:`MEMORY_PER_STATE2`,
    :data:`SECONDS_PER_STATE3`) expects.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar
    lookahead : float
        ℓ, m.
    dx : float
        Tap spacing, m.

    Returns
    -------
    dict
        ``taps``, ``tracks``, ``states``, ``bytes``, ``seconds``.

    Examples
    --------
    >>> import ridebands as rb
    >>> preview_size(rb.HalfCar(), 0.0, 0.025)["taps"]
    112
    """
    ell = check_positive("lookahead", lookahead, allow_zero=True)
    dx = check_positive("dx", dx, maximum=MAX_DX)
    wheels = vehicle.wheels
    front = min(wheels.lags)
    nt = len({y for y, lag in zip(wheels.y, wheels.lags, strict=True) if lag == front})
    taps = (ell + float(max(wheels.lags))) / dx  # Python floats: inf, not an overflow
    n = 2 * len(wheels.names) + 8  # the car's states and the weights' (a bound)
    na = n + nt * taps
    return {"taps": int(round(taps)) if taps < 1e15 else taps, "tracks": nt, "states": na,
            "bytes": MEMORY_PER_STATE2 * na * na, "seconds": SECONDS_PER_STATE3 * na * na * na}


def check_preview_size(car, lookahead: float, dx: float) -> dict:
    """:func:`preview_size`, refused (ResourceError) when it would not fit in memory."""
    size = preview_size(car, lookahead, dx)
    check_memory("lookahead and dx", size["bytes"],
                 f"a shorter look-ahead or a larger tap spacing dx: the delay line has "
                 f"(lookahead + wheelbase)/dx = {size['taps']:.3g} taps per track")
    return size


def _augmented(car, c, w, v, dx, lookahead):
    P, scale = _weighted_plant(car, c, w)
    wheels, tracks, track_of, delays, n_ahead, T = _preview_wheels(car, dx, lookahead)
    wn, un = wheels.inputs("velocity"), control_inputs(car)
    ins = list(P.input_labels)
    iw = [ins.index(x) for x in wn]
    iu = [ins.index(x) for x in un]
    A, B, C, D = (np.asarray(M, dtype=float) for M in (P.A, P.B, P.C, P.D))
    if np.any(D[:, iw]):
        raise DesignError("the weighted outputs have a road-velocity feedthrough")
    dt = dx / v
    n = A.shape[0]
    # ZOH of the car with every input held over the step
    M_ = np.zeros((n + B.shape[1], n + B.shape[1]))
    M_[:n, :n], M_[:n, n:] = A * dt, B * dt
    E = scipy.linalg.expm(M_)
    Ad, Bd = E[:n, :n], E[:n, n:]
    nt = len(tracks)
    na = n + nt * T
    Aa = np.zeros((na, na))
    Aa[:n, :n] = Ad
    Ea = np.zeros((na, nt))  # the newest sample e_k of each track
    for i, (k, d) in enumerate(zip(track_of, delays, strict=True)):
        if d == 0:
            Ea[:n, k] += Bd[:, iw[i]]  # a front wheel without look-ahead: e_k itself
        else:
            Aa[:n, n + k * T + d - 1] += Bd[:, iw[i]]  # tap d of its track
    for k in range(nt):
        o = n + k * T
        Ea[o, k] = 1.0  # p_1 ← e_k
        for j in range(1, T):
            Aa[o + j, o + j - 1] = 1.0  # p_{j+1} ← p_j
    Bu = Bd[:, iu]
    Ba = np.vstack([Bu, np.zeros((nt * T, len(iu)))])
    Ca = np.hstack([C, np.zeros((C.shape[0], nt * T))])
    Du = D[:, iu]
    return dict(Aa=Aa, Ba=Ba, Ea=Ea, Ca=Ca, Du=Du, n=n, T=T, nt=nt, dt=dt, Ad=Ad, Bu=Bu, C=C,
                outputs=list(P.output_labels), scale=np.asarray(scale, dtype=float),
                n_ahead=n_ahead, states=list(P.state_labels), inputs=un, tracks=tracks)


def _estimate_maps(a, beta):
    """p̂ = Sp·p + Sn·ν: the taps ahead of the front wheels (j ≤ M) are known only from the
    look-ahead sensor, β·(p + ν); those behind are known exactly (the front wheels met them)."""
    nt, T, M = a["nt"], a["T"], a["n_ahead"]
    sp = np.ones(nt * T)
    Sn = np.zeros((nt * T, nt * M))
    for k in range(nt):
        sp[k * T:k * T + M] = beta
        Sn[k * T:k * T + M, k * M:(k + 1) * M] = beta * np.eye(M)
    return np.diag(sp), Sn


def _dlqr(A, B, Q, R, N):
    X = scipy.linalg.solve_discrete_are(A, B, Q, R, s=N)
    return -np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + N.T)


def _evaluate(a, F, s2, noise_ratio=0.0):
    """The closed loop from the tracks' newest samples (and the look-ahead sensor's noise)
    to the weighted outputs, its stationary output variances and their sum."""
    n, nt, M = a["n"], a["nt"], a["n_ahead"]
    Fx, Fp = F[:, :n], F[:, n:]
    r2 = float(noise_ratio) ** 2
    if r2 > 0 and M > 0:
        Sp, Sn = _estimate_maps(a, 1.0 / (1.0 + r2))
        nn = nt * M
        Acl = np.zeros((a["Aa"].shape[0] + nn,) * 2)
        Acl[:-nn, :-nn] = a["Aa"] + a["Ba"] @ np.hstack([Fx, Fp @ Sp])
        Acl[:-nn, -nn:] = a["Ba"] @ Fp @ Sn
        for k in range(nt):  # the noise line of each track: ν_1 ← n_k, ν_{j+1} ← ν_j
            o = a["Aa"].shape[0] + k * M
            for j in range(1, M):
                Acl[o + j, o + j - 1] = 1.0
        Ecl = np.zeros((Acl.shape[0], 2 * nt))
        Ecl[:-nn, :nt] = a["Ea"]
        for k in range(nt):
            Ecl[a["Aa"].shape[0] + k * M, nt + k] = 1.0
        G = np.hstack([Fx, Fp @ Sp, Fp @ Sn])
        Ccl = np.hstack([a["Ca"], np.zeros((a["Ca"].shape[0], nn))]) + a["Du"] @ G
        W = np.diag([s2] * nt + [r2 * s2] * nt)
        inputs = [f"e_{k}" for k in range(nt)] + [f"n_{k}" for k in range(nt)]
    else:
        Acl = a["Aa"] + a["Ba"] @ F
        Ecl = a["Ea"]
        Ccl = a["Ca"] + a["Du"] @ F
        W = s2 * np.eye(nt)
        inputs = ["e"] if nt == 1 else [f"e_{k}" for k in range(nt)]
    if np.abs(np.linalg.eigvals(Acl)).max() >= 1.0:
        raise DesignError("the preview loop is unstable")
    Pc = scipy.linalg.solve_discrete_lyapunov(Acl, Ecl @ W @ Ecl.T)
    var = np.einsum("ij,jk,ik->i", Ccl, Pc, Ccl)
    cl = control.ss(Acl, Ecl, Ccl, np.zeros((Ccl.shape[0], Ecl.shape[1])), a["dt"],
                    inputs=inputs, outputs=a["outputs"])
    return cl, float(var.sum()), var


@renamed(car="vehicle", weights="lqr_weights")
def design_preview(vehicle=None, constraints: Constraints | None = None, *, speed: float,
                   lookahead: float = 0.0, dx: float = 0.025, lqr_weights: dict | None = None,
                   road="C", lookahead_noise: float = 0.0) -> PreviewDesign:
    """H2 (LQ) wheelbase and look-ahead preview by the discrete Riccati equation on the car
    with its distance-sampled delay lines (module docstring), with the LQR's weights.

    Parameters
    ----------
    vehicle : QuarterCar, HalfCar or FullCar, optional
        The half car by default; the quarter car needs a look-ahead (it has one axle); the
        full car has a delay line per track.
    constraints : Constraints, optional
        Normalise the limited outputs as in :func:`ridebands.synthesis.design_lqr`.
    speed : float
        m/s.
    lookahead : float
        Look-ahead ℓ of a road sensor ahead of the front axle, m (0: wheelbase preview).
    dx : float
        Tap spacing, m (divides the wheelbase and ℓ; at most :data:`MAX_DX`).
    lqr_weights : dict, optional
        As :func:`ridebands.synthesis.design_lqr`.
    road : str or ISORoad
        Scales the white road velocity (the ratios do not depend on it).
    lookahead_noise : float
        The look-ahead sensor's error as a ratio r of RMS values (error / previewed road
        velocity sample; 0 = exact). The taps ahead of the front wheels are then known as
        β·(p + ν), β = 1/(1 + r²), the Gaussian conditional mean of a white sample measured
        once; those behind them are known exactly, since the front wheels met them (Roh &
        Park 1999). The LQ gain does not change (certainty equivalence): the controller
        applies it to the estimate, and the cost counts the noise.

    Returns
    -------
    PreviewDesign

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_preview(rb.HalfCar(), speed=10.0, lookahead=2.0)
    >>> d.n_taps, round(d.cost_ratio, 2) < 0.6
    (192, True)
    """
    from ..vehicles import HalfCar
    from .comfort_plants import road_velocity_density
    from .designs import _constraints, _vehicle

    t0 = time.perf_counter()
    vehicle = HalfCar() if vehicle is None else _vehicle(vehicle)
    c = _constraints(constraints)
    v = check_positive("speed", speed)
    dx = check_positive("dx", dx, maximum=MAX_DX)
    ell = check_positive("lookahead", lookahead, allow_zero=True)
    r = check_positive("lookahead_noise", lookahead_noise, allow_zero=True)
    if r > 0 and ell == 0:
        raise ParameterError("lookahead_noise", lookahead_noise, "0 without a look-ahead "
                             "(lookahead = 0: the wheelbase preview reads the road the front "
                             "wheels met, exactly)")
    check_preview_size(vehicle, ell, dx)  # before anything is allocated
    w = _lqr_weight_table(lqr_weights)
    a = _augmented(vehicle, c, w, v, dx, ell)
    dt = a["dt"]
    Q = a["Ca"].T @ a["Ca"] * dt
    R = a["Du"].T @ a["Du"] * dt
    N = a["Ca"].T @ a["Du"] * dt
    try:
        F = _dlqr(a["Aa"], a["Ba"], Q, R, N)
        n = a["n"]
        F0 = _dlqr(a["Ad"], a["Bu"], Q[:n, :n], R, N[:n])
    except (np.linalg.LinAlgError, ValueError) as e:
        raise DesignError(f"preview: the discrete Riccati equation failed ({e})") from None
    F0a = np.hstack([F0, np.zeros((F0.shape[0], a["nt"] * a["T"]))])
    s2 = road_velocity_density(as_road(road), v) / (2 * dt)
    cl, cost, var = _evaluate(a, F, s2, r)
    ref, ref_cost, ref_var = _evaluate(a, F0a, s2)
    sc = a["scale"]
    names = a["outputs"]
    for vv in (var, ref_var):
        if not np.all(np.isfinite(vv)) or np.min(vv) < -1e-9 * max(np.max(np.abs(vv)), 1e-300):
            raise DesignError("preview: the stationary output variances are not reliable "
                              f"(smallest {np.min(vv):.3g}): a finer tap spacing dx or a "
                              "shorter look-ahead")
    rms = {o: float(math.sqrt(max(x, 0.0)) / s)  # a round-off negative of at most 1e-9
           for o, x, s in zip(names, var, sc, strict=True)}
    rrms = {o: float(math.sqrt(max(x, 0.0)) / s)
            for o, x, s in zip(names, ref_var, sc, strict=True)}
    return PreviewDesign(vehicle, v, dx, ell, a["T"], F[:, :a["n"]], F[:, a["n"]:], cl, ref, s2,
                         cost, ref_cost, rms, rrms,
                         {"time_s": time.perf_counter() - t0, "dt": dt, "weights": w,
                          "states": a["states"], "inputs": a["inputs"],
                          "tracks": list(a["tracks"]), "n_ahead": a["n_ahead"],
                          "solver": "scipy.linalg.solve_discrete_are"}, r)


def __getattr__(name):
    # the bank (its simulation and ensemble statistics) lives a level above, in
    # preview_bank.py; its names are here too, as before the split
    if name in _BANK_NAMES:
        from . import preview_bank

        return getattr(preview_bank, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
