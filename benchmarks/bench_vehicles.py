"""The vehicle family (#14): the 7-DOF car on the paper-style case (14 s at 1 kHz, from rest
at 2 m/s², two-track class C road) simulated by PTIM against control.forced_response, its
exact RMS(t) by PEM, and the study with the full car against the half car.

Run: python benchmarks/bench_vehicles.py
"""

import time

import control
import numpy as np
from _common import best_of, machine

import ridebands as rb

print(f"machine: {machine()}")
car = rb.FullCar()
sys = rb.full_car_model(car)
motion = rb.ConstantAcceleration(a=2.0)
t = np.arange(0.0, 14.0 + 1e-9, 1e-3)
profile = rb.ISORoad("C").profile(200.0, tracks=car.wheels.tracks, x_start=-5.0, seed=0)
w = rb.WheelInputs(profile, motion, car)
U = w.sample(t)
x0 = np.zeros(sys.nstates)  # forced_response starts from rest
t_rb, r = best_of(lambda: rb.simulate(sys, t, U, method="linear", initial_state=x0), 5)
t_pc, ref = best_of(lambda: control.forced_response(sys, t, U), 3)
err = np.max(np.abs(np.asarray(r.outputs) - np.asarray(ref.outputs))) / np.max(
    np.abs(np.asarray(ref.outputs)))
print(f"full car, 14 s at 1 kHz, sampled inputs: ridebands {t_rb * 1e3:.1f} ms, "
      f"control.forced_response {t_pc * 1e3:.1f} ms: {t_pc / t_rb:.1f}× (target >= 10×), "
      f"outputs equal to {err:.1e}")
tt = np.linspace(0.0, 14.0, 701)
t_pem, _ = best_of(lambda: rb.stochastic.pem(sys, "C", motion, tt, outputs=["z_c_ddot",
                                                                          "phi_c_ddot",
                                                                          "theta_c_ddot"],
                                             keep_spectrum=False), 3)
print(f"full car exact RMS(t) by PEM, 701 times: {t_pem:.2f} s (target <= 2 s)")
# the two studies alternately, three times each (this machine's speed drifts by ±15 %)
times = {"half": [], "full": []}
for _ in range(3):
    for kind, v in (("half", rb.HalfCar()), ("full", car)):
        t0 = time.perf_counter()
        rb.run_study(rb.Scenario(vehicle=v))
        times[kind].append(time.perf_counter() - t0)
ratios = [f / h for h, f in zip(times["half"], times["full"], strict=True)]
print(f"default study: half car {min(times['half']):.1f} s, full car {min(times['full']):.1f} s "
      f"(best of 3): {min(times['full']) / min(times['half']):.2f}× (target <= 2×); "
      f"run by run {', '.join(f'{r:.2f}' for r in ratios)}")
