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

from ..checks import check_positive
from ..errors import DesignError, ParameterError
from ..road import as_road
from .designs import _weighted_plant, lqr_weights
from .plants import Constraints, control_inputs, road_velocity_inputs

__all__ = ["PreviewDesign", "design_preview", "design_preview_bank", "simulate_preview"]


@dataclass
class PreviewDesign:
    """A preview LQ controller at one speed: u = Kx·x + Kp·p.

    Attributes
    ----------
    car : HalfCar
    speed : float
        m/s.
    dx : float
        Tap spacing, m.
    lookahead : float
        ℓ, m.
    n_taps : int
        T = (ℓ + L)/Δx.
    Kx, Kp : ndarray
        Gains on the car's states and on the taps.
    closed_loop : control.StateSpace
        Discrete (dt = Δx/v): input ``e`` (the newest previewed road velocity, m/s, white of
        variance ``noise_variance``), outputs the weighted LQR outputs; its H2 cost is
        trace(C·P·Cᵀ) + D·Dᵀ·σ² with P = dlyap(A, σ²·B·Bᵀ).
    reference_loop : control.StateSpace
        The same with the non-preview LQ gain (taps ignored).
    noise_variance : float
        σ² = S_q̇/(2·Δt).
    cost, reference_cost : float
        Stationary E[zᵀz] of the two loops.
    rms, reference_rms : dict
        Stationary RMS of each normalised output (stroke/limit, load/static, force/limit, ...).
    info : dict

    Examples
    --------
    >>> import ridebands as rb
    >>> d = design_preview(rb.HalfCar(), speed=14.0)
    >>> d.n_taps, bool(d.cost < d.reference_cost)
    (112, True)
    """

    car: object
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

    @property
    def cost_ratio(self) -> float:
        """Preview cost / non-preview cost."""
        return self.cost / self.reference_cost


def _augmented(car, c, w, v, dx, lookahead):
    if car.kind != "half":
        raise ParameterError("car", car.kind, "a HalfCar (the preview plant of the quarter car "
                             "has no rear axle, the full car's is not built yet)")
    P, scale = _weighted_plant(car, c, w)
    wn, un = road_velocity_inputs(car), control_inputs(car)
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
    Bf, Br, Bu = Bd[:, iw[0]], Bd[:, iw[1]], Bd[:, iu]
    L = car.wheelbase
    n_base = int(round(L / dx))
    n_ahead = int(round(lookahead / dx))
    if abs(n_base * dx - L) > 1e-9 * L or abs(n_ahead * dx - lookahead) > 1e-9 * max(lookahead, 1):
        raise ParameterError("dx", dx, f"a spacing that divides the wheelbase {L:g} m and the "
                             f"look-ahead {lookahead:g} m")
    T = n_base + n_ahead
    na = n + T
    Aa = np.zeros((na, na))
    Aa[:n, :n] = Ad
    Aa[:n, n + T - 1] += Br  # rear input: p_T
    Ea = np.zeros((na, 1))
    if n_ahead:
        Aa[:n, n + n_ahead - 1] += Bf  # front input: p_M
    else:
        Ea[:n, 0] += Bf  # front input: e_k itself
    Aa[n, :] = 0.0
    Ea[n, 0] = 1.0  # p_1 ← e_k
    for j in range(1, T):
        Aa[n + j, n + j - 1] = 1.0  # p_{j+1} ← p_j
    Ba = np.vstack([Bu, np.zeros((T, len(iu)))])
    Ca = np.hstack([C, np.zeros((C.shape[0], T))])
    Du = D[:, iu]
    return dict(Aa=Aa, Ba=Ba, Ea=Ea, Ca=Ca, Du=Du, n=n, T=T, dt=dt, Ad=Ad, Bu=Bu, C=C,
                outputs=list(P.output_labels), scale=np.asarray(scale, dtype=float),
                n_ahead=n_ahead, states=list(P.state_labels), inputs=un)


def _dlqr(A, B, Q, R, N):
    X = scipy.linalg.solve_discrete_are(A, B, Q, R, s=N)
    return -np.linalg.solve(R + B.T @ X @ B, B.T @ X @ A + N.T)


def _evaluate(a, F, s2):
    Acl = a["Aa"] + a["Ba"] @ F
    if np.abs(np.linalg.eigvals(Acl)).max() >= 1.0:
        raise DesignError("the preview loop is unstable")
    Ccl = a["Ca"] + a["Du"] @ F
    Pc = scipy.linalg.solve_discrete_lyapunov(Acl, s2 * a["Ea"] @ a["Ea"].T)
    var = np.einsum("ij,jk,ik->i", Ccl, Pc, Ccl)
    cl = control.ss(Acl, a["Ea"], Ccl, np.zeros((Ccl.shape[0], 1)), a["dt"],
                    inputs=["e"], outputs=a["outputs"])
    return cl, float(var.sum()), var


def design_preview(car=None, constraints: Constraints | None = None, *, speed: float,
                   lookahead: float = 0.0, dx: float = 0.025, weights: dict | None = None,
                   road="C") -> PreviewDesign:
    """H2 (LQ) wheelbase and look-ahead preview by the discrete Riccati equation on the car
    with its distance-sampled delay line (module docstring), with the LQR's weights.

    Parameters
    ----------
    car : HalfCar, optional
    constraints : Constraints, optional
        Normalise the limited outputs as in :func:`ridebands.synthesis.design_lqr`.
    speed : float
        m/s.
    lookahead : float
        Look-ahead ℓ of a road sensor ahead of the front axle, m (0: wheelbase preview).
    dx : float
        Tap spacing, m (divides the wheelbase and ℓ).
    weights : dict, optional
        As :func:`ridebands.synthesis.design_lqr`.
    road : str or ISORoad
        Scales the white road velocity (the ratios do not depend on it).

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
    from .designs import _constraints, _vehicle
    from .realistic import road_velocity_density

    t0 = time.perf_counter()
    car = HalfCar() if car is None else _vehicle(car)
    c = _constraints(constraints)
    v = check_positive("speed", speed)
    dx = check_positive("dx", dx)
    ell = check_positive("lookahead", lookahead, allow_zero=True)
    w = lqr_weights(weights)
    a = _augmented(car, c, w, v, dx, ell)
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
    F0a = np.hstack([F0, np.zeros((F0.shape[0], a["T"]))])
    s2 = road_velocity_density(as_road(road), v) / (2 * dt)
    cl, cost, var = _evaluate(a, F, s2)
    ref, ref_cost, ref_var = _evaluate(a, F0a, s2)
    sc = a["scale"]
    names = a["outputs"]
    rms = {o: float(math.sqrt(x) / s) for o, x, s in zip(names, var, sc, strict=True)}
    rrms = {o: float(math.sqrt(x) / s) for o, x, s in zip(names, ref_var, sc, strict=True)}
    return PreviewDesign(car, v, dx, ell, a["T"], F[:, :a["n"]], F[:, a["n"]:], cl, ref, s2,
                         cost, ref_cost, rms, rrms,
                         {"time_s": time.perf_counter() - t0, "dt": dt, "weights": w,
                          "states": a["states"], "inputs": a["inputs"],
                          "solver": "scipy.linalg.solve_discrete_are"})


def design_preview_bank(car=None, constraints: Constraints | None = None, *, speeds,
                        lookahead: float = 0.0, dx: float = 0.025, weights: dict | None = None,
                        road="C") -> list[PreviewDesign]:
    """Preview designs at several speeds: gains of one shape (the taps are in distance),
    interpolated in speed by :func:`simulate_preview`.

    Parameters
    ----------
    car, constraints, lookahead, dx, weights, road
        As :func:`design_preview`.
    speeds : sequence of float
        Increasing, m/s.

    Returns
    -------
    list of PreviewDesign

    Examples
    --------
    >>> import ridebands as rb
    >>> bank = design_preview_bank(rb.HalfCar(), speeds=[5.0, 15.0, 28.0])
    >>> [d.n_taps for d in bank]
    [112, 112, 112]
    """
    vs = [check_positive("speeds", s) for s in speeds]
    if len(vs) < 1 or any(b <= a for a, b in zip(vs, vs[1:], strict=False)):
        raise ParameterError("speeds", speeds, "increasing speeds")
    return [design_preview(car, constraints, speed=s, lookahead=lookahead, dx=dx,
                           weights=weights, road=road) for s in vs]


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
                     constraints: Constraints | None = None) -> dict:
    """The preview loop on a road profile and a speed history, from rest at equilibrium.

    The car is integrated exactly over each step of ``timepts`` for road velocities linear
    over the step and the forces held (the PTIM's exponential of a linear system, with a
    first-order hold of the road); the controller updates at every step with the gains
    interpolated at v(t). Speed-aware (default): the taps are the road velocities
    v(t)·q'(x) at the distances x_f(t) + ℓ − j·Δx — the rear tap is the road under the rear
    wheel, τ(t) exact. ``constant_tau=True``: the controller of the bank's speed nearest the
    mean time-samples the front road velocity as if the speed were constant at the mean,
    tap j = q̇(x_f + ℓ at t − j·Δx/v̄), so the rear tap is q̇_f(t − τ̄).

    Parameters
    ----------
    bank : list of PreviewDesign
    profile : RoadProfile
        From at most −L (the rear wheel starts there, the front at 0, as in
        :class:`ridebands.WheelInputs`) to the last distance plus ℓ.
    motion : SpeedProfile
    timepts : array_like
        Uniform times, s (the step should be ≤ Δx/v_max).
    constant_tau : bool
    constraints : Constraints, optional

    Returns
    -------
    dict
        ``t``, and per output of the car (``z_c_ddot``, ``phi_c_ddot``, ``defl_f``, ``defl_r``,
        ``tire_f``, ``tire_r``, ``u_f``, ``u_r``) its samples.

    Examples
    --------
    >>> import numpy as np, ridebands as rb
    >>> bank = design_preview_bank(rb.HalfCar(), speeds=[10.0, 20.0])
    >>> road = rb.RoadProfile.iso8608("C", x_end=120.0, seed=1)
    >>> out = simulate_preview(bank, road, rb.ConstantSpeed(15.0), np.arange(0, 3.0, 1e-3))
    >>> out["z_c_ddot"].shape
    (3000,)
    """
    from ..vehicles import vehicle_model

    car = bank[0].car
    dx, ell, T = bank[0].dx, bank[0].lookahead, bank[0].n_taps
    t = np.asarray(timepts, dtype=float)
    h = float(t[1] - t[0])
    G = vehicle_model(car, actuators=True, road_input="velocity")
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
    iw = [ins.index(x) for x in road_velocity_inputs(car)]
    iu = [ins.index(x) for x in control_inputs(car)]
    L = car.wheelbase
    s = np.asarray(motion.s(t), dtype=float)
    v = np.asarray(motion.v(t), dtype=float)
    x0 = 0.0  # the front wheel at s(t), the rear at s(t) − L, as WheelInputs places them
    if profile.x_start > -L + 1e-9 or profile.x_end < float(s[-1]) + ell:
        raise ParameterError("profile", f"{profile.x_start:g} … {profile.x_end:g} m",
                             f"a road from −{L:g} m (the rear wheel) to "
                             f"{float(s[-1]) + ell:g} m (the look-ahead at the end)")
    taps_off = ell - dx * np.arange(1, T + 1)
    if constant_tau:
        vbar = float(np.mean(v))
        d = min(bank, key=lambda b: abs(b.speed - vbar))
        bank = [d]
    x = np.zeros(n)
    out = np.zeros((len(t), C.shape[0]))
    forces = np.zeros((len(t), len(iu)))
    xfs = x0 + s
    qfs = v * profile.slope(xfs)
    qrs = v * profile.slope(xfs - L)
    for k in range(len(t)):
        xf = xfs[k]
        qf, qr = qfs[k], qrs[k]
        if constant_tau:
            # the front road velocity (at the look-ahead point) j·Δx/v̄ ago, as if v = v̄
            tj = t[k] - (dx * np.arange(1, T + 1) - 0.0) / vbar
            past = np.interp(tj, t[: k + 1], s[: k + 1], left=s[0])
            p = np.interp(tj, t[: k + 1], v[: k + 1], left=0.0) * profile.slope(
                np.clip(x0 + ell + past, profile.x_start, None))
            Kx, Kp = bank[0].Kx, bank[0].Kp
        else:
            p = v[k] * profile.slope(xf + taps_off)
            Kx, Kp = _gains(bank, v[k])
        u = Kx @ x + Kp @ p
        inp = np.zeros(m)
        inp[iw[0]], inp[iw[1]] = qf, qr
        inp[iu] = u
        forces[k] = u
        out[k] = C @ x + D @ inp
        if k + 1 < len(t):
            ramp = np.zeros(m)
            ramp[iw[0]], ramp[iw[1]] = qfs[k + 1] - qf, qrs[k + 1] - qr
            x = Ad @ x + G0 @ inp + G1 @ ramp
    res = {"t": t}
    for i, o in enumerate(G.output_labels):
        res[o] = out[:, i]
    for i, o in enumerate(control_inputs(car)):
        res[o] = forces[:, i]
    return res
