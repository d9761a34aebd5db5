"""Limits of performance (issue #28): the Youla/Ritz upper bound and the lower bounds beside
the designs of the same objective and limits, in one process.

* quarter car, default limits, EF-H∞ of road velocity → z̈: the limit against the tire-hop
  invariant point √(k_t·m_u)/m_s = 3.4894 and against ``design_hinf``;
* half car (Table 1), FF-H∞ on 6.55–9.25 Hz with the default limits: ``design_ffhinf``'s
  verified band peak against the limit (the Laguerre basis alone, and with the design as the
  central element);
* ``h2`` (comfort-weighted state feedback, ideal actuator) and ``h2-of`` (output feedback, the
  actuator and sensors): the limit against the Riccati optimum and against the designs;
* ``h2-of`` on another car (heavier body, softer springs) on a class D road at 25 m/s.

Run: python benchmarks/bench_limits.py
"""

import dataclasses
import math
import time

from _common import machine

import ridebands as rb
from ridebands.synthesis import (
    Constraints,
    comfort_plant,
    design_ffhinf,
    design_h2,
    design_h2_of,
    design_hinf,
    limit_outputs,
    optimality,
    performance_limit,
    suspension_plant,
)
from ridebands.synthesis.realistic import Actuator


def timed(fn):
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def row(case, design, t_design, lim):
    o = optimality(design, lim)
    lo = f"{lim.limit_lower:.5g} ({lim.lower_kind.split(' (')[0]})"
    print(f"| {case} | {design:.5g} ({t_design:.1f} s) | {lim.limit_upper:.5g} | {lo} | "
          f"{100 * o['gap']:+.2f} % | {lim.basis_size} / {lim.parameters} | "
          f"{lim.controller.nstates} → {lim.reduced.nstates if lim.reduced else '-'} | "
          f"{lim.time_s:.1f} s (lower {lim.time_lower_s:.2f} s) |")
    hist = ", ".join(f"{h['order']}: {h['verified']:.5g}" for h in lim.history)
    print(f"|   values per Laguerre order: {hist} | | | | | | | |")


def main():
    print(machine(), "(a shared machine: timings are indicative)")
    print("| case | design (time) | limit_upper | limit_lower | design gap | basis / params "
          "| K order → reduced | time |")
    print("|---|---|---|---|---|---|---|---|")
    c = Constraints()
    # quarter car EF-H∞
    q = rb.QuarterCar()
    P = suspension_plant(q, c)
    lims = c.limits(limit_outputs(q))
    d, td = timed(lambda: design_hinf(q, c))
    lim = performance_limit(P, 0, 1, objective="hinf", outputs=["z_s_ddot"], constraints=lims,
                            margin=c.margin)
    print(f"(invariant point √(k_t·m_u)/m_s = {math.sqrt(q.k_t * q.m_u) / q.m_s:.5f})")
    row("quarter car EF-H∞", d.verified["hinf"], td, lim)
    # half car FF-H∞
    h = rb.HalfCar()
    band = (6.55, 9.25)
    P = suspension_plant(h, c)
    lims = c.limits(limit_outputs(h))
    d, td = timed(lambda: design_ffhinf(h, c, band_hz=band))
    for central, label in ((None, "Laguerre only"), (d.controller, "+ the design")):
        lim = performance_limit(P, 0, 2, objective="hinf", outputs=["z_c_ddot"],
                                constraints=lims, band_hz=band, margin=c.margin,
                                central=central)
        row(f"half car FF-H∞ {band} Hz, {label}", d.verified["band_peak"], td, lim)
    # h2 and h2-of on the paper's car, and h2-of on another car, class D, 25 m/s
    other = dataclasses.replace(h, m_c=850.0, J_c=1400.0, k_f=8000.0, k_r=8000.0)
    for car, speed, road, label in ((h, 20.0, "C", "Table 1, C, 20 m/s"),
                                    (other, 25.0, "D", "another car, D, 25 m/s")):
        for sf in ((True, False) if car is h else (False,)):
            if sf:
                P, nmeas, ncon, lims = comfort_plant(car, c, actuator=Actuator(math.inf),
                                                     speed=speed, road=road,
                                                     state_feedback=True)
                d, td = timed(lambda car=car, speed=speed, road=road: design_h2(
                    car, c, speed=speed, road=road))
            else:
                P, nmeas, ncon, lims = comfort_plant(car, c, speed=speed, road=road)
                d, td = timed(lambda car=car, speed=speed, road=road: design_h2_of(
                    car, c, speed=speed, road=road))
            lim = performance_limit(P, nmeas, ncon, objective="h2", constraints=lims,
                                    margin=c.margin, orders=(1,))
            row(f"{'h2' if sf else 'h2-of'} ({label})", d.details.h2_norm, td, lim)


if __name__ == "__main__":
    main()
