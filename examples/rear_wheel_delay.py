"""Exact rear-wheel delay against the paper's Padé form (Eq. 14): the lag, and what the Padé
phase error does to the body and pitch accelerations.

Run: python examples/rear_wheel_delay.py
"""

import numpy as np

import ridebands as rb
from ridebands.scenario import Scenario

sc = Scenario()
car, t = sc.vehicle, sc.time_grid()
for v in (5.0, 10.0, 20.0):
    tk = v / 2.0
    tau = float(sc.motion.rear_lag(tk, car.wheelbase))
    print(f"v = {v:4.1f} m/s: exact lag {tau:.4f} s, L/v = {car.wheelbase / v:.4f} s "
          f"(+{100 * (tau * v / car.wheelbase - 1):.1f} %)")

model = rb.half_car_model(car)
road = sc.road_profile()
for delay in ("exact", "pade"):
    r = rb.simulate(model, t, rb.wheel_inputs(road, sc.motion, car, delay))
    rms = np.sqrt(np.mean(r.outputs[:2] ** 2, axis=1))
    print(f"{delay:5s}: RMS z_c_ddot {rms[0]:.4f} m/s², phi_c_ddot {rms[1]:.4f} rad/s²")
