"""Conclusions that hold (#28): every design at its best and a fair baseline.

1. EF-H∞ (``design_hinf``): the best of the classic and dilated LMI families against the
   dilated family alone (the previous path), on quarter cars against the tire-hop invariant
   point √(k_t·m_u)/m_s (no force between the masses moves it) and on the half car.
2. ``passive-opt``: the Table 1 car's dampers tuned within the limits; the active designs'
   exact a_v against both passive cars.
3. ``robust``: its worst-vertex a_v over ±20 % payload, beside the nominal ``h2-of``
   controller's at the same vertices and whether that one holds the limits there.

Run: python benchmarks/bench_conclusions.py
"""

import math
import time

import numpy as np

import ridebands as rb
from ridebands import comfort, stochastic, synthesis
from ridebands.errors import LimitViolation
from ridebands.synthesis import realistic as rl
from ridebands.synthesis.designs import _sf_hinf, with_tightening
from ridebands.synthesis.plants import Constraints
from ridebands.synthesis.verify import verify_design

SEARCH = {"sigmas": (0.3, 1.0, 3.0), "deltas": (0.3, 1.0, 3.0), "budget": 14}  # design_hinf's
print("## 1. EF-H∞: best of the two families against the dilated family alone\n")
print("| car | floor √(k_t·m_u)/m_s | best of both (family) | time | dilated alone | time |")
print("|---|---|---|---|---|---|")
cars = [("default quarter car", rb.QuarterCar()),
        ("quarter car 450 kg / 50 kg / 1200 N·s/m", rb.QuarterCar(m_s=450.0, m_u=50.0,
                                                                 c_s=1200.0)),
        ("half car (Table 1)", rb.HalfCar())]
for name, car in cars:
    t0 = time.perf_counter()
    d = synthesis.design_hinf(car)
    t_new = time.perf_counter() - t0
    t0 = time.perf_counter()
    old = with_tightening(lambda cc, car=car: _sf_hinf("hinf", car, cc, None, (4.0, 7.0), None,
                                                       SEARCH, 2 * math.pi * 5.0),
                          Constraints(), None)
    t_old = time.perf_counter() - t0
    floor = (f"{math.sqrt(car.k_t * car.m_u) / car.m_s:.4f}" if car.kind == "quarter"
             else "–")
    print(f"| {name} | {floor} | {d.verified['hinf']:.4f} ({d.details.family}) | "
          f"{t_new:.2f} s | {old.verified['hinf']:.4f} | {t_old:.2f} s |")

print("\n## 2. The tuned passive car and the active designs against both passive cars\n")
sc = rb.Scenario()
chk = sc.check()
axes = comfort.seat_axes(sc.vehicle)
t = np.linspace(0.0, sc.duration, 701)
t0 = time.perf_counter()
po = synthesis.design("passive-opt", sc.vehicle, sc.constraints, check=chk,
                      **sc.design_options("passive-opt"))
t_po = time.perf_counter() - t0


def a_v(sys, noise=None):
    return stochastic.comfort_value(sys, axes, sc.road, sc.motion, t, delay=sc.delay,
                                    noise=noise)["a_v"]


a_p = a_v(sc.model(road_input="velocity"))
a_po = a_v(po.closed_loop)
print(f"passive-opt: {po.details.parameters} (× {po.details.factors}), "
      f"{po.details.evaluations} exact a_v evaluations, {t_po:.1f} s")
print("\n| design | a_v (m/s²) | / Table 1 car | / passive-opt |")
print("|---|---|---|---|")
print(f"| passive (Table 1) | {a_p:.4f} | 1 | {a_p / a_po:.3f} |")
print(f"| passive-opt | {a_po:.4f} | {a_po / a_p:.3f} | 1 |")
designs = {}
for m in ("lqr", "h2", "h2-of", "robust"):
    d = synthesis.design(m, sc.vehicle, sc.constraints, band_hz=(6.55, 9.25), check=chk,
                         **sc.design_options(m))
    designs[m] = d
    noise = {f"n_{s}": a for s, a in sc.sensors.channels(sc.vehicle).items()
             if f"n_{s}" in d.closed_loop.input_labels}
    v = a_v(d.closed_loop, noise)
    print(f"| {m} | {v:.4f} | {v / a_p:.3f} | {v / a_po:.3f} |")

print("\n## 3. robust against the nominal h2-of controller at the payload vertices\n")
print("| controller | vertex | a_v / its passive car | within the limits on the scenario |")
print("|---|---|---|---|")
noisy = rl._noisy_check(chk, sc.sensors.channels(sc.vehicle))
for m in ("h2-of", "robust"):
    d = designs[m]
    for v in sc.payload.vehicles(sc.vehicle):
        loop = rl.output_feedback_loop(v, d.controller, sc.actuator, sc.sensors, "vertex")
        noise = {f"n_{s}": a for s, a in sc.sensors.channels(v).items()
                 if f"n_{s}" in loop.input_labels}
        ratio = a_v(loop, noise) / a_v(rb.vehicle_model(v, road_input="velocity"))
        try:
            verify_design(loop, v, sc.constraints, check=noisy)
            ok = "yes"
        except LimitViolation as e:
            ok = "no: " + ", ".join(f"{k} {x:.3f} > {lim:g}" for k, (x, lim) in e.broken.items())
        print(f"| {m} | sprung mass × {v.m_c / sc.vehicle.m_c:.2f} | {ratio:.3f} | {ok} |")
print(f"\nrobust kept: {designs['robust'].details.designed_for}, weights raised "
      f"{designs['robust'].details.weights_tightened} times")

print("\n## 4. FF-H∞ on the DFD band: the dilated gain, the Youla family, the limit\n")
print("| case | band (Hz) | dilated (static) | best of both (family, order) | time | "
      "limit_upper | limit_lower (kind) | design gap |")
print("|---|---|---|---|---|---|---|---|")
from ridebands import timefreq  # noqa: E402
from ridebands.synthesis.gap import design_optimality  # noqa: E402

cases = [("paper case", rb.Scenario()),
         ("820 kg half car, class D, 25 m/s", rb.Scenario(
             vehicle=rb.HalfCar(m_c=820.0, J_c=1350.0, k_f=14000.0, k_r=13000.0, c_f=1300.0,
                                c_r=1250.0),
             road_class="D", seed=7, motion=rb.ConstantSpeed(25.0), duration=10.0))]
for name, case in cases:
    passive = case.model(road_input="velocity")
    dband, _ = timefreq.dfd_band(passive, case.road, case.motion, case.duration,
                                 output="z_c_ddot", delay=case.delay)
    s = dband.summary()
    band = (round(s["f_lo"], 2), round(s["f_hi"], 2))
    chk = case.check()
    t0 = time.perf_counter()
    try:
        d = synthesis.design_ffhinf(case.vehicle, case.constraints, band_hz=band, check=chk,
                                    family="best")
    except LimitViolation as e:  # the road is too rough for the limits: Gramian bounds only
        print(f"({name}: no design holds the limits on the realisation — "
              f"{str(e).split(' — ')[0].split(': ', 1)[1]}; designed on the Gramian bounds "
              "alone)")
        d = synthesis.design_ffhinf(case.vehicle, case.constraints, band_hz=band, family="best")
    t_d = time.perf_counter() - t0
    o = design_optimality(d, case.constraints)
    lo = (f"{o['limit_lower']:.4f} ({o['lower_kind'].split(' (')[0]})"
          if o.get("limit_lower") else f"– ({o.get('lower_kind')})")
    print(f"| {name} | {band[0]}–{band[1]} | {d.details.families['dilated']['gamma_verified']:.4f}"
          f" | {d.verified['band_peak']:.4f} ({d.details.family}, "
          f"{d.controller.nstates} states) | {t_d:.0f} s | {o['limit_upper']:.4f} | {lo} | "
          f"{100 * o['gap']:+.2f} % |")
