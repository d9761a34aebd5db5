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

from ..checks import check_bool, check_memory, check_positive, check_seed, old_name, renamed
from ..errors import DesignError, ParameterError, ParameterTypeError
from ..road import as_road
from .designs import _lqr_weight_table, _weighted_plant
from .plants import Constraints, control_inputs

__all__ = ["PreviewDesign", "PreviewBank", "design_preview", "design_preview_bank",
           "preview_size", "simulate_preview"]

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


class PreviewBank(list):
    """The preview designs of a bank (a list of :class:`PreviewDesign` at increasing speeds,
    what :func:`design_preview_bank` returns) as a
    :class:`~ridebands.synthesis.controller.Controller`: time-varying (the gains are
    interpolated in speed), ``simulate`` runs :func:`simulate_preview` on the wheel inputs'
    road profile and speed history; nothing is verified at design time (``verification`` is
    None: a study judges its limits on the realisation) and it has no ensemble statistics in
    this release (``statistics_method`` None).

    Examples
    --------
    >>> import ridebands as rb
    >>> bank = design_preview_bank(rb.HalfCar(), speeds=[10.0, 20.0])
    >>> bank.name, bank.time_invariant, [d.speed for d in bank]
    ('preview', False, [10.0, 20.0])
    """

    name = "preview"
    time_invariant = False
    structure = "a speed-scheduled preview bank"
    statistics_method = None
    verification = None

    def simulate(self, inputs, timepts) -> dict:
        """The preview loop on the road profile and the speed history of ``inputs``
        (:func:`simulate_preview`, speed-aware).

        Parameters
        ----------
        inputs : WheelInputs
        timepts : array_like
            Uniform times, s (see :func:`simulate_preview`).

        Returns
        -------
        dict
            Signal name → samples (the car's outputs and the forces).
        """
        out = simulate_preview(self, inputs.profile, inputs.motion, timepts)
        return {k: v for k, v in out.items() if k != "t"}

    def statistics(self, scenario, timepts=None, **options):
        """Not available: a preview bank has no ensemble statistics in this release (its
        :attr:`statistics_method` is None); judge it on a realisation (:meth:`simulate`).

        Parameters
        ----------
        scenario : Scenario
        timepts : array_like, optional
        **options
            Whatever a Monte Carlo would take (none is used: the call always raises).

        Raises
        ------
        DesignError
        """
        raise DesignError("a preview bank has no ensemble statistics in this release: "
                          "judge it on a realisation (PreviewBank.simulate)")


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


@renamed(car="vehicle", weights="lqr_weights")
def design_preview_bank(vehicle=None, constraints: Constraints | None = None, *, speeds,
                        lookahead: float = 0.0, dx: float = 0.025, lqr_weights: dict | None = None,
                        road="C", lookahead_noise: float = 0.0) -> list[PreviewDesign]:
    """Preview designs at several speeds: gains of one shape (the taps are in distance),
    interpolated in speed by :func:`simulate_preview`.

    Parameters
    ----------
    vehicle, constraints, lookahead, dx, lqr_weights, road, lookahead_noise
        As :func:`design_preview`.
    speeds : sequence of float
        Increasing, m/s.

    Returns
    -------
    PreviewBank
        A list of PreviewDesign, one per speed.

    Examples
    --------
    >>> import ridebands as rb
    >>> bank = design_preview_bank(rb.HalfCar(), speeds=[5.0, 15.0, 28.0])
    >>> [d.n_taps for d in bank]
    [112, 112, 112]
    """
    if isinstance(speeds, str) or not hasattr(speeds, "__iter__"):
        raise ParameterTypeError("speeds", speeds, "a sequence of speeds in m/s")
    vs = [check_positive("speeds", s) for s in speeds]
    if len(vs) < 1 or any(b <= a for a, b in zip(vs, vs[1:], strict=False)):
        raise ParameterError("speeds", speeds, "increasing speeds")
    return PreviewBank(design_preview(vehicle, constraints, speed=s, lookahead=lookahead, dx=dx,
                                      lqr_weights=lqr_weights, road=road,
                                      lookahead_noise=lookahead_noise) for s in vs)


def _check_bank(bank) -> list:
    """A non-empty list of PreviewDesign of one car, tap spacing, look-ahead and noise."""
    if isinstance(bank, PreviewDesign):
        bank = [bank]
    if isinstance(bank, str) or not hasattr(bank, "__iter__"):
        raise ParameterTypeError("bank", bank, "a list of PreviewDesign (design_preview_bank)")
    bank = list(bank)
    if not bank:
        raise ParameterError("bank", bank, "at least one PreviewDesign (design_preview_bank)")
    for i, d in enumerate(bank):
        if not isinstance(d, PreviewDesign):
            raise ParameterTypeError(f"bank[{i}]", d, "a PreviewDesign")
        if (d.vehicle, d.dx, d.lookahead, d.n_taps, d.lookahead_noise) != (
                bank[0].vehicle, bank[0].dx, bank[0].lookahead, bank[0].n_taps,
                bank[0].lookahead_noise):
            raise ParameterError(f"bank[{i}]", f"a design at {d.speed:g} m/s",
                                 "designs of one car, dx, look-ahead and look-ahead noise")
        if i and d.speed <= bank[i - 1].speed:
            raise ParameterError("bank", [b.speed for b in bank], "designs at increasing "
                                 "speeds")
    return bank


#: how far (relative) the run's speed may exceed the bank's fastest design before it is refused
SPEED_TOLERANCE = 0.05


def _check_speeds(bank, v, h, constant_tau) -> None:
    """The run no faster than the bank's fastest design (5 % margin: gains are interpolated
    within the bank, and held at its slowest design below it, as for a start from rest),
    and a step at most twice the period Δx/v the controller updates at, at the top speed."""
    hi = bank[-1].speed
    vmax = float(v.max())
    if not constant_tau and vmax > hi * (1 + SPEED_TOLERANCE):
        raise ParameterError("motion", f"speeds up to {vmax:g} m/s",
                             f"speeds up to the bank's fastest design, {hi:g} m/s (5 % "
                             "margin): design the bank over the run's speeds")
    dt_min = bank[0].dx / max(vmax, 1e-300)
    if h > 2.0 * dt_min:
        raise ParameterError("timepts", f"a step of {h:g} s",
                             f"a step <= 2·Δx/v_max = {2.0 * dt_min:.3g} s (the preview "
                             f"controller updates every Δx/v = {dt_min:.3g} s at "
                             f"{vmax:g} m/s)")


def _gains(bank, v):
    vs = np.array([d.speed for d in bank])
    if len(bank) == 1:
        return bank[0].Kx, bank[0].Kp
    v = float(np.clip(v, vs[0], vs[-1]))
    i = int(np.clip(np.searchsorted(vs, v) - 1, 0, len(vs) - 2))
    s = (v - vs[i]) / (vs[i + 1] - vs[i])
    return ((1 - s) * bank[i].Kx + s * bank[i + 1].Kx,
            (1 - s) * bank[i].Kp + s * bank[i + 1].Kp)


def simulate_preview(bank, profile, motion, timepts, *, constant_tau: bool = False,
                     constraints: Constraints | None = None, seed: int = 0) -> dict:
    """The preview loop on a road profile and a speed history, from rest at equilibrium.

    The car is integrated exactly over each step of ``timepts`` for road velocities linear
    over the step and the forces held (the PTIM's exponential of a linear system, with a
    first-order hold of the road); the controller updates at every step with the gains
    interpolated at v(t). Speed-aware (default): the taps of each track are the road
    velocities v(t)·q'(x) at the distances x_f(t) + ℓ − j·Δx — a rear tap is the road under
    the rear wheel, τ(t) exact. ``constant_tau=True``: the controller of the bank's speed
    nearest the mean time-samples each track's road velocity at the look-ahead point as if
    the speed were constant at the mean, tap j = q̇(x_f + ℓ at t − j·Δx/v̄), so the rear tap
    is q̇_f(t − τ̄). With look-ahead noise (the bank's ``lookahead_noise`` r), the taps ahead
    of the front wheels are β·(p + ν): ν is a white field in distance, one value per Δx of
    road and track (the sensor reads each point once), of RMS r times the tap's.

    Parameters
    ----------
    bank : list of PreviewDesign
    profile : RoadProfile
        From at most −L (the rear wheels start there, the front at 0, as in
        :class:`ridebands.WheelInputs`) to the last distance plus ℓ, with the car's tracks.
    motion : SpeedProfile
    timepts : array_like
        Uniform times, s: a step at most 2·Δx/v_max (the controller is designed to update
        every Δx/v) and fast enough for the car (10 × its fastest mode, as
        :func:`ridebands.simulate`). The run may not be faster than the bank's fastest
        design (5 % margin); below its slowest design that design's gains are held.
    constant_tau : bool
    constraints : Constraints, optional
    seed : int
        Seed of the look-ahead sensor's noise.

    Returns
    -------
    dict
        ``t``, and per output of the car (``z_c_ddot``, ``phi_c_ddot``, ``defl_f``, ``defl_r``,
        ``tire_f``, ``tire_r`` … and the forces ``u_f``, ``u_r`` …) its samples.

    Examples
    --------
    >>> import numpy as np, ridebands as rb
    >>> bank = design_preview_bank(rb.HalfCar(), speeds=[10.0, 20.0])
    >>> road = rb.RoadProfile.iso8608("C", x_end=120.0, seed=1)
    >>> out = simulate_preview(bank, road, rb.ConstantSpeed(15.0), np.arange(0, 3.0, 1e-3))
    >>> out["z_c_ddot"].shape
    (3000,)
    """
    from ..motion import SpeedProfile
    from ..road import RoadProfile
    from ..simulation import _check_times, check_sampling_rate
    from ..vehicles import vehicle_model

    bank = _check_bank(bank)
    if not isinstance(profile, RoadProfile):
        raise ParameterTypeError("profile", profile, "a ridebands.RoadProfile")
    if not isinstance(motion, SpeedProfile):
        raise ParameterTypeError("motion", motion, "a speed history (ConstantSpeed, "
                                 "ConstantAcceleration, SpeedTable…)")
    constant_tau = check_bool("constant_tau", constant_tau)
    seed = check_seed("seed", seed)
    t, h = _check_times(timepts)
    car = bank[0].vehicle
    dx, ell, T = bank[0].dx, bank[0].lookahead, bank[0].n_taps
    wheels, tracks, track_of, _, M, _ = _preview_wheels(car, dx, ell)
    try:
        tix = [profile.tracks.index(y) for y in tracks]  # the previewed tracks
        wix = [profile.tracks.index(y) for y in wheels.y]  # each wheel's own
    except ValueError:
        raise ParameterError("profile", f"tracks {profile.tracks}", f"the car's tracks "
                             f"{wheels.tracks} (lateral positions, m)") from None
    G = vehicle_model(car, actuators=True, road_input="velocity")
    check_sampling_rate(G, 1.0 / h)  # simulate's rule: 10 × the fastest mode
    _check_speeds(bank, np.asarray(motion.v(t), dtype=float), h, constant_tau)
    A, B = np.asarray(G.A), np.asarray(G.B)
    C, D = np.asarray(G.C), np.asarray(G.D)
    n, m = A.shape[0], B.shape[1]
    # exact over a step for inputs linear in time (first-order hold): the road velocities
    # are known at both ends; the controller's forces are held (a sampled controller)
    M_ = np.zeros((n + 2 * m, n + 2 * m))
    M_[:n, :n], M_[:n, n:n + m] = A * h, B * h
    M_[n:n + m, n + m:] = np.eye(m)
    E = scipy.linalg.expm(M_)
    Ad, G0, G1 = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    ins = list(G.input_labels)
    iw = [ins.index(x) for x in wheels.inputs("velocity")]
    iu = [ins.index(x) for x in control_inputs(car)]
    L = car.wheelbase
    s = np.asarray(motion.s(t), dtype=float)
    v = np.asarray(motion.v(t), dtype=float)
    if profile.x_start > -L + 1e-9 or profile.x_end < float(s[-1]) + ell:
        raise ParameterError("profile", f"{profile.x_start:g} … {profile.x_end:g} m",
                             f"a road from −{L:g} m (the rear wheel) to "
                             f"{float(s[-1]) + ell:g} m (the look-ahead at the end)")
    taps_off = ell - dx * np.arange(1, T + 1)
    if constant_tau:
        vbar = float(np.mean(v))
        bank = [min(bank, key=lambda b: abs(b.speed - vbar))]
    r = float(bank[0].lookahead_noise)
    beta = 1.0 / (1.0 + r * r)
    if r > 0 and M > 0:
        # the sensor's error field: one standard normal per Δx of road and track
        cells = np.random.default_rng(seed).standard_normal(
            (len(tracks), int(math.ceil((profile.x_end - profile.x_start) / dx)) + 2))
        sig = math.sqrt(bank[0].noise_variance) / bank[0].speed  # tap RMS / v

    def measured(k, p, x, vk):
        """The taps of track k as the controller knows them (look-ahead noise), for a
        block of steps (rows)."""
        if r == 0 or M == 0:
            return p
        j = np.floor((x[:, :M] - profile.x_start) / dx).astype(np.int64)
        out = p.copy()
        out[:, :M] = beta * (p[:, :M] + r * sig * vk[:, None] * cells[k, j])
        return out

    def taps_of(k0, k1):
        """Every track's taps at the steps k0 … k1 − 1, (steps, tracks·T), vectorised."""
        cols = []
        for tr in range(len(tracks)):
            if constant_tau:
                # the road velocity at the look-ahead point j·Δx/v̄ ago, as if v = v̄
                tj = t[k0:k1, None] - dx * np.arange(1, T + 1)[None, :] / vbar
                xs = np.clip(ell + np.interp(tj, t, s, left=s[0]), profile.x_start, None)
                p = np.interp(tj, t, v, left=0.0) * profile.slope(xs, track=tix[tr])
                cols.append(measured(tr, p, xs, np.interp(tj[:, 0], t, v)))
            else:
                xs = s[k0:k1, None] + taps_off[None, :]
                cols.append(measured(tr, v[k0:k1, None] * profile.slope(xs, track=tix[tr]),
                                     xs, v[k0:k1]))
        return np.concatenate(cols, axis=1)

    # each wheel's road velocity over the whole run, on its own track, and its share of
    # every step's state update (first-order hold), all steps at once
    qw = np.stack([v * profile.slope(s - lag, track=k)
                   for lag, k in zip(wheels.lags, wix, strict=True)])
    dq = np.zeros_like(qw)
    dq[:, :-1] = qw[:, 1:] - qw[:, :-1]
    road_step = (G0[:, iw] @ qw + G1[:, iw] @ dq).T  # (K, n)
    Gu = G0[:, iu]
    X = np.zeros((len(t), n))
    forces = np.zeros((len(t), len(iu)))
    x = np.zeros(n)
    block = 2048  # steps whose taps are formed at once (bounded memory on long runs)
    for k0 in range(0, len(t), block):
        k1 = min(len(t), k0 + block)
        P = taps_of(k0, k1)
        for k in range(k0, k1):
            Kx, Kp = (bank[0].Kx, bank[0].Kp) if constant_tau else _gains(bank, v[k])
            u = Kx @ x + Kp @ P[k - k0]
            X[k] = x
            forces[k] = u
            x = Ad @ x + Gu @ u + road_step[k]
    inp = np.zeros((len(t), m))
    inp[:, iw] = qw.T
    inp[:, iu] = forces
    out = X @ C.T + inp @ D.T
    res = {"t": t}
    for i, o in enumerate(G.output_labels):
        res[o] = out[:, i]
    for i, o in enumerate(control_inputs(car)):
        res[o] = forces[:, i]
    return res
