"""``design_robust(..., refine=True)`` (#28): a controller of the LQG's order optimised
directly over the two payload vertices, against the LQG candidates and the nominal ``h2-of``.

Paper case (``rb.Scenario()``), the refinement with the body's rotations free (a_v alone)
and held at the LQG's (``refine_rotations="lqg"``): each payload vertex's exact a_v over the
run (PEM, sensor noise included) against its own passive car, the limits on the scenario's
realisation, the guardian map over the interval; the time of ``design_robust`` with and without the
refinement in one process.

Run: python benchmarks/bench_robust_fixed_order.py
"""

import os
import time

import numpy as np

import ridebands as rb
from ridebands import comfort, stochastic, synthesis
from ridebands.errors import LimitViolation
from ridebands.synthesis import realistic as rl
from ridebands.synthesis.verify import verify_design

sc = rb.Scenario()
chk = sc.check()
opts = {k: v for k, v in sc.design_options("robust").items() if k != "refine"}
axes = comfort.seat_axes(sc.vehicle)
t = np.linspace(0.0, sc.duration, 701)
noisy = rl._noisy_check(chk, sc.sensors.channels(sc.vehicle))
print(f"load average at the start: {os.getloadavg()[0]:.2f} (2 cores, shared)")


def a_v(sys, noise=None, axis="a_v"):
    return stochastic.comfort_value(sys, axes, sc.road, sc.motion, t, delay=sc.delay,
                                    noise=noise)[axis]


h2of = synthesis.design("h2-of", sc.vehicle, sc.constraints, check=chk,
                        **sc.design_options("h2-of"))
t0 = time.perf_counter()
lqg = synthesis.design("robust", sc.vehicle, sc.constraints, check=chk, **opts)
t_lqg = time.perf_counter() - t0
t0 = time.perf_counter()
ref = synthesis.design("robust", sc.vehicle, sc.constraints, check=chk, refine=True, **opts)
t_ref = time.perf_counter() - t0
ref_lqg = synthesis.design("robust", sc.vehicle, sc.constraints, check=chk, refine=True,
                           refine_rotations="lqg", **opts)
r = ref.details.refinement
times = ", ".join(f"{x['time_s']:.1f} s" for x in r["rounds"])
print(f"\ndesign_robust: {t_lqg:.1f} s (LQG candidates), {t_ref:.1f} s with refine=True "
      f"(refinement rounds {times}); "
      f"load average now {os.getloadavg()[0]:.2f}")
for i, x in enumerate(r["rounds"]):
    print(f"round {i + 1}: margins {x['margins']}, {x['iterations']} trust-constr iterations "
          f"({x['status']}), worst-vertex stationary a_v {x['worst_before']:.4f} -> "
          f"{x['worst']}; every 10 iterations: {np.round(x['history'], 4).tolist()}")
print(f"kept: {r['note']}; worst-vertex stationary a_v at {opts['speed']:g} m/s: refined "
      f"{r.get('worst_stationary_av', float('nan')):.4f}, LQG kept "
      f"{r['lqg_worst_stationary_av']:.4f}")

print("\n| controller | vertex | a_v / its passive car (run) | pitch a_w / passive | "
      "within the limits | tire-load ratio peak | stroke peak (m) | force peak (N) |")
print("|---|---|---|---|---|---|---|---|")
rows = {}
for name, d in (("h2-of", h2of), ("robust, LQG", lqg), ("robust, refine=True", ref),
                ('robust, refine=True, refine_rotations="lqg"', ref_lqg)):
    rows[name] = []
    for v in sc.payload.vehicles(sc.vehicle):
        loop = rl.output_feedback_loop(v, d.controller, sc.actuator, sc.sensors, "vertex")
        noise = {f"n_{s}": a for s, a in sc.sensors.channels(v).items()
                 if f"n_{s}" in loop.input_labels}
        passive = rb.vehicle_model(v, road_input="velocity")
        ratio = a_v(loop, noise) / a_v(passive)
        pitch = a_v(loop, noise, "phi_c_ddot") / a_v(passive, None, "phi_c_ddot")
        try:
            f = verify_design(loop, v, sc.constraints, check=noisy).to_dict()
            ok = "yes"
        except LimitViolation as e:
            f = e.peaks
            ok = "no: " + ", ".join(f"{k} {x:.3f} > {lim:g}" for k, (x, lim) in e.broken.items())
        rows[name].append(ratio)
        print(f"| {name} | sprung mass × {v.m_c / sc.vehicle.m_c:.2f} | {ratio:.3f} | "
              f"{pitch:.3f} | {ok} | "
              f"{f['tire_load_ratio_peak']:.3f} | {f['stroke_peak_m']:.4f} | "
              f"{f['force_peak_n']:.0f} |")
    cert = rl.payload_stability(sc.vehicle, d.controller, sc.actuator, sc.sensors,
                                sc.payload, sc.constraints.margin)
    print(f"| {name} | guardian map | {cert['status']} | | | | | |")
print("\nworst vertex: " + ", ".join(f"{k} {max(x):.3f}" for k, x in rows.items())
      + " (target 0.60)")
print(f"robust kept with refine=True: {ref.details.designed_for}, "
      f"{ref.controller.nstates} states")
