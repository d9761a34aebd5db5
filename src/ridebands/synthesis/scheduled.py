"""Speed-scheduled finite-frequency H∞: one FF-H∞ gain per speed, aimed at the DFD band
tracked at that speed, interpolated in speed and run as a linear time-varying closed loop.

Rule: K(v) is the entry-wise linear interpolation of the designed gains between the two
neighbouring design speeds, held constant below the lowest and above the highest. Every
frozen closed loop A + B2·K(v) is checked on a 0.25 m/s grid over the run's speed range
(stable with the margin), and the LTV closed loop is simulated on the paper's case with PTIM
(H and B frozen over each 1 ms step at the step's mid-point speed).
"""

from __future__ import annotations

import math
import time

import numpy as np

from .. import ptim
from ..errors import DesignError, ParameterError
from ..road import N0, class_value
from ..timefreq import TimeFrequency, track_band
from ..vehicle import HalfCar, half_car_model
from .hinf import design_ffhinf
from .lmi import Design, band_peak, check_band, check_limits, hinf_norm
from .plant import Constraints

__all__ = ["band_at_speed", "design_scheduled", "ScheduledDesign"]


def band_at_speed(car: HalfCar, v: float, road_class: str = "C", weighting: str = "Wk",
                  fmin: float = 0.5, fmax: float = 20.0) -> tuple[float, float]:
    """The DFD band (half-power, ``weighting``-weighted z̈_c) of the passive car at constant
    speed v: the stationary PSD |H_f + H_r·e^{−i2πfL/v}|²·G_d(f/v)/v from the frequency
    response, tracked like any time–frequency distribution (one slice)."""
    sys = half_car_model(car)
    f = np.arange(0.02, 25.0, 0.02)
    H = np.asarray(sys[["z_c_ddot"], ["q_f", "q_r"]](2j * np.pi * f))[0]
    L = car.wheelbase
    Y = H[0] + H[1] * np.exp(-2j * np.pi * f * L / v)
    n = f / v
    S = np.abs(Y) ** 2 * class_value(road_class) * (n / N0) ** -2.0 / v
    S = np.where((n >= 0.011) & (n <= 11.0), S, 0.0)  # the ISO band of the profiles
    b = track_band(TimeFrequency(np.array([0.0]), f, S[:, None], "stationary"),
                   weighting=weighting, fmin=fmin, fmax=fmax)
    return float(b.f_lo[0]), float(b.f_hi[0])


class ScheduledDesign(Design):
    """A bank of FF-H∞ gains K_i at speeds v_i; ``gain(v)`` interpolates (see module)."""

    def gain(self, v: float | None = None) -> np.ndarray:
        if v is None:
            return self.K
        speeds = self.extra["speeds"]
        bank = np.asarray(self.extra["gains"])
        v = float(np.clip(v, speeds[0], speeds[-1]))
        return np.array([[np.interp(v, speeds, bank[:, i, j]) for j in range(bank.shape[2])]
                         for i in range(bank.shape[1])])

    def to_dict(self) -> dict:
        d = super().to_dict()
        d["speeds"] = list(self.extra["speeds"])
        d["bands_hz"] = [list(b) for b in self.extra["bands"]]
        d["gains"] = np.asarray(self.extra["gains"]).tolist()
        return d


def design_scheduled(car: HalfCar | None = None, constraints: Constraints | None = None,
                     speeds=(3.5, 7.0, 10.5, 14.0, 17.5, 21.0, 24.5, 28.0),
                     road_class: str = "C", scenario=None, progress=None,
                     sigmas=(1.0,), deltas=(1.0,), budget: int = 5) -> ScheduledDesign:
    """FF-H∞ gains for the band tracked at each speed, scheduled by speed and verified as an
    LTV closed loop on the paper's case.

    ``design.K`` is the gain at the paper case's mean speed (for the JSON interface);
    ``design.gain(v)`` the scheduled gain. Each speed's FF-H∞ search gets ``budget`` solves
    (fewer than a single design's 8, to keep a bank of 8 speeds within a minute).
    """
    from ..scenario import Scenario

    car = HalfCar() if car is None else car
    constraints = Constraints() if constraints is None else constraints
    speeds = np.sort(np.asarray(speeds, dtype=float))
    if speeds.size < 2 or np.any(speeds <= 0):
        raise ParameterError("speeds", speeds.tolist(), "at least two speeds > 0 m/s")
    t0 = time.perf_counter()
    bands, gains, designs = [], [], []
    cache: dict = {}
    for v in speeds:
        lo, hi = band_at_speed(car, v, road_class)
        band = check_band((round(lo, 2), round(hi, 2)))
        if band not in cache:
            cache[band] = design_ffhinf(car, constraints, band_hz=band, sigmas=sigmas,
                                        deltas=deltas, budget=budget)
        d = cache[band]
        bands.append(band)
        gains.append(d.K)
        designs.append(d)
        if progress:
            progress(f"scheduled: v = {v:g} m/s, band {band[0]:.2f}-{band[1]:.2f} Hz, "
                     f"in-band peak {d.verified['band_peak']:.3f} "
                     f"(passive {d.verified['passive_band_peak']:.3f})")
    elapsed = time.perf_counter() - t0
    sc = Scenario() if scenario is None else scenario
    extra = {"speeds": speeds.tolist(), "bands": bands, "gains": np.array(gains)}
    mean_v = float(np.mean(sc.motion.v(sc.time_grid())))
    tmp = ScheduledDesign(np.asarray(gains[0]), designs[0].closed_loop, 0.0, "scheduled",
                          None, {}, extra=extra)
    K_mean = tmp.gain(mean_v)
    verified = _verify_scheduled(car, constraints, tmp, sc)
    from .lmi import closed_loop

    cl = closed_loop(car, K_mean, name="scheduled")
    summary_band = (float(np.median([b[0] for b in bands])),
                    float(np.median([b[1] for b in bands])))
    verified["band_peak"], _ = band_peak(cl, summary_band)
    verified["passive_band_peak"], _ = band_peak(half_car_model(car, road_input="velocity"),
                                                 summary_band)
    verified["hinf"] = hinf_norm(cl)
    bound = max(d.bound for d in designs)
    solver = {"name": "CLARABEL", "status": "optimal", "time_s": elapsed,
              "designs": len(cache)}
    return ScheduledDesign(K_mean, cl, bound, "scheduled", summary_band, solver, verified,
                           extra=extra)


def scheduled_response(car: HalfCar, design, scenario, profile=None):
    """The LTV closed loop of a scheduled design on a scenario's road (PTIM-GL3, H and B frozen
    over each step at the mid-point speed).

    Returns (t, y, names): outputs ``z_c_ddot, phi_c_ddot, defl_f, defl_r, tire_f, tire_r,
    u_f, u_r`` over t.
    """
    base = half_car_model(car, actuators=True, road_input="velocity")
    A, B = np.asarray(base.A), np.asarray(base.B)
    B1, B2 = B[:, :2], B[:, 2:]
    t = scenario.time_grid()
    vm = scenario.motion.v(0.5 * (t[1:] + t[:-1]))
    Ks = np.stack([design.gain(v) for v in vm])  # (S, 2, 8)
    Hs = A[None] + B2[None] @ Ks
    Bs = np.broadcast_to(B1, (vm.size,) + B1.shape)
    w = scenario.wheel_inputs(profile)
    tg = ptim.gauss_times(t)
    ug = w.velocity(tg.ravel()).reshape(1, 2, *tg.shape)
    X = ptim.ltv_gl3(Hs, Bs, t, ug)[0]  # (8, T)
    Kt = np.stack([design.gain(v) for v in scenario.motion.v(t)])  # (T, 2, 8)
    u = np.einsum("tij,jt->it", Kt, X)
    y = np.asarray(base.C) @ X + np.asarray(base.D)[:, 2:] @ u
    return t, np.vstack([y, u]), list(base.output_labels) + ["u_f", "u_r"]


def _verify_scheduled(car, constraints, design, scenario) -> dict:
    """Frozen stability on a speed grid and the LTV run of the scenario (PTIM)."""
    base = half_car_model(car, actuators=True, road_input="velocity")
    A, B2 = np.asarray(base.A), np.asarray(base.B)[:, 2:]
    v_all = scenario.motion.v(scenario.time_grid())
    worst = -math.inf
    for v in np.arange(max(0.0, v_all.min()), v_all.max() + 0.25, 0.25):
        lam = np.linalg.eigvals(A + B2 @ design.gain(v))
        worst = max(worst, float(lam.real.max()))
    if worst > -constraints.margin:
        raise DesignError(f"scheduled gains lose stability between design speeds: max Re λ = "
                          f"{worst:.3g} 1/s; use more design speeds")
    _, y, out = scheduled_response(car, design, scenario)
    peaks = check_limits(car, constraints, {k: y[out.index(k)] for k in
                                            ("defl_f", "defl_r", "tire_f", "tire_r", "u_f", "u_r")},
                         "scheduled LTV run breaks its limits")
    return {"max_real_eig": worst, **peaks}


def tracked_band(scenario=None, weighting: str = "Wk") -> tuple[float, float]:
    """The DFD summary band (Hz) of a scenario's passive car, from its evolutionary PSD (PEM):
    the default band of the FF-H∞ design (docs/dfd.md)."""
    from .. import stochastic, timefreq
    from ..scenario import Scenario

    sc = Scenario() if scenario is None else scenario
    t = np.linspace(0.0, sc.duration, int(round(sc.duration / 0.1)) + 1)
    r = stochastic.pem(half_car_model(sc.vehicle), sc.road_class, sc.motion, t, ["z_c_ddot"],
                       delay=sc.delay, wheelbase=sc.vehicle.wheelbase)
    tfr = timefreq.from_epsd(r.epsd, "z_c_ddot", np.arange(0.05, 25.0 + 1e-9, 0.05))
    s = timefreq.track_band(tfr, weighting=weighting).summary()
    return round(s["f_lo"], 2), round(s["f_hi"], 2)
