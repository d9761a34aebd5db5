"""The preview bank (layer 6): preview designs at several speeds as one time-varying
:class:`~ridebands.synthesis.controller.Controller` — the loop simulated on a road profile
and a speed history (:func:`simulate_preview`, the gains interpolated in speed) and its
ensemble statistics by Monte Carlo over realisations of the scenario's road, with the 99 %
χ² band. The one-speed design (the delay line in distance, the discrete Riccati equation)
is :mod:`ridebands.synthesis.preview`.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg

from ..checks import check_bool, check_positive, check_seed, renamed
from ..errors import ParameterError, ParameterTypeError
from .controller import check_runs, ensemble_statistics
from .plants import Constraints, control_inputs
from .preview import PreviewDesign, _preview_wheels, design_preview

__all__ = ["PreviewBank", "design_preview_bank", "simulate_preview"]


class PreviewBank(list):
    """The preview designs of a bank (a list of :class:`PreviewDesign` at increasing speeds,
    what :func:`design_preview_bank` returns) as a
    :class:`~ridebands.synthesis.controller.Controller`: time-varying (the gains are
    interpolated in speed), ``simulate`` runs :func:`simulate_preview` on the wheel inputs'
    road profile and speed history, ``statistics`` are a Monte Carlo over realisations of
    the scenario's road (``statistics_method`` "montecarlo", as a scheduled bank); nothing is
    verified at design time (``verification`` is None: a study judges its limits on the
    realisation).

    Examples
    --------
    >>> import ridebands as rb
    >>> bank = design_preview_bank(rb.HalfCar(), speeds=[10.0, 20.0])
    >>> bank.name, bank.time_invariant, bank.statistics_method, [d.speed for d in bank]
    ('preview', False, 'montecarlo', [10.0, 20.0])
    """

    name = "preview"
    time_invariant = False
    structure = "a speed-scheduled preview bank"
    statistics_method = "montecarlo"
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

    def statistics(self, scenario, timepts=None, *, n_runs: int = 100):
        """RMS(t) with its 99 % χ² band and the weighted RMS per comfort axis of the preview
        loop, from a Monte Carlo of ``n_runs`` realisations of the scenario's road (its
        seed, realisation j as ``scenario.random_inputs()`` makes it, long enough for the
        look-ahead), each simulated by :func:`simulate_preview` on the scenario's motion and
        time grid (:func:`ridebands.synthesis.controller.ensemble_statistics`).

        Parameters
        ----------
        scenario : Scenario
            Of the bank's vehicle, with the exact rear delay (the preview loop's rear wheel
            is the front track's road a wheelbase later, always exact).
        timepts : None
            The Monte Carlo runs on ``scenario.time_grid()``: other times are refused.
        n_runs : int
            Realisations (at least 2).

        Returns
        -------
        (RMSResult, dict)
        """
        from ..comfort import seat_axes
        from .plants import performance_outputs

        if timepts is not None:
            raise ParameterTypeError("timepts", "times", "None: the Monte Carlo of a preview "
                                     "bank runs on the scenario's time grid")
        n_runs = check_runs(n_runs)
        bank = _check_bank(self)
        if scenario.vehicle != bank[0].vehicle:
            raise ParameterError("scenario.vehicle", scenario.vehicle.kind,
                                 "the vehicle the bank was designed for")
        if scenario.delay != "exact":
            raise ParameterError("scenario.delay", scenario.delay, "'exact' (the preview "
                                 "loop's rear wheel meets the front track's road exactly)")
        t = scenario.time_grid()
        inputs = scenario.random_inputs()
        names = list(dict.fromkeys([*performance_outputs(scenario.vehicle),
                                    *(n for n, _, _ in seat_axes(scenario.vehicle))]))
        Y = {k: np.empty((n_runs, t.size)) for k in names}
        for j in range(n_runs):
            profile = inputs.profile(scenario.duration, first=j, ahead=bank[0].lookahead)
            y = simulate_preview(bank, profile, scenario.motion, t)
            for k in names:
                Y[k][j] = y[k]
        return ensemble_statistics(Y, scenario, n_runs)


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


def _gain_weights(bank, v):
    """For each speed of ``v``: the bank's design i below it and the weight s of design i + 1
    (K(v) = (1 − s)·K_i + s·K_{i+1}, the speed clipped to the bank's range; i = 0, s = 0 for
    a one-design bank)."""
    vs = np.array([d.speed for d in bank])
    if len(bank) == 1:
        return np.zeros(v.size, dtype=np.int64), np.zeros(v.size)
    vc = np.clip(v, vs[0], vs[-1])
    i = np.clip(np.searchsorted(vs, vc) - 1, 0, len(vs) - 2)
    return i, (vc - vs[i]) / (vs[i + 1] - vs[i])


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
    # the gains interpolated in speed, K(v_k) = (1 − s_k)·K_i + s_k·K_{i+1}: the state gains
    # formed for every step at once, the taps' share of the forces for a block of steps by
    # one product with every design's tap gain (linear in the gains: the same forces)
    gi, gs = _gain_weights(bank, v)
    Kx_all = np.stack([d.Kx for d in bank])
    Kp_all = np.concatenate([d.Kp for d in bank])  # (designs·nu, taps)
    nu = Kx_all.shape[1]
    two = len(bank) > 1
    block = 2048  # steps whose taps are formed at once (bounded memory on long runs)
    for k0 in range(0, len(t), block):
        k1 = min(len(t), k0 + block)
        i, w = gi[k0:k1], gs[k0:k1, None]
        Q = (taps_of(k0, k1) @ Kp_all.T).reshape(k1 - k0, len(bank), nu)
        rows = np.arange(k1 - k0)
        if two:
            Kx = (1 - w[:, :, None]) * Kx_all[i] + w[:, :, None] * Kx_all[i + 1]
            tap_u = (1 - w) * Q[rows, i] + w * Q[rows, i + 1]
        else:
            Kx = np.broadcast_to(Kx_all[0], (k1 - k0,) + Kx_all.shape[1:])
            tap_u = Q[:, 0]
        for k in range(k0, k1):
            u = Kx[k - k0] @ x + tap_u[k - k0]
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
